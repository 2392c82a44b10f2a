"""Closed-loop grip-regulation scenarios in the dual-arm station, scored on ground truth.

(a) :func:`run_increasing_load` -- safe grasp under increasing load ([Bogaard] Sec. IV-C,
    the cup filled with candies).  The left hand holds the object alone (the right side has
    no grasp: its arm stays in its ready pose, away), close to the mass centre.  Variant
    ``"mass"``: the object's mass is raised stepwise to ``mass_factor_max`` times its own
    IN THE PLANT CONTEXT (``RigidBody.SetMass``; Drake keeps the unit inertia, so the
    rotational inertia grows alike): candies that settle in the cup add weight AND inertia
    and load the grasp through the object, so both the wrist sensor and the contact see
    them as they would; an external force would add weight without inertia.  Variant
    ``"torque"``: an external torque about ``x_H`` ramps up on the object (in the sense of
    the gravity torque) until the torsional load is ``mass_factor_max`` times the initial one.
(c) :func:`run_pivoting` -- pivoting ([Bogaard] Sec. IV-D, Table I; [Costanzo] object pivoting):
    grasp off the mass centre, hold safely with slipping avoidance, then release (controlled
    sliding, [Costanzo] Eq. 15, or a linear ramp, [Bogaard]) until the object pivots under
    gravity; the predicted R_y at the ground-truth onset of slip is the score (goal
    ``|R_y| <= 0.05``).

Timeline of every run: ``[0, settle_s)`` the hand grips with a set-up force (the pads start
pressed into the object with it, so it does not drop while the grip builds); at ``settle_s``
the controller takes over from that grip and the slip reference pose is taken.

The controllers see only the tared wrist wrench in H (noise on by default, seeded) and the
servo's grip force; their grip model is :class:`TwoPadGripModel` with ``model_mu`` (default:
the object's nominal static coefficient at the grasp, [Costanzo]'s "nominal friction
coefficient": the exact virtual limit surface of the pads, so the scores measure the control
laws, not a learned bound), or, with ``learned_model``, a saved affordance model's lower bound
at the grasp pose (:mod:`affordance.regulation.learned`).  Ground truth (object pose,
noiseless wrench, the friction law's state) is recorded to score only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from affordance._validation import as_in_range, as_nonnegative, as_positive
from affordance.regulation.closed_loop import SIDE, Phase, Recorder, build_closed_loop
from affordance.regulation.controller_specs import (
    ControlledSlidingSpec,
    ControllerSpec,
    RampSpec,
    controller_spec,
)
from affordance.regulation.grip_model import TwoPadGripModel
from affordance.regulation.score import (
    ONSET_ROTATION_RAD,
    RegulationResult,
    RegulationRun,
    pivot_onset,
    score_trace,
)
from affordance.station import object_spec_for
from affordance.station.hardware import LEFT_HAND
from affordance.world import Step
from affordance.world import grasp_scenario as world_grasp_scenario

__all__ = [
    "PIVOT_GRASPS",
    "PIVOT_WRENCH_FILTER_S",
    "LoadScenarioConfig",
    "PivotScenarioConfig",
    "grasp_scenario",
    "run_increasing_load",
    "run_pivoting",
]

G = 9.81

#: Default off-centre grasp position ^O x_H (m) of the pivoting runs per object: where the
#: initial safe grip stays well inside the hand's 40 N (uniform 15.6 N, cereal 16.3 N; the
#: label box at 0.02 m grips the flank of its varnish band, mu_s 0.43 under the pads).
PIVOT_GRASPS = {"uniform_box": 0.03, "cereal_box": 0.02, "label_box": 0.02}


#: Friction regularization (Drake's stiction tolerance) of the regulation runs, m/s (1e-5;
#: Drake's default 1e-4).  Why: at 1e-4 a held object creeps under a torsional load well
#: inside its limit; 1e-5 cuts the creep at the same cost.  Measurements:
#: docs/experiments/regulation_tuning.md (``stiction``).
STICTION_TOLERANCE_M_S = 1e-5

#: Low-pass time constant (s) of the wrench the controllers see
#: (:class:`~affordance.regulation.systems.HandWrenchSystem`) in scenarios (a), (b) and (d):
#: 0, none.  Why: a filter on the whole wrench delays the load the controllers react to; the
#: quick lift filters the torsion's noisy lever term alone
#: (:class:`~affordance.regulation.shaping.LeverFilter`).
WRENCH_FILTER_S = 0.0

#: The same low-pass in the pivoting runs (scenario (c)), s (0.04); the grip estimate the
#: controllers and the R_y prediction see passes through the same filter (time alignment,
#: :class:`~affordance.regulation.systems.LowPassSystem`), and the R_y at the onset is read
#: by a straight-line fit over 40 samples (:func:`~affordance.regulation.score.pivot_onset`).
#: Why: the filter trades the fit's noise scatter (the torsion at the grasp centre carries
#: ~4.2 mN m rms) against its lag (the reading is the margin of an earlier load); 40 ms keeps
#: both small.  Measurements: docs/experiments/regulation_tuning.md (``pivot_fit_noise``,
#: ``pivot_filter``).
PIVOT_WRENCH_FILTER_S = 0.04


def grasp_scenario(
    object_name: str,
    grasp_x_m: float,
    setup_force_N: float,
    *,
    noise: bool,
    seed: int,
    stiction_tolerance_m_s: float | None = STICTION_TOLERANCE_M_S,
):
    """The regulation runs' scene (:func:`affordance.world.grasp_scenario`): only the left
    hand grasps ``object_name``, at ``^O x_H = grasp_x_m`` (height and orientation of the
    YAML's grasp), its pads starting pressed in by the depth of ``setup_force_N``; the right
    side has no grasp; both sensors seeded with ``seed``; the plant's stiction tolerance
    ``stiction_tolerance_m_s`` (None: the scenario's)."""
    scenario, _ = world_grasp_scenario(
        object_name, grasp_x_m, setup_force_N=setup_force_N, noise=noise,
        sensor_seeds=(seed, seed), stiction_tolerance_m_s=stiction_tolerance_m_s,
    )  # fmt: skip
    return scenario


def scenario_pad():
    """The left hand's pad model (:data:`~affordance.station.hardware.LEFT_HAND`)."""
    return LEFT_HAND.sphere_pad


@dataclass(frozen=True)
class LoadScenarioConfig:
    """Scenario (a): safe grasp under increasing load.

    Attributes
    ----------
    object_name : str
        A station object with a scenario of the same name.
    grasp_x_m : float
        ``^O x_H`` of the grasp (near the mass centre: a 3x load must stay holdable by 40 N).
    variant : {"mass", "torque"}
        Stepwise mass growth or an external torque ramp (module docstring).
    mass_factor_max : float
        Final load over the initial one (mass, or torsional load).
    n_steps : int
        Mass steps (``"mass"``), equally spaced from 1 to ``mass_factor_max``.
    step_period_s : float
        Time between mass steps; the first comes one period after the take-over.
    torque_ramp_s : float
        Duration of the torque ramp (``"torque"``), starting one step period after take-over.
    hold_s : float
        Time held at the final load.
    settle_s : float
        Set-up phase before the controller takes over.
    setup_factor : float
        Set-up grip over the ground-truth minimum of the initial load.
    constant_factor : float
        The ``constant`` baseline's grip over that minimum (1.1: "just sufficient", with the
        same static margin as slipping avoidance's alpha_s).
    model_mu : float or None
        Controllers' friction coefficient (None: the object's nominal static one at the grasp).
    learned_model : str or None
        Path of a saved affordance model (``affordance fit``): the controllers' bounds are
        its lower bound at the grasp pose (:class:`~affordance.regulation.learned.
        LearnedGripModel`) instead of the pads' model at ``model_mu``.
    noise : bool
        Wrist-sensor noise (seeded).
    seed : int
        Sensor noise seed.
    """

    KIND: ClassVar[str] = "increasing_load"
    object_name: str = "uniform_box"
    grasp_x_m: float = 0.01
    variant: str = "mass"
    mass_factor_max: float = 3.0
    n_steps: int = 4
    step_period_s: float = 0.5
    torque_ramp_s: float = 2.0
    hold_s: float = 0.5
    settle_s: float = 0.3
    setup_factor: float = 1.5
    constant_factor: float = 1.1
    model_mu: float | None = None
    learned_model: str | None = None
    wrench_filter_s: float = WRENCH_FILTER_S
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        as_nonnegative("wrench_filter_s", self.wrench_filter_s)
        if self.variant not in ("mass", "torque"):
            raise ValueError(f"variant must be 'mass' or 'torque', got {self.variant!r}")
        as_in_range("mass_factor_max", self.mass_factor_max, 1.0, 10.0)
        if int(self.n_steps) != self.n_steps or self.n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, got {self.n_steps!r}")
        for name in ("step_period_s", "torque_ramp_s", "settle_s", "setup_factor"):
            as_positive(name, getattr(self, name))
        as_nonnegative("hold_s", self.hold_s)
        as_positive("constant_factor", self.constant_factor)
        check_model_choice(self.model_mu, self.learned_model)

    @property
    def duration_s(self) -> float:
        ramp = (
            self.n_steps * self.step_period_s
            if self.variant == "mass"
            else (self.step_period_s + self.torque_ramp_s)
        )
        return self.settle_s + ramp + self.hold_s


#: Grip force at which the truth model's coefficient is read from the object's patch
#: integral (:func:`truth_mu`).  On a graded face the pad patch averages the strips under it
#: and its radius grows with the grip; over 1.5-25 N the patch mean of the label box moves
#: by <= 3 % (at 1.5-5 N, the grips of its lift and pivot runs, by <= 0.6 %).
TRUTH_REFERENCE_GRIP_N = 5.0


def truth_mu(spec, x: float, pad=None) -> float:
    """The object's static coefficient AS THE PADS FEEL IT at ``^O x_H = x``: its
    ground-truth slip force over ``2 f_n`` (``mu_s`` averaged over the patch with the
    contact pressure, :meth:`~affordance.station.objects.ObjectSpec.ground_truth_f_slip_N`,
    at :data:`TRUTH_REFERENCE_GRIP_N`); the point value ``mu_static_at(x)`` on a uniform
    face."""
    f_n = TRUTH_REFERENCE_GRIP_N
    pad = scenario_pad() if pad is None else pad
    return float(spec.ground_truth_f_slip_N(x, f_n, pad=pad)) / (2.0 * f_n)


def _models(spec, x: float, model_mu: float | None, learned_model: str | None = None):
    """``(controllers' model, truth)``: the truth is :class:`TwoPadGripModel` at the object's
    static coefficient under the pads at ``x`` (:func:`truth_mu`); the controllers get the
    learned affordance model saved at ``learned_model``
    (:class:`~affordance.regulation.learned.LearnedGripModel`), else the pads' model at
    ``model_mu``, else the truth."""
    pad = scenario_pad()
    truth = TwoPadGripModel(truth_mu(spec, x, pad), pad)
    if learned_model is not None:  # on first use: a learned model needs torch (the gp layer)
        from affordance.regulation.learned import load_learned_grip_model

        return load_learned_grip_model(learned_model, x, pad), truth
    model = truth if model_mu is None else TwoPadGripModel(model_mu, pad)
    return model, truth


def check_model_choice(model_mu: float | None, learned_model: str | None) -> None:
    """A config names at most one of ``model_mu`` and ``learned_model``."""
    if model_mu is not None:
        as_positive("model_mu", model_mu)
        if learned_model is not None:
            raise ValueError(
                f"give model_mu or learned_model, not both (got {model_mu!r} and {learned_model!r})"
            )


def run_increasing_load(
    config: LoadScenarioConfig,
    controller: ControllerSpec | str = "slip_avoidance",
    *,
    meshcat: Meshcat | None = None,
) -> RegulationRun:
    """Run scenario (a) with ``controller`` and score it (ground truth); ``meshcat``: an
    optional visualizer to draw in (record on it to export a replay)."""
    spec_c = controller_spec(controller) if isinstance(controller, str) else controller
    c = config
    obj = object_spec_for(c.object_name)
    model, truth = _models(obj, c.grasp_x_m, c.model_mu, c.learned_model)
    # the initial load's ground-truth minimum grip (scenario geometry and true mass)
    probe = grasp_scenario(c.object_name, c.grasp_x_m, 10.0, noise=False, seed=c.seed)
    f_t0, tau0 = _initial_load(probe, obj.mass_kg)
    need0 = truth.min_grip_force(f_t0, tau0)
    setup = min(c.setup_factor * need0, spec_c.max_force_N)
    if spec_c.name == "constant" and spec_c.force_N is None:
        spec_c = replace(spec_c, force_N=c.constant_factor * need0)
    scenario = grasp_scenario(c.object_name, c.grasp_x_m, setup, noise=c.noise, seed=c.seed)
    loop = build_closed_loop(
        scenario,
        [Phase(spec_c, c.settle_s)],
        model,
        setup_force_N=setup,
        wrench_filter_s=c.wrench_filter_s,
        meshcat=meshcat,
    )
    rec = Recorder(loop, truth)
    apply_load = _LoadSchedule(c, loop, tau0)
    root = loop.root_context
    apply_load(Step(root, root.get_time(), 0))
    start = time.perf_counter()
    loop.advance(c.settle_s, [apply_load, rec])
    rec.set_reference()
    loop.advance(c.duration_s, [apply_load, rec])
    wall = time.perf_counter() - start
    trace = rec.to_pandas()
    scores = score_trace(trace, t_ref_s=c.settle_s)
    result = RegulationResult(
        scenario="increasing_load",
        controller=spec_c.name,
        object=c.object_name,
        variant=c.variant,
        seed=c.seed,
        sim_time_s=c.duration_s,
        wall_time_s=wall,
        **scores,
    )
    return RegulationRun(result, trace)


class _LoadSchedule:
    """Observer of scenario (a): the growing load at each step, in the plant context (the
    object's mass stepwise, or the external torque about ``x_H`` ramping up)."""

    def __init__(self, config: LoadScenarioConfig, loop, tau0: float) -> None:
        c = self.config = config
        station, root = loop.station, loop.root_context
        self.body = station.object_body
        self.pc = station.plant.GetMyMutableContextFromRoot(root)
        self.m0 = self.body.get_mass(self.pc)
        self.t_load = c.settle_s + c.step_period_s
        self.x_H = station.X_WH(root, SIDE).rotation().matrix()[:, 0].copy()
        self.sign = np.sign(tau0) if tau0 != 0 else 1.0
        self.extra_tau = (c.mass_factor_max - 1.0) * abs(tau0)
        self.port = station.plant.get_applied_spatial_force_input_port()

    def __call__(self, step: Step) -> None:
        c, body, pc = self.config, self.body, self.pc
        t = step.root.get_time()
        if c.variant == "mass":
            k = int(np.clip(np.floor((t - c.settle_s) / c.step_period_s + 1e-9), 0, c.n_steps))
            factor = 1.0 + (c.mass_factor_max - 1.0) * k / c.n_steps
            if abs(body.get_mass(pc) - self.m0 * factor) > 1e-12:
                body.SetMass(pc, self.m0 * factor)
        else:
            s = float(np.clip((t - self.t_load) / c.torque_ramp_s, 0.0, 1.0))
            force = ExternallyAppliedSpatialForce()
            force.body_index = body.index()
            force.p_BoBq_B = np.zeros(3)
            force.F_Bq_W = SpatialForce(self.sign * s * self.extra_tau * self.x_H, np.zeros(3))
            self.port.FixValue(pc, [force])


def _initial_load(scenario, mass_kg: float) -> tuple[float, float]:
    """Ground truth ``(f_t, tau about x_H)`` of the weight at the scenario's start pose
    (the shipped objects have their mass centre at O's origin)."""
    X_WO = scenario.object.X_WO.GetDeterministicValue()
    X_WH = X_WO @ scenario.sides[SIDE].grasp.X_OH.GetDeterministicValue()
    x_H = X_WH.rotation().matrix()[:, 0]
    f_W = np.array([0.0, 0.0, -G * mass_kg])
    tau = float(np.cross(X_WO.translation() - X_WH.translation(), f_W) @ x_H)
    return float(np.linalg.norm(f_W)), tau


@dataclass(frozen=True)
class PivotScenarioConfig:
    """Scenario (c): hold, then release until the object pivots.

    Attributes
    ----------
    object_name : str
        A station object with a scenario of the same name.
    grasp_x_m : float or None
        ``^O x_H`` (None: :data:`PIVOT_GRASPS`); a seeded jitter of +-``grasp_jitter_m`` is
        added per run.
    release : {"controlled_sliding", "ramp"}
        [Costanzo] Eq. 15 (to ``f_t / mu``, time constant 0.5 s) or a linear ramp.
    ramp_rate_N_per_s : float
        Rate of the ramp release.
    settle_s, hold_s : float
        Set-up phase, then slipping avoidance holding, before the release.
    max_release_s : float
        Longest release phase; the run stops ``after_onset_s`` after the onset.
    model_mu : float or None
        Controllers' friction coefficient (None: the object's nominal static one).
    learned_model : str or None
        Path of a saved affordance model (``affordance fit``): the controllers' bounds are
        its lower bound at the grasp pose (:class:`~affordance.regulation.learned.
        LearnedGripModel`) instead of the pads' model at ``model_mu``.
    wrench_filter_s : float
        Low-pass of the wrench the controllers (and the R_y prediction) see
        (:data:`PIVOT_WRENCH_FILTER_S`).
    noise, seed
        Sensor noise; the seed also draws the grasp jitter.
    """

    KIND: ClassVar[str] = "pivoting"
    object_name: str = "uniform_box"
    grasp_x_m: float | None = None
    grasp_jitter_m: float = 1e-3
    release: str = "controlled_sliding"
    ramp_rate_N_per_s: float = 10.0
    settle_s: float = 0.3
    hold_s: float = 0.4
    max_release_s: float = 3.0
    after_onset_s: float = 0.2
    setup_factor: float = 1.5
    model_mu: float | None = None
    learned_model: str | None = None
    wrench_filter_s: float = PIVOT_WRENCH_FILTER_S
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        as_nonnegative("wrench_filter_s", self.wrench_filter_s)
        if self.release not in ("controlled_sliding", "ramp"):
            raise ValueError(
                f"release must be 'controlled_sliding' or 'ramp', got {self.release!r}"
            )
        for name in ("settle_s", "hold_s", "max_release_s", "ramp_rate_N_per_s", "setup_factor"):
            as_positive(name, getattr(self, name))
        as_nonnegative("after_onset_s", self.after_onset_s)
        as_nonnegative("grasp_jitter_m", self.grasp_jitter_m)
        check_model_choice(self.model_mu, self.learned_model)

    def grasp_x(self) -> float:
        x = PIVOT_GRASPS.get(self.object_name) if self.grasp_x_m is None else self.grasp_x_m
        if x is None:
            raise ValueError(
                f"no default pivoting grasp for {self.object_name!r}; give grasp_x_m "
                f"(defaults exist for {', '.join(PIVOT_GRASPS)})"
            )
        rng = np.random.default_rng([7, int(self.seed)])
        return float(x + rng.uniform(-self.grasp_jitter_m, self.grasp_jitter_m))


def run_pivoting(
    config: PivotScenarioConfig,
    hold: ControllerSpec | str = "slip_avoidance",
    *,
    meshcat: Meshcat | None = None,
) -> RegulationRun:
    """Run scenario (c): ``hold`` keeps the grasp, then ``config.release`` lets it pivot
    (``meshcat`` as in :func:`run_increasing_load`)."""
    spec_h = controller_spec(hold) if isinstance(hold, str) else hold
    c = config
    x = c.grasp_x()
    obj = object_spec_for(c.object_name)
    model, truth = _models(obj, x, c.model_mu, c.learned_model)
    probe = grasp_scenario(c.object_name, x, 10.0, noise=False, seed=c.seed)
    f_t0, tau0 = _initial_load(probe, obj.mass_kg)
    setup = min(c.setup_factor * truth.min_grip_force(f_t0, tau0), spec_h.max_force_N)
    release = (
        ControlledSlidingSpec()
        if c.release == "controlled_sliding"
        else RampSpec(rate_N_per_s=c.ramp_rate_N_per_s)
    )
    t_release = c.settle_s + c.hold_s
    scenario = grasp_scenario(c.object_name, x, setup, noise=c.noise, seed=c.seed)
    loop = build_closed_loop(
        scenario,
        [Phase(spec_h, c.settle_s), Phase(release, t_release)],
        model,
        setup_force_N=setup,
        wrench_filter_s=c.wrench_filter_s,
        meshcat=meshcat,
    )
    rec = Recorder(loop, truth)
    start = time.perf_counter()
    loop.advance(c.settle_s, [rec])
    rec.set_reference()
    loop.advance(t_release, [rec])
    loop.switch_to(1, loop.measured_grip_N())
    _release_until_onset(loop, rec, t_release, c.max_release_s, c.after_onset_s)
    wall = time.perf_counter() - start
    trace = rec.to_pandas()
    scores = score_trace(trace, t_ref_s=c.settle_s, t_end_s=t_release)
    result = RegulationResult(
        scenario="pivoting",
        controller=f"{spec_h.name}+{release.name}",
        object=c.object_name,
        variant=c.release,
        seed=c.seed,
        sim_time_s=float(trace["t"].iloc[-1]),
        wall_time_s=wall,
        **{
            **scores,
            "final_slip_m": float(trace["gt_slip_m"].iloc[-1]),
            "final_rotation_rad": float(trace["gt_rotation_rad"].iloc[-1]),
        },
        **pivot_onset(trace, t_release),
    )
    return RegulationRun(result, trace)


def _release_until_onset(loop, rec: Recorder, t_release: float, max_s: float, after_s: float):
    """Advance the release phase in 50 ms chunks until ``after_s`` past the ground-truth
    onset (the law's slip after ``t_release``, or a turn about ``x_H`` beyond
    :data:`~affordance.regulation.score.ONSET_ROTATION_RAD`), at most ``max_s``."""
    rot_x_release = rec.last().gt_rotation_x_rad
    t, t_stop, chunk = t_release, t_release + max_s, 0.05
    onset = None
    while t < t_stop - 1e-9:
        t = min(t + chunk, t_stop)
        loop.advance(t, [rec])
        if onset is None and (
            any(tr.state == "slip" and tr.time_s >= t_release for tr in loop.law.transitions)
            or abs(rec.last().gt_rotation_x_rad - rot_x_release) > ONSET_ROTATION_RAD
        ):
            onset = t
            t_stop = min(t_stop, t + after_s)
