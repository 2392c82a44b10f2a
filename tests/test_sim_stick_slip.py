"""Stick/slip friction: coefficient algebra, SceneGraph read-back, sliding peaks and plateaus."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from affordance.sim.stick_slip import (
    SlipThresholds,
    combined_friction,
    object_friction_for,
)


@given(
    mu_pad=st.floats(0.05, 3.0),
    frac=st.floats(0.0, 0.999),
)
def test_object_friction_inverts_the_combination(mu_pad, frac):
    mu_c = frac * 2 * mu_pad
    mu_o = object_friction_for(mu_c, mu_pad)
    assert mu_o >= 0
    assert combined_friction(mu_pad, mu_o) == pytest.approx(mu_c, rel=1e-9, abs=1e-12)


def test_combination_closed_form_and_symmetry():
    assert combined_friction(1.0, 1.0) == 1.0
    assert combined_friction(0.6, 0.3) == pytest.approx(2 * 0.6 * 0.3 / 0.9)
    assert combined_friction(0.3, 0.6) == combined_friction(0.6, 0.3)
    assert combined_friction(0.0, 0.5) == 0.0
    # pad at mu_s: object at mu_s gives mu_s; the kinetic target needs a lower object value
    assert object_friction_for(1.0, 1.0) == pytest.approx(1.0)
    assert object_friction_for(0.7, 1.0) == pytest.approx(0.7 / 1.3)


@pytest.mark.parametrize(("mu_c", "mu_pad"), [(2.0, 1.0), (-0.1, 1.0), (0.5, 0.0)])
def test_unreachable_or_bad_coefficients_raise(mu_c, mu_pad):
    with pytest.raises(ValueError, match="mu_"):
        object_friction_for(mu_c, mu_pad)


def test_thresholds_validation():
    with pytest.raises(ValueError, match="slip_speed_off_m_s"):
        SlipThresholds(slip_speed_on_m_s=1e-3, slip_speed_off_m_s=2e-3)
    with pytest.raises(ValueError, match="slip_speed_on_m_s"):
        SlipThresholds(slip_speed_on_m_s=0.0)


# --- in simulation --------------------------------------------------------------------------

MU_S, MU_D = 1.0, 0.7


def _slide_config(grip_force_N, **kw):
    """Sliding at 20 mm/s; the holding arm's stiffness scaled so the static peak comes after
    about 0.25 s of travel (overdamped, so the kinetic plateau is clean)."""
    from affordance.world.rig import RigConfig

    k = 2 * MU_S * grip_force_N / (0.02 * 0.25)
    c = 2.8 * np.sqrt(k * 0.1)
    defaults = dict(
        motion="slide",
        grip_force_N=grip_force_N,
        mu_static=MU_S,
        mu_kinetic=MU_D,
        slide_speed_m_s=0.02,
        bushing_stiffness_N_per_m=k,
        bushing_damping_N_s_per_m=c,
        duration_s=0.6,
        log_truth=False,
    )
    return RigConfig(**(defaults | kw))


@pytest.mark.drake
@pytest.mark.parametrize("grip_force_N", [2.0, 6.0, 20.0])
def test_sliding_peak_is_static_and_plateau_kinetic(grip_force_N):
    """[Vina] Fig. 3: the F/T tangential force peaks at f_slip = mu_s (2 f_n) and drops to
    the kinetic plateau mu_d (2 f_n), both within 1 % (noiseless sensor port, tared)."""
    from affordance.world.rig import run_rig

    cfg = _slide_config(grip_force_N)
    r = run_rig(cfg)
    w = r.wrench_S_true_tared
    f_t = np.hypot(w[:, 0], w[:, 2])  # tangential: perpendicular to the grasp axis y_S
    moving = r.time_s > cfg.motion_start_s + cfg.motion_ramp_s
    peak = f_t[moving].max()
    plateau = np.median(f_t[r.time_s > cfg.end_s - 0.1])
    assert peak == pytest.approx(2 * MU_S * grip_force_N, rel=0.01)
    assert plateau == pytest.approx(2 * MU_D * grip_force_N, rel=0.01)
    # exactly one stick->slip switch, after the grasp has settled
    slips = [t for t in r.transitions if t.state == "slip" and t.time_s > cfg.motion_start_s]
    assert len(slips) == 1
    assert slips[0].max_slip_speed_m_s > cfg.thresholds.slip_speed_on_m_s


@pytest.mark.drake
def test_combined_coefficient_in_scenegraph_follows_the_state():
    """The COMBINED (pad, object) coefficient read back from the SceneGraph context equals
    mu_s in stick and mu_d in slip; only the object's geometry is re-assigned."""
    from pydrake.systems.analysis import Simulator

    from affordance.world import advance
    from affordance.world.rig import build_rig

    cfg = _slide_config(6.0, duration_s=0.4)
    rig = build_rig(cfg)
    law = rig.make_law()
    sim = Simulator(rig.diagram)
    root = sim.get_mutable_context()
    sim.Initialize()
    law.reset(root)
    assert law.state == "stick"
    assert law.combined_coefficient(root) == pytest.approx(MU_S, rel=1e-12)
    seen = set()
    stats = advance(
        sim,
        law,
        cfg.end_s,
        [lambda step: seen.add((law.state, round(law.combined_coefficient(step.root), 12)))],
    )
    assert ("slip", MU_D) in seen and ("stick", MU_S) in seen
    assert {mu for state, mu in seen if state == "slip"} == {MU_D}
    assert stats.steps == round(cfg.end_s / cfg.time_step_s)
    # the pads keep their own coefficient: nothing but the object was re-assigned
    sg = rig.scene_graph
    inspector = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(root)).inspector()
    for pad in rig.pad_bodies:
        (g,) = rig.plant.GetCollisionGeometriesForBody(pad)
        mu = inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction")
        assert mu.dynamic_friction() == law.mu_pad == MU_S


@pytest.mark.drake
def test_caller_supplied_truth_switches_at_the_same_steps():
    """``update(ctx, truth)`` with the pad truth the caller computed (as the episode loop
    does, to record it) gives the same stick/slip transitions, at the same steps, as the law
    evaluating its own truth with the cheap in-between estimate; a truth of the wrong
    length is refused."""
    from pydrake.systems.analysis import Simulator

    from affordance.world.rig import build_rig

    cfg = _slide_config(6.0, duration_s=0.45)
    runs = []
    for supplied in (False, True):
        rig = build_rig(cfg)
        law = rig.make_law()
        sim = Simulator(rig.diagram)
        root = sim.get_mutable_context()
        sim.Initialize()
        law.reset(root)
        for k in range(1, round(cfg.end_s / cfg.time_step_s) + 1):
            sim.AdvanceTo(k * cfg.time_step_s)
            law.update(root, law.pad_truth(root) if supplied else None)
        runs.append([(t.time_s, t.state) for t in law.transitions])
    assert runs[0] == runs[1]
    assert any(state == "slip" for _, state in runs[0])  # the slide did slip
    with pytest.raises(ValueError, match="one entry per pad"):
        law.update(root, law.pad_truth(root)[:1])


@pytest.mark.drake
def test_position_dependent_friction_sets_the_plateau():
    """A 'varying object': mu(p_O) evaluated at the contact centroid in O.  The pads slide
    along +x over the object (the object moves -x relative to them), so the kinetic plateau
    follows mu_d at the current contact point."""
    from affordance.world.rig import run_rig

    grip = 5.0
    cfg = _slide_config(grip, duration_s=0.8)
    seen = []

    def mu_of_point(p_O):
        seen.append(float(p_O[0]))
        mu_d = 0.5 + 5.0 * max(float(p_O[0]), 0.0)  # rises 0.05 per cm along +x_O
        return (max(0.9, mu_d), mu_d)

    r = run_rig(replace(cfg, mu_of_contact_point=mu_of_point))
    w = r.wrench_S_true_tared
    f_t = np.hypot(w[:, 0], w[:, 2])
    x_end = seen[-1]
    assert x_end > 0.003  # the contact has travelled along +x_O
    assert f_t[-1] == pytest.approx(2 * grip * (0.5 + 5.0 * x_end), rel=0.02)


@pytest.mark.drake
def test_per_geometry_friction_and_input_checks():
    """``geometry_friction`` (GeometryId -> (mu_s, mu_d)) overrides the constants; bad
    settings raise naming what is wrong."""
    from pydrake.systems.analysis import Simulator

    from affordance.sim.ft_sensor import Tare
    from affordance.sim.stick_slip import StickSlipFriction
    from affordance.world import advance
    from affordance.world.rig import build_rig

    grip = 5.0
    cfg = _slide_config(grip, duration_s=0.5)
    rig = build_rig(cfg)
    (g,) = rig.plant.GetCollisionGeometriesForBody(rig.object_body)
    args = (rig.plant, rig.scene_graph, rig.object_body, rig.pad_bodies, MU_S, MU_D)
    law = StickSlipFriction(*args, geometry_friction={g: (0.9, 0.5)})
    sim = Simulator(rig.diagram)
    sim.Initialize()
    advance(sim, law, cfg.end_s, reset=True)
    log = rig.loggers["wrench_S_true"].FindLog(sim.get_context())
    t, w = log.sample_times(), log.data().T
    w = Tare(cfg.tare_start_s, cfg.close_s).fit_transform(t, w)
    f_t = np.hypot(w[:, 0], w[:, 2])
    assert f_t.max() == pytest.approx(2 * 0.9 * grip, rel=0.01)
    assert np.median(f_t[t > cfg.end_s - 0.1]) == pytest.approx(2 * 0.5 * grip, rel=0.01)
    assert law.combined_coefficient(sim.get_context()) == pytest.approx(0.5)

    with pytest.raises(ValueError, match="reachable"):
        StickSlipFriction(*args[:4], 2.5, 0.5)  # 2.5 >= 2 mu_pad = 2
    with pytest.raises(ValueError, match="mu_kinetic"):
        StickSlipFriction(*args[:4], 0.5, 0.7)
    with pytest.raises(ValueError, match="not a geometry of the object"):
        (pad_geometry,) = rig.plant.GetCollisionGeometriesForBody(rig.pad_bodies[0])
        StickSlipFriction(*args, geometry_friction={pad_geometry: (0.9, 0.5)})
    with pytest.raises(ValueError, match="dt is required"):
        advance(sim, None, 1.0)


def _pad(normal_force_N, slip_speed_m_s):
    """A touching pad's truth: normal along +x, slip along z."""
    from affordance.sim.contact_truth import PadContactTruth

    n = np.array([1.0, 0.0, 0.0])
    return PadContactTruth(
        force_W=normal_force_N * n,
        moment_C_W=np.zeros(3),
        p_WC=np.zeros(3),
        p_OC=np.zeros(3),
        normal_W=n,
        slip_velocity_W=np.array([0.0, 0.0, slip_speed_m_s]),
        spin_rad_s=0.0,
        patch_radius_m=0.005,
        num_elements=10,
    )


@pytest.mark.drake
@pytest.mark.parametrize("partial_slip", [True, False])
def test_partial_slip_mixes_the_pads_coefficients(partial_slip):
    """One pad slipping (4 N) while the other sticks (6 N): with per-pad states the object's
    coefficient is the normal-force-weighted mean mu_s + 0.4 (mu_d - mu_s) and the grasp is
    "partial"; the former global law makes it mu_d ("slip").  Each pad has its own hysteresis
    (on 2 mm/s, off 0.5 mm/s), and the state read back from SceneGraph follows."""
    from pydrake.systems.analysis import Simulator

    from affordance.sim.stick_slip import StickSlipFriction
    from affordance.world.rig import build_rig

    rig = build_rig(_slide_config(5.0, duration_s=0.5))
    law = StickSlipFriction(
        rig.plant, rig.scene_graph, rig.object_body, rig.pad_bodies, MU_S, MU_D,
        partial_slip=partial_slip,
    )  # fmt: skip
    sim = Simulator(rig.diagram)
    sim.Initialize()
    ctx = sim.get_context()
    law.reset(ctx)
    on = law.thresholds.slip_speed_on_m_s

    def mu_now():
        return law.combined_coefficient(ctx)

    law.update(ctx, [_pad(4.0, 0.9 * on), _pad(6.0, 0.0)])
    assert law.state == "stick" and mu_now() == pytest.approx(MU_S)
    law.update(ctx, [_pad(4.0, 1.5 * on), _pad(6.0, 0.0)])  # pad 1 starts to slip
    if partial_slip:
        assert law.state == "partial"
        assert mu_now() == pytest.approx(MU_S + 0.4 * (MU_D - MU_S), abs=1e-3)
    else:
        assert law.state == "slip" and mu_now() == pytest.approx(MU_D)
    # pad 1 below "on" but above "off": still slipping (hysteresis); pad 2 now slips too
    law.update(ctx, [_pad(4.0, 0.5 * on), _pad(6.0, 1.5 * on)])
    assert law.state == "slip" and mu_now() == pytest.approx(MU_D)
    # both below "off": stick again
    off = law.thresholds.slip_speed_off_m_s
    law.update(ctx, [_pad(4.0, 0.5 * off), _pad(6.0, 0.5 * off)])
    assert law.state == "stick" and mu_now() == pytest.approx(MU_S)
    states = [x.state for x in law.transitions]
    assert states == (["partial", "slip", "stick"] if partial_slip else ["slip", "stick"])
