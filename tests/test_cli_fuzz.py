"""Property-based fuzzing of untrusted input (issue 16): the CLI's numbers, damaged files.

Every case must end in one of two ways: a clear one-line error (exit code 2, ``error: ...``,
no traceback), or an answer whose numbers are finite -- or, where the model vouches for no
load, ``null`` in an answer flagged ``extrapolating`` with its reason and never ``safe``.
Nothing is silently NaN.  The CLI runs in-process (typer's CliRunner goes through the same
``OneLineErrorGroup`` as the installed command).  Examples are few and derandomized: the
suite runs in CI.
"""

from __future__ import annotations

import json
import math
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from affordance._datafile import content_sha256
from affordance.campaign import paper_campaign, run_campaign
from affordance.campaign.synthetic import synthetic_episode
from affordance.cli import app
from affordance.dataset import DatasetError, load
from affordance.dataset._io import sha256_bytes
from affordance.pipeline.fit import FitConfig, fit_dataset
from affordance.query import AffordanceModel, AffordanceModelFormatError

runner = CliRunner()
FUZZ = settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

# numbers as a user could type them: ordinary, extreme, signed, non-finite, not numbers
_NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-50, max_value=50).map(lambda v: f"{v:.6g}"),
    st.sampled_from(["0", "-0", "1e308", "-1e308", "1e-300", "5e-324", "1e6", "nan", "inf",
                     "-inf", "", " ", "abc", "1/3", "1/0", "0x10", "1_000", "١"]),
)  # fmt: skip


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fuzz") / "dataset"
    run_campaign(paper_campaign(smoke=True), out, workers=1, progress=False,
                 episode_fn=synthetic_episode)  # fmt: skip
    return out


@pytest.fixture(scope="module")
def model_file(dataset, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fuzz_model") / "model"
    fit_dataset(dataset, FitConfig(backend="sklearn")).model.save(path)
    return path


def _one_line_error(res) -> None:
    """Exit 2, one ``error:`` line on stderr, no traceback anywhere."""
    assert res.exit_code == 2, (res.exit_code, res.output)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.output


def _strict_json(text: str):
    def no_constant(token):
        raise AssertionError(f"non-JSON number {token} in the output")

    return json.loads(text, parse_constant=no_constant)


def _check_answer(row: dict) -> None:
    """Finite numbers, or ``null`` only in a flagged, unsafe answer with its reason."""
    nulls = [k for k, v in row.items() if v is None]
    for k, v in row.items():
        if isinstance(v, float):
            assert math.isfinite(v), (k, v)
    if row["extrapolating"]:
        assert row["extrapolation_reason"] and row["safe"] is False
    else:
        assert not nulls and row["extrapolation_reason"] == "", row
    if nulls:
        assert "vouches for no load" in row["extrapolation_reason"], row
    assert 0.0 <= row["slip_probability"] <= 1.0


def _ends_well(res, check) -> None:
    assert res.exit_code in (0, 2), (res.exit_code, res.output)
    if res.exit_code == 2:
        _one_line_error(res)
    else:
        assert "Traceback" not in res.output
        check(_strict_json(res.stdout))


def _mostly(low: float, high: float, *, log: bool = False):
    """Mostly meaningful values in [low, high] (log-uniform with ``log``), sometimes anything."""
    if log:
        valid = st.floats(math.log10(low), math.log10(high)).map(lambda e: f"{10**e:.6g}")
    else:
        valid = st.floats(low, high).map(lambda v: f"{v:.6g}")
    return st.integers(0, 7).flatmap(lambda i: valid if i else _NUMBER)  # 1 in 8: anything


@FUZZ
@given(
    pose=_mostly(-0.3, 0.4),
    fy=_mostly(-50.0, 50.0),
    tx=_mostly(-0.5, 0.5),
    grip=st.one_of(st.none(), _mostly(0.5, 200.0, log=True)),
    margin=_mostly(0.0, 0.95),
)
def test_query_numbers(model_file, pose, fy, tx, grip, margin):
    args = ["query", "--model", str(model_file), "--pose", pose, "--wrench",
            f"0,{fy},0,{tx},0,0", "--margin", margin, "--json"]  # fmt: skip
    if grip is not None:
        args += ["--grip-force", grip]
    res = runner.invoke(app, args)
    _ends_well(res, _check_answer)


@FUZZ
@given(
    mu=_mostly(1e-3, 10.0, log=True),
    nf=_mostly(1e-3, 1e5, log=True),
    r=_mostly(1e-6, 1.0, log=True),
    f=_mostly(0.0, 1e6),
    t=_mostly(-1e5, 1e5),
    gamma=st.integers(0, 7).flatmap(
        lambda i: st.sampled_from(["0", "1/3", "0.25", "1"]) if i else _NUMBER
    ),
    surface=st.sampled_from(["virtual", "linear", "elliptic"]),
)
def test_limit_surface_numbers(mu, nf, r, f, t, gamma, surface):
    res = runner.invoke(app, ["limit-surface", "--mu", mu, "--normal-force", nf, "--radius", r,
                              "--force", f, "--torque", t, "--radius-exponent", gamma,
                              "--surface", surface, "--json"])  # fmt: skip

    def check(out):
        for k, v in out.items():
            assert v is None or not isinstance(v, float) or math.isfinite(v), (k, v)
        assert isinstance(out["min_grip_force_N"], float)

    _ends_well(res, check)


# --------------------------------------------------------------------------- damaged model files
def _arrays(path: Path) -> tuple[dict, dict]:
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("metadata")))
    arrays.pop("sha256")
    return meta, arrays


def _rewrite(path: Path, meta: dict, arrays: dict) -> None:
    """A consistent file (a valid checksum) with the given, possibly bad, content."""
    text = json.dumps(meta)
    np.savez(path, metadata=np.array(text), sha256=np.array(content_sha256(text, arrays)),
             **arrays)  # fmt: skip
    Path(str(path) + ".npz").replace(path)


def _leaves(obj, prefix=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, (*prefix, k))
    else:
        yield prefix


_DAMAGE = st.one_of(
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0)),
    st.tuples(st.just("flip"), st.floats(0.0, 1.0), st.integers(0, 7)),
    st.tuples(st.just("nan"), st.integers(0, 1000), st.integers(0, 1000),
              st.sampled_from([np.nan, np.inf, -np.inf, 1e308, -1e308])),
    st.tuples(st.just("drop"), st.integers(0, 1000)),
    st.tuples(st.just("retype"), st.integers(0, 1000),
              st.sampled_from(["text", None, [], {}, -1, 0, 1e308, True, [1, 2],
                               {"callable": "os:system"}])),
)  # fmt: skip


def _damage(src: Path, dst: Path, damage) -> None:
    raw = src.read_bytes()
    kind = damage[0]
    if kind == "truncate":
        dst.write_bytes(raw[: int(damage[1] * (len(raw) - 1))])
        return
    if kind == "flip":
        b = bytearray(raw)
        b[int(damage[1] * (len(b) - 1))] ^= 1 << damage[2]
        dst.write_bytes(bytes(b))
        return
    meta, arrays = _arrays(src)
    if kind == "nan":
        names = sorted(k for k, a in arrays.items() if a.dtype.kind == "f")
        name = names[damage[1] % len(names)]
        a = arrays[name].copy()
        a.ravel()[damage[2] % a.size] = damage[3]
        arrays[name] = a
    else:
        leaves = sorted(_leaves(meta))
        path = leaves[damage[1] % len(leaves)]
        parent = meta
        for key in path[:-1]:
            parent = parent[key]
        if kind == "drop":
            del parent[path[-1]]
        else:
            parent[path[-1]] = damage[2]
    dst.write_bytes(raw)
    _rewrite(dst, meta, arrays)


@FUZZ
@given(damage=_DAMAGE)
def test_damaged_model_files(model_file, tmp_path, damage):
    bad = tmp_path / "model"
    _damage(model_file, bad, damage)
    try:
        model = AffordanceModel.load(bad)
    except AffordanceModelFormatError as exc:
        assert str(bad) in str(exc) and "\n" not in str(exc)
        model = None
    except ValueError as exc:  # e.g. a mean label where a built-in was (the file names code)
        assert "\n" not in str(exc) and str(bad) in str(exc)
        model = None
    if model is not None:  # harmless damage (e.g. an unused zip field) or a still-valid value
        rep = model.query([-0.04, 0.0, 0.05], [0.0, 2.0, 0.0, 0.01, 0.0, 0.0]).records()
        for row in rep:
            _check_answer(row)
    res = runner.invoke(app, ["query", "--model", str(bad), "--pose", "0.0", "--wrench",
                              "0,2,0,0.01,0,0", "--json"])  # fmt: skip
    _ends_well(res, _check_answer)


def test_model_file_damage_is_detected_at_every_zip_member(model_file, tmp_path):
    """A flipped bit in any array's data is caught (zip CRC-32, then the SHA-256)."""
    with zipfile.ZipFile(model_file) as zf:
        infos = zf.infolist()
    raw = model_file.read_bytes()
    for info in infos:
        b = bytearray(raw)
        b[info.header_offset + 30 + len(info.filename) + info.file_size // 2] ^= 0x04
        bad = tmp_path / f"flip_{info.filename}"
        bad.write_bytes(bytes(b))
        with pytest.raises(AffordanceModelFormatError, match=str(bad)):
            AffordanceModel.load(bad)


# --------------------------------------------------------------------------- damaged datasets
def _rewrite_events(folder: Path, mutate) -> None:
    """Change the event table and update its manifest checksum (a consistent, bad dataset)."""
    mf = folder / "manifest.json"
    manifest = json.loads(mf.read_text())
    path = folder / manifest["event_table"]["path"]
    table = pq.read_table(path)
    table = mutate(table)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    data = sink.getvalue().to_pybytes()
    path.write_bytes(data)
    manifest["event_table"].update(sha256=sha256_bytes(data), n_bytes=len(data))
    mf.write_text(json.dumps(manifest))


def _set_column(name: str, row: int, value):
    def mutate(table: pa.Table) -> pa.Table:
        if name not in table.column_names:
            return table
        col = table.column(name).to_pylist()
        col[row % len(col)] = value
        i = table.column_names.index(name)
        return table.set_column(i, table.field(i), pa.array(col, type=table.field(i).type))

    return mutate


_DATASET_DAMAGE = st.one_of(
    st.tuples(st.just("manifest_drop"), st.sampled_from(["event_table", "episodes", "schema",
                                                         "counts"])),
    st.tuples(st.just("manifest_set"), st.sampled_from(["event_table", "episodes", "schema"]),
              st.sampled_from([5, "x", None, [], {}, [5], [{"episode_id": "../x"}]])),
    st.tuples(st.just("event_path"), st.sampled_from(["/etc/passwd", "../manifest.json",
                                                      "missing.parquet", ""])),
    st.tuples(st.just("truncate_events"), st.floats(0.0, 0.99)),
    st.tuples(st.just("flip_events"), st.floats(0.0, 1.0)),
    st.tuples(st.just("row"), st.sampled_from(["pose_x_m", "grip_force_N", "f_slip_N", "seed",
                                               "status", "procedure"]),
              st.integers(0, 100), st.sampled_from([None, float("nan"), -1.0, 1e308])),
    st.tuples(st.just("manifest_bytes"), st.sampled_from([b"", b"{", b"[]", b"NaN", b"\xff"])),
)  # fmt: skip


def _damage_dataset(folder: Path, damage) -> None:
    kind = damage[0]
    mf = folder / "manifest.json"
    manifest = json.loads(mf.read_text())
    events = folder / manifest["event_table"]["path"]
    if kind == "manifest_drop":
        manifest.pop(damage[1])
    elif kind == "manifest_set":
        manifest[damage[1]] = damage[2]
    elif kind == "event_path":
        manifest["event_table"]["path"] = damage[1]
    elif kind == "truncate_events":
        events.write_bytes(events.read_bytes()[: int(damage[1] * events.stat().st_size)])
    elif kind == "flip_events":
        b = bytearray(events.read_bytes())
        b[int(damage[1] * (len(b) - 1))] ^= 0x20
        events.write_bytes(bytes(b))
    elif kind == "row":
        _rewrite_events(folder, _set_column(damage[1], damage[2], damage[3]))
        return
    elif kind == "manifest_bytes":
        mf.write_bytes(damage[1])
        return
    mf.write_text(json.dumps(manifest))


@settings(FUZZ, max_examples=40)
@given(damage=_DATASET_DAMAGE)
def test_damaged_datasets(dataset, tmp_path, damage):
    bad = tmp_path / "dataset"
    if bad.exists():
        shutil.rmtree(bad)
    shutil.copytree(dataset, bad)
    try:
        _damage_dataset(bad, damage)
    except (TypeError, ValueError):  # e.g. a value pyarrow cannot store in that column
        return
    try:
        load(bad)
    except DatasetError as exc:
        assert str(bad) in str(exc) and "\n" not in str(exc), str(exc)
    res = runner.invoke(app, ["fit", "--data", str(bad), "--out", str(tmp_path / "m"),
                              "--backend", "sklearn"])  # fmt: skip
    assert res.exit_code in (0, 2), res.output
    if res.exit_code == 2:
        _one_line_error(res)
    assert "Traceback" not in res.output
