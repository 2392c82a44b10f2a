"""DatasetWriter / load: round trip, determinism, atomicity, checksums, schema versions."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from affordance.dataset import (
    SCHEMA_VERSION,
    WRENCH_COLUMNS,
    DatasetError,
    DatasetWarning,
    DatasetWriter,
    EpisodeRecord,
    load,
)
from affordance.dataset._io import sha256_file

CONFIG = {"objects": ["box", "bottle"], "poses_m": [0.0, 0.02, 0.04], "grip_force_N": 10.0}


def _signals(rng: np.random.Generator, n: int = 650) -> pd.DataFrame:
    t = np.arange(n) / 650.0
    cols = {"t": t}
    for c in WRENCH_COLUMNS:
        cols[c] = rng.normal(size=n)
    for j in range(3):
        cols[f"q_{j}"] = rng.normal(size=n)
        cols[f"v_{j}"] = rng.normal(size=n)
    cols["gripper_width_m"] = np.full(n, 0.05)
    cols["gt_in_contact"] = rng.random(n) > 0.5
    cols["gt_slip_speed_m_s"] = np.where(t > 0.5, rng.random(n), np.nan)
    cols["gt_n_contacts"] = rng.integers(0, 4, n)
    return pd.DataFrame(cols)


def _records() -> list[EpisodeRecord]:
    out = []
    plan = [("sliding", 0.0), ("sliding", 0.02), ("pushing", 0.0),
            ("rotating", 0.04), ("test_push", 0.02), ("sliding", 0.04)]  # fmt: skip
    for i, (proc, x) in enumerate(plan):
        kw = {"f_slip_N": 8.0 + i} if proc == "sliding" else {}
        kw |= {"tau_slip_Nm": 0.08} if proc in ("pushing", "rotating") else {}
        kw |= {"f_t_star_N": 4.0, "tau_n_star_Nm": -0.03} if proc == "test_push" else {}
        status = {}
        if i == 5:
            kw, status = {}, {"status": "failed", "failure_reason": "no slip detected"}
        out.append(EpisodeRecord(
            episode_id=f"{proc}-{i:03d}", object="box", procedure=proc, pose_x_m=x,
            grip_force_N=10.0, seed=100 + i, onset_time_s=math.nan if i == 5 else 1.5,
            gt_f_slip_N=8.0, gt_mu_static=0.4,
            pose_extra={"pose_y_m": 0.001 * i} if i % 2 else {},
            gt_extra={"gt_mu_kinetic": 0.3} if i < 3 else {"gt_note_value": math.nan},
            **kw, **status,
        ))  # fmt: skip
    return out


def _write(path: Path, records, rng_seed: int = 0, order=None) -> dict[str, pd.DataFrame]:
    w = DatasetWriter(path, campaign_seed=42, config=CONFIG)
    sigs = {
        r.episode_id: _signals(np.random.default_rng(rng_seed + k)) for k, r in enumerate(records)
    }
    for k in order if order is not None else range(len(records)):
        w.write_episode(records[k], sigs[records[k].episode_id])
    w.finalize()
    return sigs


def test_round_trip(tmp_path):
    records = _records()
    sigs = _write(tmp_path / "ds", records)
    ds = load(tmp_path / "ds")
    assert len(ds) == 6 and ds.episode_ids == sorted(r.episode_id for r in records)
    assert ds.events == sorted(records, key=lambda r: r.episode_id)
    df = ds.to_pandas()
    assert df["episode_id"].tolist() == ds.episode_ids
    assert {"pose_x_m", "pose_y_m", "gt_f_slip_N", "gt_mu_static", "gt_mu_kinetic"} <= set(df)
    assert df.loc[df.procedure == "test_push", "tau_n_star_Nm"].item() == -0.03
    assert df["f_slip_N"].isna().sum() == 4  # NaN where not applicable / failed
    for eid, expected in sigs.items():
        got = ds.signals(eid)
        pd.testing.assert_frame_equal(got, expected[got.columns])
        assert list(got.columns[:13]) == ["t", *WRENCH_COLUMNS]
        assert got["gt_in_contact"].dtype == bool and got["gt_n_contacts"].dtype == np.int64
    m = ds.manifest
    assert m["schema"] == {"name": "affordance.slip_events", "version": SCHEMA_VERSION}
    assert m["campaign"]["seed"] == 42 and m["campaign"]["config"] == CONFIG
    assert m["counts"] == {"completed": 5, "censored": 0, "failed": 1}
    assert m["event_table"]["sha256"] == sha256_file(tmp_path / "ds" / "events.parquet")
    for e in m["episodes"]:
        assert e["sha256"] == sha256_file(tmp_path / "ds" / e["path"]) and e["n_samples"] == 650
    with pytest.raises(KeyError, match="no episode 'nope'"):
        ds.signals("nope")


def test_event_table_can_be_rebuilt_from_row_files(tmp_path):
    records = _records()
    _write(tmp_path / "ds", records)
    (tmp_path / "ds" / "events.parquet").unlink()
    (tmp_path / "ds" / "manifest.json").unlink()
    w = DatasetWriter(tmp_path / "ds", campaign_seed=42, config=CONFIG)
    assert w.completed_episode_ids() == sorted(r.episode_id for r in records)
    w.finalize()
    assert load(tmp_path / "ds").events == sorted(records, key=lambda r: r.episode_id)


def test_deterministic_regardless_of_completion_order(tmp_path, rng):
    records = _records()
    order = rng.permutation(len(records)).tolist()
    assert order != sorted(order)
    _write(tmp_path / "a", records)
    _write(tmp_path / "b", records, order=order)
    for name in ("events.parquet", "manifest.json", "campaign.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    for r in records:
        for ext in ("parquet", "json"):
            rel = f"episodes/{r.episode_id}.{ext}"
            assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes()
    raw = (tmp_path / "a" / "events.parquet").read_bytes()
    assert b"pandas" not in raw  # no pandas metadata (versions, index) in the file


@pytest.mark.parametrize("fail_on_call", [1, 2])
def test_crash_mid_write_is_never_listed(tmp_path, rng, monkeypatch, fail_on_call):
    """os.replace fails on the signals file (1) or on the row file, i.e. the commit (2)."""
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    records = _records()
    w.write_episode(records[0], _signals(rng))
    real, calls = os.replace, []

    def crashing_replace(src, dst):
        calls.append(dst)
        if len(calls) == fail_on_call:
            raise OSError("simulated crash")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", crashing_replace)
    with pytest.raises(OSError, match="simulated crash"):
        w.write_episode(records[1], _signals(rng))
    monkeypatch.setattr(os, "replace", real)
    assert not list((tmp_path / "episodes").glob(".*.tmp"))  # the temp file is cleaned up
    assert not (tmp_path / "episodes" / f"{records[1].episode_id}.json").exists()
    if fail_on_call == 2:
        with pytest.warns(DatasetWarning, match="no row file"):
            ids = w.completed_episode_ids()
    else:
        ids = w.completed_episode_ids()
    assert ids == [records[0].episode_id]
    assert not (tmp_path / "episodes" / f"{records[1].episode_id}.parquet").exists()
    w.write_episode(records[1], _signals(rng))  # the redo works
    assert w.completed_episode_ids() == sorted(r.episode_id for r in records[:2])


def test_stale_temp_file_is_ignored_and_removed(tmp_path, rng):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    rec = _records()[0]
    stale = tmp_path / "episodes" / f".{rec.episode_id}.parquet.abc123.tmp"
    stale.write_bytes(b"PAR1 partial")
    assert w.completed_episode_ids() == []
    assert not stale.exists()


@pytest.mark.parametrize("damage", ["truncate", "flip", "delete", "row"])
def test_corrupted_episode_is_detected_and_removed(tmp_path, rng, damage):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    a, b = _records()[:2]
    w.write_episode(a, _signals(rng))
    sig = w.write_episode(b, _signals(rng))
    row = sig.with_suffix(".json")
    data = sig.read_bytes()
    if damage == "truncate":
        sig.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        sig.write_bytes(data[:100] + bytes([data[100] ^ 1]) + data[101:])
    elif damage == "delete":
        sig.unlink()
    else:
        row.write_text(row.read_text()[:50])
    with pytest.raises(DatasetError, match=b.episode_id):
        w.finalize()
    with pytest.warns(DatasetWarning, match=b.episode_id):
        ids = w.completed_episode_ids(repair=False)
    assert ids == [a.episode_id] and row.exists()  # repair=False keeps the files
    with pytest.warns(DatasetWarning, match="removed for a redo"):
        assert w.completed_episode_ids() == [a.episode_id]
    assert not row.exists() and not sig.exists()
    assert w.problems and w.problems[0][0] == b.episode_id


@pytest.mark.parametrize("target", ["episode", "events"])
def test_load_flags_corrupted_files(tmp_path, target):
    records = _records()
    _write(tmp_path, records)
    f = tmp_path / ("events.parquet" if target == "events" else "episodes/pushing-002.parquet")
    data = f.read_bytes()
    f.write_bytes(data[:-10])
    with pytest.raises(DatasetError, match=rf"{f.name}: checksum mismatch"):
        load(tmp_path)
    if target == "episode":
        ds = load(tmp_path, verify=False)
        with pytest.raises(DatasetError, match=r"pushing-002\.parquet: checksum mismatch"):
            ds.signals("pushing-002")
        assert len(ds.signals("sliding-000")) == 650


def test_wrong_schema_version_is_a_clear_error(tmp_path):
    _write(tmp_path, _records()[:2])
    mf = tmp_path / "manifest.json"
    m = json.loads(mf.read_text())
    m["schema"]["version"] = SCHEMA_VERSION + 1
    mf.write_text(json.dumps(m))
    with pytest.raises(
        DatasetError, match=rf"schema version found {SCHEMA_VERSION + 1}, expected 1"
    ):
        load(tmp_path)
    m["schema"] = {"name": "something.else", "version": 1}
    mf.write_text(json.dumps(m))
    with pytest.raises(DatasetError, match=r"schema 'something\.else' found"):
        load(tmp_path)


def test_row_file_of_another_version_is_not_completed(tmp_path, rng):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    rec = _records()[0]
    row = w.write_episode(rec, _signals(rng)).with_suffix(".json")
    doc = json.loads(row.read_text())
    doc["schema_version"] = 99
    row.write_text(json.dumps(doc))
    with pytest.warns(DatasetWarning, match="schema version found 99, expected 1"):
        assert w.completed_episode_ids() == []


def test_not_finalized_and_reopened(tmp_path, rng):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    recs = _records()
    w.write_episode(recs[0], _signals(rng))
    with pytest.raises(DatasetError, match="not finalized"):
        load(tmp_path)
    w.finalize()
    assert len(load(tmp_path)) == 1
    w.write_episode(recs[1], _signals(rng))  # reopening removes the manifest
    with pytest.raises(DatasetError, match="not finalized"):
        load(tmp_path)


def test_duplicate_and_overwrite(tmp_path, rng):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    rec = _records()[0]
    w.write_episode(rec, _signals(rng))
    with pytest.raises(ValueError, match="already exists"):
        w.write_episode(rec, _signals(rng))
    new = _signals(rng)
    w.write_episode(rec, new, overwrite=True)
    w.finalize()
    pd.testing.assert_frame_equal(load(tmp_path).signals(rec.episode_id), new)


def test_resume_requires_same_campaign(tmp_path):
    DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    DatasetWriter(tmp_path, campaign_seed=42, config=dict(reversed(list(CONFIG.items()))))
    with pytest.raises(ValueError, match="different campaign seed: found 42, got 43"):
        DatasetWriter(tmp_path, campaign_seed=43, config=CONFIG)
    with pytest.raises(ValueError, match="different campaign config"):
        DatasetWriter(tmp_path, campaign_seed=42, config={**CONFIG, "grip_force_N": 5.0})


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda df: df.drop(columns="right_tz"), r"missing required column\(s\) \['right_tz'\]"),
        (lambda df: df.assign(t=df.t * 1.01), "uniformly sampled at 650 Hz"),
        (lambda df: df.assign(torque=1.0), r"column\(s\) \['torque'\] must start with"),
        (
            lambda df: df.assign(left_fy=np.where(df.t > 0.5, np.nan, 0.0)),
            "'left_fy' must be finite",
        ),
        (lambda df: df.assign(q_name="a"), "'q_name' must be numeric"),
        (lambda df: df.iloc[:1], "at least 2 rows"),
        (lambda df: df.to_numpy(), "must be a pandas DataFrame"),
    ],
)
def test_bad_signals_are_rejected_before_writing(tmp_path, rng, mutate, match):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    with pytest.raises(ValueError, match=match):
        w.write_episode(_records()[0], mutate(_signals(rng)))
    assert not any((tmp_path / "episodes").iterdir())


def test_bad_writer_arguments(tmp_path):
    with pytest.raises(ValueError, match="config must be JSON-serializable"):
        DatasetWriter(tmp_path, campaign_seed=1, config={"x": float("nan")})
    with pytest.raises(ValueError, match="campaign_seed must be an integer"):
        DatasetWriter(tmp_path, campaign_seed="1", config={})
    w = DatasetWriter(tmp_path, campaign_seed=1, config={})
    with pytest.raises(ValueError, match="record must be an EpisodeRecord"):
        w.write_episode({"episode_id": "x"}, pd.DataFrame())


def test_empty_campaign_finalizes(tmp_path):
    DatasetWriter(tmp_path, campaign_seed=0, config={}).finalize()
    ds = load(tmp_path)
    assert len(ds) == 0 and ds.events == []
    assert ds.manifest["counts"] == {"completed": 0, "censored": 0, "failed": 0}
    assert "episode_id" in ds.to_pandas().columns


# ------------------------------------------------- issue 16: a dataset is data, checked on load
def _edit_manifest(path: Path, edit) -> Path:
    mf = path / "manifest.json"
    m = json.loads(mf.read_text())
    edit(m)
    mf.write_text(json.dumps(m))
    return mf


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m: m.pop("event_table"), r"field 'event_table': missing"),
        (lambda m: m.pop("episodes"), r"field 'episodes': missing"),
        (lambda m: m.__setitem__("episodes", 5), r"field 'episodes': expected a list"),
        (lambda m: m["episodes"].__setitem__(0, 5), r"field 'episodes\[0\]': expected an object"),
        (lambda m: m["episodes"][1].pop("sha256"), r"'episodes\[1\].sha256': missing"),
        (lambda m: m["episodes"][1].__setitem__("n_bytes", -3), r"'episodes\[1\].n_bytes'"),
        (lambda m: m["episodes"][2].__setitem__("episode_id", m["episodes"][1]["episode_id"]),
         r"'episodes\[2\].episode_id': expected a new episode id"),
        (lambda m: m["event_table"].__setitem__("path", "../../etc/passwd"),
         r"'event_table.path': expected a path inside the dataset folder"),
        (lambda m: m["event_table"].__setitem__("path", "/etc/passwd"), "inside the dataset"),
        (lambda m: m["event_table"].__setitem__("sha256", "xyz"), "expected 64 hex digits"),
        (lambda m: m.__setitem__("counts", [1]), r"field 'counts': expected an object"),
        (lambda m: m.__setitem__("schema", 5), "unreadable manifest: TypeError"),
    ],
)  # fmt: skip
def test_a_bad_manifest_names_the_field(tmp_path, edit, match):
    _write(tmp_path, _records())
    mf = _edit_manifest(tmp_path, edit)
    with pytest.raises(DatasetError, match=match) as info:
        load(tmp_path)
    assert str(mf) in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("text", [b"", b"{", b"NaN", b"[1, 2]", b"\xff\xfe", b'{"schema": NaN}'])
def test_an_unreadable_manifest_is_one_line(tmp_path, text):
    _write(tmp_path, _records()[:2])
    (tmp_path / "manifest.json").write_bytes(text)
    with pytest.raises(DatasetError) as info:
        load(tmp_path)
    assert "manifest.json" in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("column", "value", "match"),
    [
        ("pose_x_m", float("nan"), "pose_x_m must be finite"),
        ("grip_force_N", -1.0, "grip_force_N must be >= 0"),
        ("f_slip_N", None, "f_slip_N must be finite for a completed 'sliding' episode"),
        ("procedure", "juggling", "procedure must be one of"),
        ("f_slip_N", 1e308, r"f_slip_N must be within \+-1e\+06, got 1e\+308"),
        ("grip_force_N", 1e5, r"grip_force_N must be within \+-10000"),
    ],
)
def test_a_bad_event_row_is_caught_even_with_valid_checksums(tmp_path, column, value, match):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from affordance.dataset._io import read_parquet_bytes, sha256_bytes

    _write(tmp_path, _records())
    ev = tmp_path / "events.parquet"
    table = read_parquet_bytes(ev.read_bytes())
    i = table.column_names.index(column)
    col = table.column(column).to_pylist()
    row = table.column("episode_id").to_pylist().index("sliding-000")  # completed, sliding
    col[row] = value
    table = table.set_column(i, table.field(i), pa.array(col, type=table.field(i).type))
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    data = sink.getvalue().to_pybytes()
    ev.write_bytes(data)
    _edit_manifest(tmp_path, lambda m: m["event_table"].update(sha256=sha256_bytes(data),
                                                               n_bytes=len(data)))  # fmt: skip
    with pytest.raises(DatasetError, match=rf"events\.parquet: row {row} .*{match}"):
        load(tmp_path)


def test_a_row_file_cannot_point_at_another_file(tmp_path, rng):
    w = DatasetWriter(tmp_path, campaign_seed=42, config=CONFIG)
    rec = _records()[0]
    w.write_episode(rec, _signals(rng))
    row_path = tmp_path / "episodes" / f"{rec.episode_id}.json"
    row = json.loads(row_path.read_text())
    row["signals"]["path"] = "../outside.parquet"
    row_path.write_text(json.dumps(row))
    with pytest.warns(DatasetWarning, match="signals path '../outside.parquet' is not its own"):
        assert w.completed_episode_ids(repair=False) == []


def test_parquet_is_read_from_arrow_owned_memory():
    """Issue 16 class 8: Arrow never holds the Python bytes (it could release them on a worker
    thread during interpreter exit, which aborts the process: 'terminate called without an
    active exception', exit -6)."""
    import sys

    import pyarrow as pa
    import pyarrow.parquet as pq

    from affordance.dataset._io import read_parquet_bytes

    sink = pa.BufferOutputStream()
    pq.write_table(pa.table({"a": np.arange(5000.0)}), sink)
    data = sink.getvalue().to_pybytes()
    before = sys.getrefcount(data)
    for _ in range(20):
        table = read_parquet_bytes(data)
        assert sys.getrefcount(data) == before
    assert table.num_rows == 5000
