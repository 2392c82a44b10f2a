"""The two-pad rig: statics at the wrist, torsional slip law, determinism, config checks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from affordance.sim.pads import (
    SPHERE_PAD_TORSION_EXPONENT,
    sphere_pad_torsion_prefactor,
    sphere_pad_torsional_limit,
)
from affordance.soft_contact import hydroelastic_sphere_slip_torque

pytestmark = pytest.mark.drake

G = 9.81


def _config(**kw):
    from affordance.world.rig import RigConfig

    return RigConfig(**kw)


@pytest.mark.parametrize("wrist_angle_rad", [0.0, 0.5])
def test_statics_reads_the_held_mass(wrist_angle_rad):
    """Hand empty -> tare -> grasp -> the holding arm lets go: the wrist reads the box's weight
    within 0.1 %, as R_WS^T m g (rotated wrist), and its moment about the sensor origin."""
    from pydrake.math import RotationMatrix

    from affordance.world.rig import run_rig

    mass = 0.25
    cfg = _config(
        motion="hold",
        wrist_angle_rad=wrist_angle_rad,
        object_mass_kg=mass,
        release_s=0.1,
        duration_s=0.3,
        log_truth=False,
    )
    r = run_rig(cfg)
    hold = r.time_s > cfg.end_s - 0.1
    w = r.wrench_S_true_tared[hold].mean(axis=0)
    f_expected = RotationMatrix.MakeYRotation(wrist_angle_rad).inverse().multiply([0, 0, -mass * G])
    assert np.linalg.norm(w[:3] - f_expected) < 1e-3 * mass * G
    # the box hangs at the grasp centre, hand_offset_m below S: t = p_SG x f
    t_expected = np.cross([0.0, 0.0, -cfg.hand_offset_m], f_expected)
    assert np.linalg.norm(w[3:] - t_expected) < 1e-3 * mass * G * cfg.hand_offset_m
    # before the grasp (after the plant's first step: at t = 0 the reaction port reads zero)
    # the tared reading is zero; the noisy reading agrees with the true one
    empty = (r.time_s >= cfg.tare_start_s) & (r.time_s < cfg.close_s)
    assert np.abs(r.wrench_S_true_tared[empty]).max() < 5e-3
    noisy = r.tare.transform(r.wrench_S)[hold].mean(axis=0)
    assert np.all(np.abs(noisy[:3] - w[:3]) < cfg.ft_noise_or_default.force_step_N)


def _twist_config(fn, mu_s, mu_d, **kw):
    """Twist at 0.6 rad/s; the holding arm's torsional stiffness scaled so that the grasp
    slips about 0.1 s after the 20 ms velocity ramp (whose inertial torque on the hand,
    ~0.03 N m, would otherwise mask the small limits)."""
    tau = 2 * sphere_pad_torsional_limit(mu_s, fn, 0.01, 1e6)
    defaults = dict(
        motion="twist",
        grip_force_N=fn,
        mu_static=mu_s,
        mu_kinetic=mu_d,
        stick_slip=mu_s != mu_d,
        twist_rate_rad_s=0.6,
        bushing_torsion_stiffness_Nm_per_rad=tau / (0.6 * 0.12),
        duration_s=0.28,
    )
    return _config(**(defaults | kw))


def _after_ramp(r):
    c = r.config
    return r.time_s > c.motion_start_s + c.motion_ramp_s + 0.01


@pytest.mark.slow
def test_torsional_slip_threshold_power_law():
    """[Vina] Eq. 3: tau_slip = beta f_n^k over 2-20 N.  Sphere pads: k = 5/4 (within 0.03)
    and beta within 3 % of 2 (8/15) mu sqrt(2R) (pi E)^(-1/4); from the ground truth and from
    the wrist F/T (hand weight compensated, moved to the grasp centre)."""
    from affordance.world.rig import run_rig

    mu = 0.7
    forces = np.array([2.0, 4.0, 8.0, 14.0, 20.0])
    truth, wrist = [], []
    for fn in forces:
        # one coefficient (no stick/slip): the peak is the Coulomb torsional limit
        r = run_rig(_twist_config(fn, mu, mu))
        late = _after_ramp(r)
        # pad torsions are about each pad's own normal (opposite): use the grasp axis y
        torsion = r.truth_vector("total_moment_Oo_W")[:, 1]
        truth.append(np.abs(torsion[late]).max())
        wrist.append(np.abs(r.grasp_wrench()[late, 4]).max())
    pad = r.config.pad
    beta_theory = sphere_pad_torsion_prefactor(mu, pad.radius_m, pad.modulus_Pa)
    # the finite-depth sphere (friction.hydroelastic_sphere_slip_torque(exact=True)) over the
    # same forces: its fitted exponent is a little below 5/4
    exact = 2 * hydroelastic_sphere_slip_torque(
        mu, forces, pad.radius_m, pad.modulus_Pa, exact=True
    )
    k_exact = np.polyfit(np.log(forces), np.log(exact), 1)[0]
    assert 1.22 < k_exact < SPHERE_PAD_TORSION_EXPONENT
    for tau in (np.array(truth), np.array(wrist)):
        k, log_beta = np.polyfit(np.log(forces), np.log(tau), 1)
        assert k == pytest.approx(SPHERE_PAD_TORSION_EXPONENT, abs=0.03)
        assert k == pytest.approx(k_exact, abs=0.03)
        assert np.exp(log_beta) == pytest.approx(beta_theory, rel=0.03)
        np.testing.assert_allclose(tau, exact, rtol=0.03)
    # the wrist sees what the pads do (about G vs about the box centre, which the holding
    # arm's compliance puts ~0.1 mm away: 1.5e-4 N m with the box's weight share)
    np.testing.assert_allclose(wrist, truth, rtol=0.01, atol=3e-4)


def test_torsional_stick_slip_peak_and_drop():
    """Twisting with stick/slip: the torsional peak is the mu_s limit and the torque drops
    towards the mu_d one once the grasp slips ([Vina] Fig. 9)."""
    from affordance.world.rig import run_rig

    fn, mu_s, mu_d = 10.0, 1.0, 0.7
    r = run_rig(_twist_config(fn, mu_s, mu_d, log_truth=False))
    limit = run_rig(_twist_config(fn, mu_s, mu_s, log_truth=False))  # mu_s limit, this mesh
    late = _after_ramp(r)
    tau = np.abs(r.grasp_wrench()[:, 4])
    peak = tau[late].max()
    assert peak == pytest.approx(np.abs(limit.grasp_wrench()[late, 4]).max(), rel=0.01)
    assert peak == pytest.approx(2 * sphere_pad_torsional_limit(mu_s, fn, 0.01, 1e6), rel=0.03)
    first = next(t for t in r.transitions if t.state == "slip" and t.time_s > 0.13)
    after = tau[(r.time_s > first.time_s + 0.005) & (r.time_s < first.time_s + 0.02)]
    assert after.min() < 0.8 * peak  # dropped to the kinetic side (0.7 x + elastic rebound)


def test_determinism_bit_identical(seed):
    """Same config and seed: the noisy 650 Hz F/T log and the state are bit-identical."""
    from affordance.world.rig import run_rig

    cfg = _config(motion="slide", duration_s=0.35, seed=seed, log_truth=False)
    a, b = run_rig(cfg), run_rig(cfg)
    assert np.array_equal(a.time_s, b.time_s)
    assert np.array_equal(a.wrench_S, b.wrench_S)
    assert np.array_equal(a.wrench_S_true, b.wrench_S_true)
    assert np.array_equal(a.state, b.state)
    assert [t.time_s for t in a.transitions] == [t.time_s for t in b.transitions]
    c = run_rig(replace(cfg, seed=seed + 1))
    assert np.array_equal(a.wrench_S_true, c.wrench_S_true)  # physics does not see the seed
    assert not np.array_equal(a.wrench_S, c.wrench_S)  # the sensor noise does
    # 650 Hz sample times
    np.testing.assert_array_equal(a.time_s, np.arange(a.time_s.size) * (1 / 650.0))


def test_result_to_pandas_and_rtf():
    from affordance.world.rig import run_rig

    cfg = _config(motion="hold", duration_s=0.05)
    r = run_rig(cfg)
    df = r.to_pandas()
    assert len(df) == r.time_s.size
    for col in ("t", "fx", "tz_tared", "fz_true", "truth_pad0_normal_force_N"):
        assert col in df.columns
    assert df.attrs["rtf"] == pytest.approx(r.real_time_factor)
    assert r.real_time_factor > 0
    # closed grasp: each pad presses with the grip force
    assert df["truth_pad0_normal_force_N"].iloc[-1] == pytest.approx(cfg.grip_force_N, rel=1e-3)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"motion": "spin"}, "motion"),
        ({"grip_force_N": 0.0}, "grip_force_N"),
        ({"mu_static": 0.5, "mu_kinetic": 0.7}, "mu_kinetic"),
        ({"time_step_s": 1e-3}, "divide"),
        ({"close_s": 0.2}, "close_s"),
        ({"object_half_size_m": (0.02, -0.01, 0.02)}, "object_half_size_m"),
    ],
)
def test_config_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        _config(**kw)


@pytest.mark.parametrize("stick_slip", [False, True])
def test_a_rig_without_ft_systems_steps_the_same_plant(stick_slip):
    """``ft_sensor=False``: no sensor systems (Drake alone in the step), the same plant states
    (the sensor only reads the plant), NaN wrenches and an unfitted tare."""
    from affordance.world.rig import build_rig, run_rig

    kw = {"motion": "slide", "duration_s": 0.2, "log_truth": False, "stick_slip": stick_slip}
    rig = build_rig(_config(ft_sensor=False, **kw))
    assert rig.sensor is None
    bare = run_rig(rig=rig, config=rig.config)
    full = run_rig(_config(**kw))
    assert np.array_equal(bare.state, full.state)
    assert np.array_equal(bare.time_s, full.time_s)
    assert np.isnan(bare.wrench_S).all() and np.isnan(bare.wrench_S_true_tared).all()
    assert not np.isnan(full.wrench_S).any()
    with pytest.raises(ValueError, match="not fitted"):
        bare.tare.transform(np.zeros(6))
