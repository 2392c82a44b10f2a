"""Simulated 6-axis wrist force/torque sensor (ATI Mini45 class) from a weld joint's reaction.

[Vina] Sec. V: "7 DOF [arms] equipped with ATI Mini45 6-DOF force/torque sensors mounted at
the wrists and they are sampled at a 650 Hz frequency".  The sensor is a ``WeldJoint`` between
the arm's flange (joint PARENT) and the hand (joint CHILD); its sensor frame S is the joint's
child frame Jc.  Wrenches are 6-vectors ``[f_x, f_y, f_z, t_x, t_y, t_z]`` -- force first, in
N then N m, ATI's order and the library convention.

Sign: the sensor reports the load the HAND APPLIES TO THE FLANGE, ``W_S = -F_CJc_Jc`` where
``F_CJc_Jc`` is Drake's reaction on the child body (``get_reaction_forces_output_port``).  A
hand of mass m hanging still therefore reads ``f_S = R_WS^T (0, 0, -m g)``: m g pointing
DOWN in world-projected terms, like a real wrist sensor (and a scale).

Pipeline (:func:`add_wrist_ft_sensor`)::

    plant.reaction_forces -> WrenchFromReactions -> WristFTSensor -> "wrench_S" (noisy, 650 Hz)
                                                                  -> "wrench_S_true"

Taring, as on the robot, subtracts the mean reading over a window before the grasp
(:class:`Tare` on logged arrays, :class:`TareSystem` inside a diagram).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from affordance._validation import as_finite, as_nonnegative, as_positive
from affordance.sim.contact_truth import _cross

__all__ = [
    "WRENCH_NAMES",
    "FTSensorNoise",
    "Tare",
    "TareSystem",
    "WrenchFromReactions",
    "WristFTSensor",
    "add_wrist_ft_sensor",
    "gravity_wrench_S",
    "hand_momentum_W",
    "shift_wrench",
]

#: Names of the six wrench components, in order.
WRENCH_NAMES = ("fx", "fy", "fz", "tx", "ty", "tz")

_SAMPLE_TOL = 1e-6  # |t * rate - k| below this means "t is sample instant k"
_BLOCK = 4096  # noise samples drawn per Philox stream


@lru_cache(maxsize=8)
def _noise_block(seed: int, block: int) -> np.ndarray:
    """Standard normals of samples ``block * 4096 ...``, shape (4096, 12), read-only."""
    if block < 0:
        raise ValueError(f"sample index must be >= 0, got block {block!r}")
    bits = np.random.Philox(key=seed % 2**64, counter=[block, 0, 0, 0])
    z = np.random.Generator(bits).standard_normal((_BLOCK, 12))
    z.flags.writeable = False
    return z


class WrenchFromReactions(LeafSystem):
    """One joint's reaction as the load its child exerts on its parent, ``[force, torque]``.

    Input port ``"reaction_forces"``: the plant's ``get_reaction_forces_output_port()`` (a list
    of ``SpatialForce`` ``F_CJc_Jc`` indexed by ``JointIndex``).  Output port ``"wrench"``:
    ``-[f, tau]`` of the selected joint, i.e. the force and the moment about Jc's origin that
    the child body C exerts on the parent, expressed in Jc (the sensor frame S when C is the
    hand).  No noise, no sampling (it is evaluated from the plant's sampled outputs).
    """

    def __init__(self, joint_index) -> None:
        super().__init__()
        self._joint = int(joint_index)
        self.DeclareAbstractInputPort("reaction_forces", AbstractValue.Make([SpatialForce()]))
        self.DeclareVectorOutputPort("wrench", 6, self._calc_wrench)

    def _calc_wrench(self, context, output: BasicVector) -> None:
        forces = self.get_input_port(0).Eval(context)
        if self._joint >= len(forces):
            raise ValueError(
                f"joint_index {self._joint} out of range for {len(forces)} reaction forces"
            )
        F = forces[self._joint]
        output.SetFromVector(-np.concatenate([F.translational(), F.rotational()]))


@dataclass(frozen=True)
class FTSensorNoise:
    """Additive noise, bias drift and quantization of a 6-axis F/T sensor, per axis.

    Each sample is ``q * round((w + b_k + n_k) / q)`` with white Gaussian noise
    ``n_k ~ N(0, std^2)`` and a bias random walk ``b_k = b_{k-1} + N(0, drift^2 / rate)``
    (``drift`` in units per sqrt(s), ``b_0 = 0``); an axis with ``q = 0`` is not quantized.

    Defaults: ATI Mini45, calibration SI-145-5, whose data sheet lists a resolution of
    1/16 N (Fx, Fy, Fz) and 1/752 N m (Tx, Ty; ATI gives 1/1504 N m for Tz, here rounded up
    to the same 1/752 N m) with its 16-bit DAQ.  ATI defines resolution as the smallest
    change that can be resolved above the noise, so the noise std is set to about half a
    count: 0.03 N and 0.0005 N m.  No drift by default.  (For SI-290-10 the counts are twice
    as large: 1/8 N, 1/376 N m.)
    """

    force_std_N: float = 0.03
    torque_std_Nm: float = 0.0005
    force_step_N: float = 1.0 / 16.0
    torque_step_Nm: float = 1.0 / 752.0
    force_drift_N_per_sqrt_s: float = 0.0
    torque_drift_Nm_per_sqrt_s: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "force_std_N",
            "torque_std_Nm",
            "force_step_N",
            "torque_step_Nm",
            "force_drift_N_per_sqrt_s",
            "torque_drift_Nm_per_sqrt_s",
        ):
            as_nonnegative(name, getattr(self, name))
        per_axis = {
            "_std": (self.force_std_N, self.torque_std_Nm),
            "_step": (self.force_step_N, self.torque_step_Nm),
            "_drift": (self.force_drift_N_per_sqrt_s, self.torque_drift_Nm_per_sqrt_s),
        }
        for name, (f, t) in per_axis.items():
            a = np.repeat([float(f), float(t)], 3)
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    @classmethod
    def noiseless(cls) -> FTSensorNoise:
        """No noise, no drift, no quantization (the reading is the true wrench)."""
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def std(self) -> np.ndarray:
        """White-noise std per axis, shape (6,)."""
        return self._std

    @property
    def step(self) -> np.ndarray:
        """Quantization step per axis, shape (6,) (0 = none)."""
        return self._step

    @property
    def drift(self) -> np.ndarray:
        """Bias random-walk intensity per axis, shape (6,), units per sqrt(s)."""
        return self._drift

    def sample_noise(self, seed: int, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The standard normal draws ``(white, drift)`` of sample ``k`` (both shape (6,)).

        A pure function of ``(seed, k)`` (counter-based Philox streams, one per block of
        4096 samples), so a sample's noise does not depend on how often or in what order
        the simulator evaluates the sensor.

        >>> a = FTSensorNoise().sample_noise(7, 5000)
        >>> bool(np.array_equal(a[0], FTSensorNoise().sample_noise(7, 5000)[0]))
        True
        """
        z = _noise_block(int(seed), int(k) // _BLOCK)[int(k) % _BLOCK]
        return z[:6], z[6:]

    def measure(self, true_wrench, seed: int, rate_hz: float = 650.0) -> np.ndarray:
        """The readings of samples ``k = 0 .. n-1`` from their true wrenches (n, 6) at once.

        The same numbers as :class:`WristFTSensor` reads at its sample instants (white noise
        and bias walk of :meth:`sample_noise`, ``b_0 = 0``, then :meth:`apply`), for a
        record that holds the true wrench of every sample from k = 0: what a sensor
        recorded in the step loop (:class:`affordance.world.ft.WristFTRecord`) costs no
        Python per step beyond reading the wrench.
        """
        w = as_finite("true_wrench", true_wrench, ndim=2)
        if w.shape[1:] != (6,):
            raise ValueError(f"true_wrench must have shape (n, 6), got {w.shape}")
        n = w.shape[0]
        if n == 0:
            return w.copy()
        z = np.concatenate([_noise_block(int(seed), b) for b in range((n - 1) // _BLOCK + 1)])
        white, walk = z[:n, :6], z[:n, 6:]
        bias = np.zeros((n, 6))
        drift_step = self._drift * np.sqrt(1.0 / float(as_positive("rate_hz", rate_hz)))
        if drift_step.any():  # b_k = b_{k-1} + drift_step walk_k (k > 0), summed in order
            bias[1:] = np.add.accumulate(drift_step * walk[1:], axis=0)
        return self.apply(w, bias, white)

    def apply(self, wrench: np.ndarray, bias: np.ndarray, white: np.ndarray) -> np.ndarray:
        """Add ``bias`` and ``std * white`` to ``wrench`` and quantize, shape (6,) (or rows of
        them, (n, 6))."""
        w = np.asarray(wrench, dtype=float) + bias + self._std * white
        step = self._step
        if step.all():
            return step * np.round(w / step)
        q = step > 0
        w[..., q] = step[q] * np.round(w[..., q] / step[q])
        return w


class WristFTSensor(LeafSystem):
    """A sampled 6-axis F/T sensor: true wrench in, noisy quantized wrench out at ``rate_hz``.

    Input port ``"wrench"``: the true wrench in S (from :class:`WrenchFromReactions`).
    Output ports: ``"wrench_S"`` (noise, bias drift, quantization; :class:`FTSensorNoise`) and
    ``"wrench_S_true"`` (noiseless), both ``[f(3), t(3)]``.

    Sampling is exact: sample ``k`` is taken at ``t_k = k / rate_hz`` from the plant state at
    ``t_k`` and held until ``t_{k+1}`` (zero-order hold).  A logger that publishes at the same
    instants (``LogVectorOutput(port, builder, 1 / rate_hz)``) records sample k at t_k:
    publish events at ``t_k`` run before the discrete updates at ``t_k``, so at a sample
    instant not yet latched the output is computed from the input directly, and the periodic
    update at ``t_k`` then latches that same value.  The discrete state is
    ``[k_last, bias(6), wrench_S(6), wrench_S_true(6)]``; the noise of sample k is a pure
    function of ``(seed, k)``, so runs are reproducible and contexts may be cloned.
    """

    def __init__(
        self, *, rate_hz: float = 650.0, noise: FTSensorNoise | None = None, seed: int = 0
    ) -> None:
        super().__init__()
        self._rate = float(as_positive("rate_hz", rate_hz))
        self._period = 1.0 / self._rate
        self._noise = FTSensorNoise() if noise is None else noise
        self._seed = int(seed)
        self._memo = None  # (inputs, result) of the last sample computed: a pure cache
        self._drift_step = self._noise.drift * np.sqrt(self._period)
        self._drifts = bool(self._drift_step.any())
        self.DeclareVectorInputPort("wrench", 6)
        x0 = np.zeros(19)
        x0[0] = -1.0  # no sample latched yet
        self._state = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._latch)
        self.DeclareVectorOutputPort("wrench_S", 6, self._calc_measured)
        self.DeclareVectorOutputPort("wrench_S_true", 6, self._calc_true)

    @property
    def rate_hz(self) -> float:
        return self._rate

    @property
    def noise(self) -> FTSensorNoise:
        return self._noise

    @property
    def seed(self) -> int:
        return self._seed

    def _sample_index(self, t: float) -> int | None:
        k = round(t * self._rate)
        return k if abs(t * self._rate - k) < _SAMPLE_TOL else None

    def _sample(self, context, k: int, x: np.ndarray) -> np.ndarray:
        """[bias, measured, true] of sample k from the input and the previous bias in x."""
        true = self.get_input_port(0).Eval(context)
        key = (k, true.tobytes(), x[1:7].tobytes())
        if self._memo is not None and self._memo[0] == key:  # same inputs, same sample
            return self._memo[1]
        white, walk = self._noise.sample_noise(self._seed, k)
        bias = x[1:7] + self._drift_step * walk if k > 0 and self._drifts else x[1:7]
        out = np.concatenate([bias, self._noise.apply(true, bias, white), true])
        self._memo = (key, out)
        return out

    def _current(self, context) -> np.ndarray:
        x = context.get_discrete_state(self._state).get_value()
        k = self._sample_index(context.get_time())
        if k is not None and k != int(x[0]):  # a sample instant not yet latched
            return self._sample(context, k, x)
        return x[1:]

    def _latch(self, context, discrete_state) -> None:
        x = context.get_discrete_state(self._state).get_value()
        k = self._sample_index(context.get_time())
        if k is None:  # cannot happen for a periodic event; keep the state unchanged
            return
        out = np.concatenate([[float(k)], self._sample(context, k, x)])
        discrete_state.get_mutable_vector(self._state).SetFromVector(out)

    def _calc_measured(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._current(context)[6:12])

    def _calc_true(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._current(context)[12:18])


def shift_wrench(wrench, p_SQ_m) -> np.ndarray:
    """Re-express a wrench ``[f, t]`` about the point Q: ``t_Q = t_S - p_SQ x f`` (frame S).

    Vectorized over rows of ``wrench`` (shape (..., 6)); ``p_SQ_m`` is the position of Q in S.

    >>> shift_wrench([0.0, 0.0, -1.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0])
    array([ 0. ,  0. , -1. ,  0. , -0.1,  0. ])
    """
    w = as_finite("wrench", wrench)
    p = as_finite("p_SQ_m", p_SQ_m)
    if w.shape[-1:] != (6,) or p.shape != (3,):
        raise ValueError(f"need wrench (..., 6) and p_SQ_m (3,), got {w.shape} and {p.shape}")
    out = w.copy()
    out[..., 3:] = w[..., 3:] - np.cross(p, w[..., :3])
    return out


def gravity_wrench_S(mass_kg, p_SCm_m, R_WS, gravity_W=(0.0, 0.0, -9.81)) -> np.ndarray:
    """The sensor reading a mass at rest causes: ``f = m R_WS^T g_W``, ``t = p_SCm x f``.

    With the sign of :class:`WrenchFromReactions` (the load on the flange), a mass hanging
    below the sensor reads its weight pointing down.  ``R_WS`` is one rotation matrix (3, 3)
    or a stack (n, 3, 3); ``p_SCm_m`` is the mass centre in S.  Used to compensate the hand's
    own weight when the wrist rotates after the tare.

    >>> gravity_wrench_S(0.1, [0.0, 0.0, -0.05], np.eye(3)).round(6)
    array([ 0.   ,  0.   , -0.981,  0.   ,  0.   ,  0.   ])
    """
    m = float(as_nonnegative("mass_kg", mass_kg))
    p = as_finite("p_SCm_m", p_SCm_m)
    R = as_finite("R_WS", R_WS)
    g = as_finite("gravity_W", gravity_W)
    if R.shape[-2:] != (3, 3) or p.shape != (3,) or g.shape != (3,):
        raise ValueError(f"need R_WS (..., 3, 3), p_SCm_m (3,), gravity_W (3,), got {R.shape}")
    f = m * np.einsum("...ji,j->...i", R, g)  # R^T g
    return np.concatenate([f, np.cross(p, f)], axis=-1)


def add_wrist_ft_sensor(
    builder,
    plant,
    weld_joint,
    *,
    rate_hz: float = 650.0,
    noise: FTSensorNoise | None = None,
    seed: int = 0,
    name: str = "wrist_ft",
) -> WristFTSensor:
    """Add a wrist F/T sensor on ``weld_joint`` (parent = arm flange, child = hand).

    Adds ``WrenchFromReactions`` (named ``name + "_reaction"``) and a :class:`WristFTSensor`
    (named ``name``) to ``builder`` and connects the plant's reaction-forces port.  The sensor
    frame S is the weld's child frame Jc.  ``noise=None`` means the ATI Mini45 default
    (:class:`FTSensorNoise`); pass ``FTSensorNoise.noiseless()`` for none.  Returns the sensor;
    its output ports are ``"wrench_S"`` and ``"wrench_S_true"``.

    The plant must be discrete with a time step that divides ``1 / rate_hz`` (e.g. 1/650 s or
    1/1300 s at 650 Hz) for every sample to see a freshly stepped plant state.
    """
    if not plant.is_finalized():
        raise ValueError("add_wrist_ft_sensor needs a finalized plant")
    if weld_joint.type_name() != "weld":
        raise ValueError(f"weld_joint must be a WeldJoint, got a {weld_joint.type_name()!r} joint")
    reaction = builder.AddNamedSystem(name + "_reaction", WrenchFromReactions(weld_joint.index()))
    sensor = builder.AddNamedSystem(name, WristFTSensor(rate_hz=rate_hz, noise=noise, seed=seed))
    builder.Connect(plant.get_reaction_forces_output_port(), reaction.get_input_port())
    builder.Connect(reaction.get_output_port(), sensor.get_input_port())
    return sensor


@dataclass
class Tare:
    """Tare a logged wrench: subtract its mean over a window before the grasp.

    Like the robot's F/T driver, ``fit`` averages the reading over ``[start_s, end_s)`` (hand
    empty, at rest) and ``transform`` subtracts that offset, leaving only the load of what
    the hand then grasps (the hand's own weight and the sensor bias removed).

    >>> t = np.arange(10) / 650.0
    >>> w = np.tile([1.0, 0, 0, 0, 0, 0.5], (10, 1))
    >>> tare = Tare(0.0, 5 / 650.0).fit(t, w)
    >>> tare.offset_
    array([1. , 0. , 0. , 0. , 0. , 0.5])
    >>> float(np.abs(tare.transform(w)).max())
    0.0
    """

    start_s: float
    end_s: float
    offset_: np.ndarray = field(default=None, init=False, repr=False)
    n_samples_: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        as_finite("start_s", self.start_s)
        as_finite("end_s", self.end_s)
        if not self.end_s > self.start_s:
            raise ValueError(f"end_s must be > start_s, got {self.end_s!r} <= {self.start_s!r}")

    def fit(self, time_s, wrench) -> Tare:
        t = as_finite("time_s", time_s, ndim=1)
        w = as_finite("wrench", wrench, ndim=2)
        if w.shape != (t.size, 6):
            raise ValueError(f"wrench must have shape ({t.size}, 6), got {w.shape}")
        inside = (t >= self.start_s) & (t < self.end_s)
        if not inside.any():
            raise ValueError(
                f"no samples in the tare window [{self.start_s!r}, {self.end_s!r}) "
                f"(time_s spans [{t.min() if t.size else np.nan}, "
                f"{t.max() if t.size else np.nan}])"
            )
        self.offset_ = w[inside].mean(axis=0)
        self.n_samples_ = int(inside.sum())
        return self

    def transform(self, wrench) -> np.ndarray:
        if self.offset_ is None:
            raise ValueError("Tare is not fitted; call fit(time_s, wrench) first")
        w = as_finite("wrench", wrench)
        if w.shape[-1:] != (6,):
            raise ValueError(f"wrench must end in 6 components, got shape {w.shape}")
        return w - self.offset_

    def fit_transform(self, time_s, wrench) -> np.ndarray:
        return self.fit(time_s, wrench).transform(wrench)


class TareSystem(LeafSystem):
    """Online tare: ``"wrench_tared" = "wrench" - mean of "wrench" over [start_s, end_s)``.

    Samples the input at ``rate_hz`` (instants ``k / rate_hz``) inside the window; before the
    window has closed the offset is zero.  Connect it to ``WristFTSensor``'s ``"wrench_S"``.
    State: ``[sum(6), count]``.
    """

    def __init__(self, start_s: float, end_s: float, *, rate_hz: float = 650.0) -> None:
        super().__init__()
        self._tare = Tare(start_s, end_s)  # validates the window
        period = 1.0 / float(as_positive("rate_hz", rate_hz))
        self.DeclareVectorInputPort("wrench", 6)
        self._state = self.DeclareDiscreteState(7)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._accumulate)
        self.DeclareVectorOutputPort("wrench_tared", 6, self._calc_tared)

    def _accumulate(self, context, discrete_state) -> None:
        t = context.get_time()
        if self._tare.start_s <= t < self._tare.end_s:
            x = context.get_discrete_state(self._state).get_value()
            w = self.get_input_port(0).Eval(context)
            discrete_state.get_mutable_vector(self._state).SetFromVector(
                np.concatenate([x[:6] + w, [x[6] + 1.0]])
            )

    def _calc_tared(self, context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._state).get_value()
        w = self.get_input_port(0).Eval(context)
        closed = context.get_time() >= self._tare.end_s and x[6] > 0
        output.SetFromVector(w - x[:6] / x[6] if closed else w)


def hand_momentum_W(bodies, inertias, context) -> np.ndarray:
    """Spatial momentum ``[linear, angular]`` of ``bodies`` about the world origin, in W:
    what hangs below a wrist sensor moves with ``dL/dt`` of it (the reading's inertial part).

    ``inertias``: each body's spatial inertia about its origin, in its own frame;
    ``context``: a plant context holding the joint states.
    """
    lin, ang = np.zeros(3), np.zeros(3)
    for body, M_BBo_B in zip(bodies, inertias, strict=True):
        X_WB = body.EvalPoseInWorld(context)
        L = M_BBo_B.ReExpress(X_WB.rotation()) * body.EvalSpatialVelocityInWorld(context)
        lin += L.translational()
        ang += L.rotational() + _cross(X_WB.translation(), L.translational())
    return np.concatenate([lin, ang])
