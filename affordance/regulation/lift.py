"""Scenario (b): quickly lifting an object of unknown weight (seed 002 Sec. IV, Figs. 5-6).

The object rests on the table; the left hand grasps it off its mass centre with a small
contact force (seed 002: 1.2 N, "a small force to ensure a contact with the sensor"), the
controller takes over while it still rests, then the arm lifts it straight up by
``lift_height_m`` at ``speed_m_s`` (slow: 0.05 m/s; fast: 0.25 m/s, with the station's
0.1 s velocity ramps that is ~4 m/s^2 of peak acceleration: the inertial load adds to the
weight, seed 002's "100 % speed override").  The controllers know neither the mass nor when
the lift starts; the grip must follow the wrist load as it appears.  Scored from the lift's
start (slip reference) on, like scenario (a).

The table top is made compliant (hydroelastic, :data:`TABLE_MODULUS_PA`) for these runs: a
rigid box on the rigid table falls back to Drake's point contact, ONE point per box-box pair,
and the box, also held by the light grip, rocks between table and pads at the 650 Hz Nyquist
rate (+-0.03 N m on the wrist, 0.5 N of phantom tangential load, measured) -- a load on the
grasp no real table makes; a compliant top gives a pressure patch and a still object
(+-1e-4 N m).  :func:`compliant_table` does it in the SceneGraph context (model files
untouched).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

from pydrake.common.schema import Transform
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    Meshcat,
    ProximityProperties,
    RoleAssign,
)
from pydrake.math import RigidTransform

from affordance._validation import as_nonnegative, as_positive
from affordance.regulation.closed_loop import SIDE, Phase, Recorder, build_closed_loop
from affordance.regulation.controllers import ControllerSpec
from affordance.regulation.scenarios import (
    WRENCH_FILTER_S,
    _models,
    check_model_choice,
    grasp_scenario,
)
from affordance.regulation.score import RegulationResult, RegulationRun, score_trace
from affordance.regulation.systems import grasp_torsion_noise_std_Nm
from affordance.station import object_spec_for, plan_line
from affordance.world import scale_arm_gains

__all__ = [
    "ARM_STIFFNESS_SCALE",
    "LAG_COMPENSATION_S",
    "LEVER_FILTER_S",
    "LIFT_GSM_GRIP",
    "LIFT_SPEEDS",
    "SLIP_HOLD_NOISE_SIGMAS",
    "SLIP_OBSERVER_FILTER_S",
    "SLIP_RELEASE_S",
    "SLIP_STATIC_FILTER_S",
    "SLIP_TRANSIENT_HOLD_S",
    "SLIP_TRANSIENT_SIGMAS",
    "TABLE_MODULUS_PA",
    "LiftScenarioConfig",
    "compliant_table",
    "run_quick_lift",
]

#: Arm speeds of the two lifts, m/s.
LIFT_SPEEDS = {"slow": 0.05, "fast": 0.25}

#: Response time the gripper driver's lag compensation gives the grip in the lift runs (s;
#: :mod:`affordance.control.actuator`): the finger servo alone lags the command by 25-55 ms,
#: longer than the 15-20 ms in which the lift moves the weight from the table to the hand.
LAG_COMPENSATION_S = 0.004

#: Joint stiffness of the lifting arm in the lift runs, over the station's default (kp times
#: this, kd times its square root: the joints' natural frequencies x2, damping ratios kept;
#: ``LiftScenarioConfig.arm_stiffness_scale``).  Why: the station's default impedance (made
#: for the training procedures' slow pushes) lets the hand lag and wander off the fast lift's
#: straight line -- measured (label box, seed 0; hand frame H against the planned line): up
#: to 4.2 mm behind the plan, 3.6 mm sideways, 7.8 mrad of rotation, lateral accelerations of
#: 2.4 m/s^2 in a purely vertical move.  A position-controlled arm follows such a line within
#: a millimetre; at x4: 1.6 mm, 1.2 mm, 2.6 mrad, 1.3 m/s^2.  The wrist reads the hand's
#: inertia in that shake -- up to 25 mN m over the pads' torsion where the arm starts and
#: stops, which slipping avoidance's peak hold keeps (the label box's fast-lift excess).
#: Measured with slipping avoidance and the lever filter (mean grip over the minimum, seeds
#: 0-2, nothing dropped): x1 label / cereal box fast 1.26-1.28 / 1.19-1.20; x2 1.25-1.26 /
#: 1.19-1.20; x4 1.23-1.24 / 1.19 (seeds 3-5: 1.23-1.24 / 1.19-1.20); x9 1.21-1.26 (seed 1:
#: 0.039 rad) / 1.18.  x4 without the lever filter: label box 1.27-1.30.
ARM_STIFFNESS_SCALE = 4.0

#: Time constant of the low-pass on the torsion's lever term in the lift runs (s;
#: :class:`~affordance.regulation.systems.HandWrenchSystem` ``lever_filter_s``), for every
#: controller alike.  The torsion at the grasp centre is the sensor's own moment plus the
#: moment of the force over the 0.12 m from the sensor; that lever term carries nearly all
#: its noise (4.25 of 4.25 mN m), the sensor's moment the box's gravity torsion.  3 ms leaves
#: 2.2 mN m (:func:`~affordance.regulation.systems.grasp_torsion_noise_std_Nm`, the noise std
#: the hold's gate then counts in).  Measured with slipping avoidance, seeds 0-2, mean grip over
#: the minimum (max rotation), nothing dropped; the station's default arm stiffness
#: (:data:`ARM_STIFFNESS_SCALE` 1):
#:
#: ========== ===================== ===================== =====================
#: lever LP   uniform slow / fast   cereal slow / fast    label slow / fast
#: ========== ===================== ===================== =====================
#: none       1.15-1.16 / 1.19      1.16 / 1.22-1.23      1.21-1.22 / 1.31-1.35
#:            (0.012 rad)           (0.034 rad)           (0.020 rad)
#: 3 ms       1.14 / 1.18-1.19      1.14-1.15 / 1.19-1.20 1.17-1.19 / 1.26-1.28
#:            (0.013 rad)           (0.021 rad)           (0.056 rad, slow s1)
#: 7.5 ms     1.14 / 1.20           1.14 / 1.19 (s0),     1.16 / 1.26-1.27
#:                                  0.20 rad (s1-2)
#: ========== ===================== ===================== =====================
#:
#: (10, 20, 30 ms: label box fast 1.26-1.27, 1.29-1.30, 1.31.)  Longer filters lag the
#: lever term, which carries real load while the arm moves: the cereal box's lift-off then
#: turns it.  The label box's fast lift keeps its excess where the arm starts and stops: the
#: sensor's own moment over-reads the pads' there by up to 25 mN m, the hand's inertia
#: (``LiftScenarioConfig.inertia_compensation``).  With the filter the hold's gate settings
#: hardly matter any more (label / cereal box fast, seeds 0-2: ``transient_sigmas`` 4,
#: ``transient_hold_s`` 0.05 s or ``static_filter_s`` 5 or 20 ms change the ratios by at most
#: 0.01); a 30 ms release turns the label box 0.07-0.08 rad, a 5-6 ms lag compensation gains
#: nothing (6 ms turns the cereal box 0.16-0.22 rad).  Removing the hand's inertia from the
#: torsion alone as well brings the label box's fast lift to 1.24-1.25x but lets the cereal
#: box's lift-off slide on seeds 0 and 2 (0.36 rad, dropped; 0.25 rad).  The other
#: controllers see the same filtered wrench: ``gsm_pi`` at set-point 0.2 then drops the fast
#: lift (0.43 rad; 0.15 rad without the filter), the other lift ratios move by <= 0.02.
LEVER_FILTER_S = 0.003

#: Slipping avoidance's settings in the lift runs (a spec that leaves them None gets these;
#: :class:`~affordance.regulation.controllers.ControllerSpec`): a 50 ms peak hold of the grip
#: reference and a 10 ms low-pass on the observer's torque.
SLIP_RELEASE_S = 0.05
SLIP_OBSERVER_FILTER_S = 0.01

#: Slipping avoidance's low-pass of the static term on its peak hold's path in the lift runs
#: (s), with the gate :data:`SLIP_TRANSIENT_SIGMAS` that gives the hold the unfiltered term
#: while the load moves (:class:`~affordance.control.slip.SlipAvoidanceConfig`).  Why: a hold
#: of the unfiltered term keeps the sensor noise's upper envelope, +0.19 of the label box's
#: mean grip over the minimum in the final hold (its 29 mN m torsional load is only 7 noise
#: std of the wrist's torsion at the grasp); a hold of the low-passed term lags the lift-off,
#: where a grasp that starts to slide loses its grip with the load it measures.  Measured
#: (seeds 0-2, mean grip over the minimum, max rotation; per-pad stick/slip law; before the
#: lever filter, :data:`LEVER_FILTER_S`, which halves the torsion's noise -- with it these
#: settings hardly matter):
#:
#: ============================ =================== =================== ===================
#: hold                         uniform slow / fast cereal slow / fast  label slow / fast
#: ============================ =================== =================== ===================
#: unfiltered (the former       1.18 / 1.21x,       1.17 / 1.22x,       1.30-1.31 /
#: default)                     0.011 rad           0.024 rad           1.35-1.36x, 0.006
#: 10 ms low-passed             1.15 / 1.18x        fast 0.13-0.14 rad, 1.19-1.21 /
#:                                                  slow 0.27 (seed 1)  1.27-1.32x, 0.10 rad
#: 10 ms, gated (3 std, 0.1 s)  1.15 / 1.19x,       1.16 / 1.22-1.23x,  **1.21-1.22** /
#:                              0.012 rad           0.034 rad           1.31-1.35x, 0.020 rad
#: ============================ =================== =================== ===================
#:
#: The gate at 4.5 std lets the cereal box turn 0.09 rad (fast, seeds 1-2); at 3 std with a
#: 0.2 s hold the label box's slow lift is 1.21-1.24x; a 3 ms low-pass on what the hold takes
#: while the load moves lets the cereal box turn 0.09-0.12 rad in the fast lift.  Delaying
#: the static term's rise itself (a one- or two-sample confirmation, or a noise allowance on
#: the undelayed path until the load has been steady for 0.1 s) drops slow lifts (0.5 rad):
#: the lift-off needs the whole of the undelayed rise.  The label box's fast lift stays above
#: 1.25x: the hold keeps the grip while the load falls at the end of the acceleration and in
#: the deceleration.
SLIP_STATIC_FILTER_S = 0.01

#: Slipping avoidance's gate in the lift runs (noise std; ``transient_sigmas``): the hold takes
#: the unfiltered static term for :data:`SLIP_TRANSIENT_HOLD_S` after the term last differed
#: from its :data:`SLIP_STATIC_FILTER_S` low-pass by more than this.
SLIP_TRANSIENT_SIGMAS = 3.0
SLIP_TRANSIENT_HOLD_S = 0.1

#: Slipping avoidance's noise allowance on its hold in the lift runs (noise std; 0: off;
#: :class:`~affordance.control.slip.SlipAvoidanceConfig` ``hold_noise_sigmas``).  Measured
#: (mean grip over the minimum, max rotation, seed 0 unless said; nothing dropped): with the
#: allowance subtracted from rises too, n = 0.5 / 1 / 2 let the cereal box turn 0.16 / 0.17 /
#: 0.21 rad in the fast lift (label box 1.32 / 1.30 / 1.29 fast).  As implemented (the decay
#: target lowered, rises in full), n = 2: label box 1.31 -> 1.28 slow, 1.35 -> 1.35 fast;
#: uniform 1.18 -> 1.17, 1.21 -> 1.19; cereal 1.17 -> 1.16 and 1.22 -> 1.20 at 0.005 rad on
#: seed 0, but 0.17 rad on seeds 1 and 2 (fast); n = 5 / 10: label 1.24 / 1.23 slow, 1.32 / 1.30
#: fast, cereal 0.23 / 0.27 rad (fast).  The fast label box's excess is not only noise (the
#: hand's inertia on the wrist, see SLIP_STATIC_FILTER_S's history), and the cereal box's lift-
#: off needs the margin the envelope gives.  No setting meets 1.25x on all three; off.
#: Re-measured with the per-pad stick/slip law, n = 5 (seeds 0-2): label box 1.24x slow, but
#: the fast lift turns it 0.09-0.39 rad (seed 1 drops); cereal box fast 0.14-0.15 rad
#: (seeds 1-2).
SLIP_HOLD_NOISE_SIGMAS = 0.0

#: The grip ``gsm_pi`` evaluates R_y at in the lift runs (``ControllerSpec.gsm_grip``): its own
#: command.  The servo's grip estimate (``kd (v_d - v)``) is the pads' force only while the
#: fingers stand still; with the lag compensation's larger command steps they move, the
#: estimate reads 0 or the 40 N limit, R_y at it jumps (to -1e5 at 0 N), and the PI (Kp 6 on
#: ln F) answers the estimate, not the load: a limit cycle, the pads' force swinging 12-35 N
#: (std 9 N) around a 16 N minimum while the box hangs in the hand (seed 0, uniform box, slow
#: lift, set-point 0.4: mean grip 1.65x the minimum, 1.50x expected from the set-point).  At
#: its own command (the compensator makes the pads follow it within ~4 ms): 1.43x slow / 1.37x
#: fast, max rotation 0.010 / 0.024 rad (0.007 / 0.010 with the estimate).  The swing is
#: smaller but NOT gone: pads' force std 8.6 N at 0.6-0.8 s (9.5 N with the estimate) and
#: 4.0 N at 1.2-1.5 s (8.8 N), slow lift; its cause is not resolved.  With the per-pad
#: stick/slip law (seed 0): set-point 0.4 1.43x slow / 1.35x fast (0.021 / 0.094 rad); at 0.3
#: the fast lift turns the box 0.14-0.16 rad (seeds 0-1; 1.32-1.33x) with the grip swinging
#: 9-31 N (10-90 %) at ~6 Hz while the box slides, 0.2 turns it 0.15-0.24 rad (1.33-1.36x).
#: Lower gains at 0.3 are too slow for a load that arrives in 20 ms: Kp 2.5 on ln F holds the
#: slow lift (1.30x, 0.013 rad) and drops the fast one, Kp 1.5 drops both.  With the lever
#: filter and the stiffer arm (:data:`LEVER_FILTER_S`, :data:`ARM_STIFFNESS_SCALE`; seed 0):
#: set-point 0.4 1.41x slow / 1.37x fast at 0.011 / 0.23 rad, 0.2 1.26x / 1.36x at 0.032 /
#: 0.27 rad -- the hand's shake on the wrist no longer adds margin at the lift-off.
LIFT_GSM_GRIP = "command"

#: Hydroelastic modulus of the table top in the lift runs (Pa): stiff (the object sinks
#: ~10 um into it) but a patch, not one point, carries the resting object.
TABLE_MODULUS_PA = 1e7

_TABLE_TOP_Z_M = 0.75  # the table of dual_arm.dmd.yaml: top surface at z = 0.75 m
_CLEARANCE_M = 2e-4  # the object starts this far above the table top (drops onto it)


@dataclass(frozen=True)
class LiftScenarioConfig:
    """Scenario (b) settings.

    Attributes
    ----------
    object_name : str
        A station object with a scenario of the same name.
    grasp_x_m : float
        ``^O x_H`` (off the mass centre: the lift loads the grasp in torsion too).
    speed : {"slow", "fast"}
        :data:`LIFT_SPEEDS`.
    lift_height_m : float
        Height of the lift.
    contact_force_N : float
        Grip while the object rests and the controller's start (seed 002: 1.2 N).
    settle_s, lift_delay_s, hold_s : float
        Set-up on the table, then the controller alone on the resting object, then the lift,
        then the object held up.
    model_mu : float or None
        Controllers' friction coefficient (None: the object's nominal one at the grasp).
    learned_model : str or None
        Path of a saved affordance model (``affordance fit``): the controllers' bounds are
        its lower bound at the grasp pose (:class:`~affordance.regulation.learned.
        LearnedGripModel`) instead of the pads' model at ``model_mu``.
    lever_filter_s : float
        Low-pass of the torsion's lever term in the wrench every controller sees (0: off;
        :data:`LEVER_FILTER_S`).
    arm_stiffness_scale : float
        The left arm's joint stiffness over the station's default (kp times this, kd times
        its square root; 1: the default; :data:`ARM_STIFFNESS_SCALE`).
    lag_compensation_s : float
        The gripper driver inverts the finger servo's force lag down to this time constant
        (0: off; :data:`LAG_COMPENSATION_S`), for every controller alike.
    inertia_compensation : bool
        Remove the hand's own inertia from the wrench the controllers see
        (:class:`~affordance.regulation.inertia.HandInertiaSystem`); the arm accelerates the
        0.6 kg hand at up to 4 m/s^2 in the fast lift.  It leaves the pads' load to 0.02 N
        (1.6 N off without it), but the fast lift's grip ratio with slipping avoidance does
        not change (seed 0: label box 1.35 -> 1.35, uniform 1.21 -> 1.21, cereal 1.22 ->
        1.22); that excess is sensor noise in the peak hold (noiseless: 1.23).  With the per-pad
        stick/slip law and the hold's gate it is worse: the cereal box's fast lift turns
        0.43-0.50 rad (seeds 0-2, two drop) -- the hand's inertia on the wrist is margin the
        lift-off uses.  Off by default.  Why the compensated lift-off slides (fast lift,
        seed 0; this paragraph was measured without the lever filter, ``lever_filter_s`` 0):
        with a NOISELESS sensor it drops the uniform and cereal boxes and turns the label box
        0.28 rad.  The pads' normal forces differ by 0.25-0.3 N at
        lift-off (the resting box's pre-load against the table, then its lateral
        acceleration: ``N_b - N_a`` is the ``f_x`` the wrist reads), so the weaker pad reaches
        ``mu_s N`` at 86-88 % of the mean grip's capacity; a slide, once begun, runs at the
        kinetic level, which ``alpha_s = 1.1 < mu_s / mu_k = 1.33`` cannot arrest while the
        LuGre observer does not see it.  Adding the weaker pad's deficit ``|f_x| / 2`` to the
        static term holds the cereal box on seed 0 (1.22x) but not on seeds 1-2 (0.47-0.48
        rad); compensating the torque alone drops the cereal box (0.35 rad).  Without the
        compensation, the label box's fast lift (1.32x, seed 0) takes its excess over 1.25x
        at the lift-off (+0.027 of the ratio), after the acceleration (+0.018) and as the arm
        stops (+0.040: the reading's torsion over-reads the pads' by up to 0.025 N m, the
        hand's rotational inertia), and gives 0.01 back while the box hangs still.  A 6 ms
        rate lead on the compensated load (``alpha_s f_nLS(w + 6 ms x max(dw/dt, 0))``, dw/dt
        from a 5 ms low-pass, in the command's maximum) stops the compensated lift-off's
        slides: fast lift, three objects x seeds 0-1, at most 0.005 rad, nothing dropped,
        uniform 1.22-1.23x, cereal 1.24x, but label box 1.36-1.37x (the derivative's noise).
        With a 10 ms low-pass and a dead band of 1-2 noise std, or only while the hold's gate
        sees the load move, the lead comes too late and the slides return (cereal box, seed
        1: 0.27-0.48 rad, dropped in three of the four variants tried).
    noise, seed
        Wrist-sensor noise and its seed.
    """

    object_name: str = "uniform_box"
    grasp_x_m: float = 0.03
    speed: str = "slow"
    lift_height_m: float = 0.08
    contact_force_N: float = 1.2
    settle_s: float = 0.2
    lift_delay_s: float = 0.2
    hold_s: float = 0.5
    model_mu: float | None = None
    learned_model: str | None = None
    wrench_filter_s: float = WRENCH_FILTER_S
    lever_filter_s: float = LEVER_FILTER_S
    arm_stiffness_scale: float = ARM_STIFFNESS_SCALE
    lag_compensation_s: float = LAG_COMPENSATION_S
    inertia_compensation: bool = False
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        as_nonnegative("wrench_filter_s", self.wrench_filter_s)
        as_nonnegative("lever_filter_s", self.lever_filter_s)
        as_nonnegative("lag_compensation_s", self.lag_compensation_s)
        if self.speed not in LIFT_SPEEDS:
            raise ValueError(f"speed must be one of {', '.join(LIFT_SPEEDS)}, got {self.speed!r}")
        for name in (
            "lift_height_m",
            "contact_force_N",
            "settle_s",
            "lift_delay_s",
            "arm_stiffness_scale",
        ):
            as_positive(name, getattr(self, name))
        as_nonnegative("hold_s", self.hold_s)
        check_model_choice(self.model_mu, self.learned_model)

    @property
    def lift_start_s(self) -> float:
        return self.settle_s + self.lift_delay_s

    @property
    def lift_duration_s(self) -> float:
        """Duration of the line (cruise distance + one ramp of 0.1 s)."""
        return self.lift_height_m / LIFT_SPEEDS[self.speed] + 0.1

    @property
    def duration_s(self) -> float:
        return self.lift_start_s + self.lift_duration_s + self.hold_s


def build_lift_loop(
    scenario,
    spec: ControllerSpec,
    model,
    config,
    speed_m_s: float,
    setup_force_N: float,
    *,
    inertia_compensation: bool = False,
    meshcat: Meshcat | None = None,
):
    """The closed loop of a lifting scenario: ``spec`` grips from ``config.settle_s``, the
    left arm lifts H straight up at ``speed_m_s`` for ``config.lift_duration_s`` from
    ``config.lift_start_s``, on the compliant table (:func:`compliant_table`).  ``config``
    also gives ``wrench_filter_s``, ``lever_filter_s`` and ``lag_compensation_s`` (the quick
    lift's and the pour's configs all do)."""

    def lift(station, context):
        return plan_line(
            station,
            SIDE,
            context,
            [0.0, 0.0, 1.0],
            speed_m_s,
            config.lift_duration_s,
            start_time_s=config.lift_start_s,
        )

    loop = build_closed_loop(
        scenario,
        [Phase(spec, config.settle_s)],
        model,
        setup_force_N=setup_force_N,
        arm_plan=lift,
        wrench_filter_s=config.wrench_filter_s,
        lever_filter_s=config.lever_filter_s,
        lag_compensation_s=config.lag_compensation_s,
        inertia_compensation=inertia_compensation,
        meshcat=meshcat,
    )
    compliant_table(loop)
    return loop


def record_lift(loop, truth, config, observers=()):
    """Run ``loop`` to ``config.duration_s`` with a :class:`Recorder` (slip reference at
    ``config.lift_start_s``) and ``observers``; returns ``(trace, wall time s)``."""
    rec = Recorder(loop, truth)
    steps = [rec, *observers]
    start = time.perf_counter()
    loop.advance(config.lift_start_s, steps)
    rec.set_reference()
    loop.advance(config.duration_s, steps)
    return rec.to_pandas(), time.perf_counter() - start


def run_quick_lift(
    config: LiftScenarioConfig,
    controller: ControllerSpec | str = "slip_avoidance",
    *,
    meshcat: Meshcat | None = None,
) -> RegulationRun:
    """Run scenario (b) with ``controller`` and score it from the lift's start (``meshcat``:
    an optional visualizer)."""
    spec = ControllerSpec(controller) if isinstance(controller, str) else controller
    c = config
    scenario_choice = {
        "release_time_constant_s": SLIP_RELEASE_S,
        "observer_filter_s": SLIP_OBSERVER_FILTER_S,
        "static_filter_s": SLIP_STATIC_FILTER_S,
        "hold_noise_sigmas": SLIP_HOLD_NOISE_SIGMAS,
        "transient_sigmas": SLIP_TRANSIENT_SIGMAS,
        "transient_hold_s": SLIP_TRANSIENT_HOLD_S,
        "gsm_grip": LIFT_GSM_GRIP,
    }  # the settings the spec leaves to the scenario (None)
    if c.lever_filter_s > 0.0:  # the hold's gate counts in the filtered torsion's noise
        scenario_choice["noise_std_tau_n_Nm"] = grasp_torsion_noise_std_Nm(c.lever_filter_s)
    spec = replace(spec, **{k: v for k, v in scenario_choice.items() if getattr(spec, k) is None})
    obj = object_spec_for(c.object_name)
    model, truth = _models(obj, c.grasp_x_m, c.model_mu, c.learned_model)
    if spec.name == "constant" and spec.constant_force_N is None:
        # "just sufficient for the weight at rest", with slipping avoidance's 10 % margin
        weight = obj.mass_kg * 9.81
        spec = ControllerSpec(
            "constant", constant_force_N=1.1 * truth.min_grip_force(weight, weight * c.grasp_x_m)
        )
    scenario = grasp_scenario(
        c.object_name, c.grasp_x_m, c.contact_force_N, noise=c.noise, seed=c.seed
    )
    scale_arm_gains(scenario, c.arm_stiffness_scale, [SIDE])
    X_WO = scenario.object.X_WO.GetDeterministicValue()
    p = X_WO.translation().copy()
    p[2] = _TABLE_TOP_Z_M + obj.size_m[2] / 2.0 + _CLEARANCE_M
    scenario.object.X_WO = Transform(RigidTransform(X_WO.rotation(), p))
    loop = build_lift_loop(
        scenario,
        spec,
        model,
        c,
        LIFT_SPEEDS[c.speed],
        c.contact_force_N,
        inertia_compensation=c.inertia_compensation,
        meshcat=meshcat,
    )
    trace, wall = record_lift(loop, truth, c)
    # the load is on the hand once the table no longer carries it: score from the lift on,
    # the grip ratio only where the hand carries at least half the weight
    scores = score_trace(trace, t_ref_s=c.lift_start_s)
    carried = trace[(trace["t"] > c.lift_start_s) & (trace["gt_f_t_N"] > 0.5 * obj.mass_kg * 9.81)]
    if len(carried):
        scores["mean_grip_force_ratio"] = float(
            carried["gt_grip_N"].mean() / carried["gt_min_grip_N"].mean()
        )
        scores["mean_min_grip_force_N"] = float(carried["gt_min_grip_N"].mean())
    result = RegulationResult(
        scenario="quick_lift",
        controller=spec.name,
        object=c.object_name,
        variant=c.speed,
        seed=c.seed,
        sim_time_s=c.duration_s,
        wall_time_s=wall,
        **scores,
    )
    return RegulationRun(result, trace)


def compliant_table(loop, modulus_Pa: float = TABLE_MODULUS_PA) -> int:
    """Make the station table's collision geometries compliant-hydroelastic in the loop's
    SceneGraph CONTEXT (friction and dissipation kept; the model files are untouched);
    returns how many geometries changed (0: the scenario has no table)."""
    station = loop.station
    plant, sg = station.plant, station.scene_graph
    if not plant.HasModelInstanceNamed("table"):
        return 0
    table = plant.GetModelInstanceByName("table")
    inspector = sg.model_inspector()
    sgc = sg.GetMyMutableContextFromRoot(loop.root_context)
    n = 0
    for index in plant.GetBodyIndices(table):
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            old = inspector.GetProximityProperties(g)
            props = ProximityProperties()
            for name in ("coulomb_friction", "hunt_crossley_dissipation"):
                if old.HasProperty("material", name):
                    props.AddProperty("material", name, old.GetProperty("material", name))
            hint = 0.02
            if old.HasProperty("hydroelastic", "resolution_hint"):
                hint = old.GetProperty("hydroelastic", "resolution_hint")
            AddCompliantHydroelasticProperties(hint, float(modulus_Pa), props)
            sg.AssignRole(sgc, plant.get_source_id(), g, props, RoleAssign.kReplace)
            n += 1
    return n
