"""The affordance model: two slip-bound GPs and a limit-surface shape, queried for a wrench.

[Vina] Sec. IV: once f_slip and tau_slip are learned against the grasp pose, a measured
wrench w* in the hand frame H tells how close the object is to slipping (Eq. 9-10), and
which way it would go.  Here the surface spanned by the GPs' *lower* bounds
(mean - k sigma; k = 2 as in [Vina] Fig. 10) decides ``safe``; the full predictive
distribution gives ``slip_probability``; the generalized safety margins of [Bogaard] Eq. 5
measure the distance to slip along torque and force.

Grip force.  The GPs are trained at one grip force f_n0 (the campaign's).  At another grip
force f_n the limits scale with the friction laws of [Vina] Eqs. 2-3: the force limit as
f_n / f_n0 (Coulomb) and the torque limit as (f_n / f_n0)^k, with k the torsional exponent
of the pads (5/4 for Drake's hydroelastic sphere pads, 4/3 for a Hertz contact).  Mean and
standard deviation scale alike, so the lower bounds do too; the minimum grip force for a
load is the smallest f_n whose lower-bound surface holds it with the asked margin.

Wrench convention: ``[f_x, f_y, f_z, t_x, t_y, t_z]`` in H (N, N m), x_H the grasp axis
(pad normal and rotation axis, [Vina] Fig. 5); the tangential force is
f_t = |(f_y, f_z)| and the torsional moment tau_n = |t_x|.  f_x (squeeze) and t_y, t_z
(bending, bounded by the hand's geometry, [Vina] Sec. III-B-2) do not enter.
"""

from __future__ import annotations

import numpy as np

from affordance._validation import as_finite, as_positive
from affordance.gp import SlipBoundGP
from affordance.query import fast, io
from affordance.query.batch import margins, min_grip, shape_ops
from affordance.query.probability import slip_probability_unchecked
from affordance.query.report import QueryReport
from affordance.query.shapes import SHAPES, normalized_boundary, unit_shape
from affordance.query.trust import (
    DEFAULT_GRIP_TRUST_FACTOR,
    GRIP_HIGH,
    GRIP_LOW,
    NO_BOUND,
    POSE,
    STD_F,
    STD_TAU,
    check_magnitudes,
    explain_all,
    trusted_grip_range,
)

__all__ = ["AffordanceModel"]

_TIE = 1e-9
_MODES = np.array(["translate", "rotate"])


class AffordanceModel:
    """Answer "is this wrench safe, with what probability and margin, will it translate or rotate".

    Parameters
    ----------
    f_slip_gp, tau_slip_gp : SlipBoundGP
        Fitted GPs of the slip force (N) and slip torque (N m) against grasp-pose features
        (the same features, e.g. ^O x_H of [Vina] Eq. 7).
    training_grip_force_N : float
        Grip force at which the training slip events were measured.
    surface : {"linear", "elliptic", "virtual", "fitted"}
        Limit-surface shape: linear ([Vina] Eq. 10, the paper's), elliptic ([Bogaard]
        Fig. 2), virtual ([Costanzo] Sec. II-A, the integrated patch; ``pressure``), or a
        superellipse with exponent ``fitted_exponent`` fitted to combined-load slip events.
    torsion_exponent : float
        k of tau_slip ~ f_n^k used to move the torque limit to another grip force.
    k_sigma : float
        Width of the safe bound in predictive standard deviations.
    max_std_ratio : float
        A query whose latent GP std exceeds this fraction of the GP's prior std sigma_f (for
        either GP) is extrapolating.
    pose_tolerance : float
        Fraction of each feature's training range allowed beyond it before a pose counts as
        outside the training data.
    pressure : str
        Pressure distribution of the virtual surface ("uniform" or "hertz").
    fitted_exponent : float
        Exponent p of the fitted superellipse (1 = linear, 2 = ellipse).
    n_nodes : int
        Quadrature nodes of the slip probability.
    grip_trust_factor : float
        A grip force outside ``[g0 / c, min(g0 c, 40 N)]`` (``g0`` the training grip force,
        ``c`` this factor, default 2) is extrapolating: :mod:`affordance.query.trust`.
    adequacy_notes : sequence of str
        Why the fit cannot vouch for its bounds (:mod:`affordance.pipeline.gpfit`: ML-II
        calling structure noise, leave-one-out residuals too large for the measured
        noise); empty for an adequate model.  A model with notes answers every query
        ``safe=False`` with ``model_adequate=False``: it cannot vouch for a bound, however
        small its slip probability.
    """

    def __init__(
        self,
        f_slip_gp: SlipBoundGP,
        tau_slip_gp: SlipBoundGP,
        *,
        training_grip_force_N: float,
        surface: str = "linear",
        torsion_exponent: float = 1.25,
        k_sigma: float = 2.0,
        max_std_ratio: float = 0.5,
        pose_tolerance: float = 0.0,
        pressure: str = "uniform",
        fitted_exponent: float = 2.0,
        n_nodes: int = 32,
        grip_trust_factor: float = DEFAULT_GRIP_TRUST_FACTOR,
        adequacy_notes=(),
    ):
        if isinstance(adequacy_notes, str) or not all(isinstance(n, str) for n in adequacy_notes):
            raise ValueError(f"adequacy_notes must be a list of strings, got {adequacy_notes!r}")
        self.adequacy_notes = tuple(adequacy_notes)
        if surface not in SHAPES:
            raise ValueError(f"surface must be one of {SHAPES}, got {surface!r}")
        for name, gp in (("f_slip_gp", f_slip_gp), ("tau_slip_gp", tau_slip_gp)):
            if not hasattr(gp, "predictor_"):
                raise ValueError(f"{name} must be a fitted SlipBoundGP (call fit first)")
        if f_slip_gp.n_features_in_ != tau_slip_gp.n_features_in_:
            raise ValueError(
                f"f_slip_gp and tau_slip_gp must use the same pose features, got "
                f"{f_slip_gp.n_features_in_} and {tau_slip_gp.n_features_in_}"
            )
        self.f_slip_gp = f_slip_gp
        self.tau_slip_gp = tau_slip_gp
        self.training_grip_force_N = float(
            as_positive("training_grip_force_N", training_grip_force_N)
        )
        self.surface = surface
        self.torsion_exponent = float(as_positive("torsion_exponent", torsion_exponent))
        self.k_sigma = float(as_positive("k_sigma", k_sigma))
        self.max_std_ratio = float(as_positive("max_std_ratio", max_std_ratio))
        self.pose_tolerance = float(as_finite("pose_tolerance", pose_tolerance))
        self.pressure = pressure
        self.fitted_exponent = float(fitted_exponent)
        self.n_nodes = int(n_nodes)
        self.grip_trust_factor = float(as_positive("grip_trust_factor", grip_trust_factor))
        if self.grip_trust_factor < 1.0:
            raise ValueError(f"grip_trust_factor must be >= 1, got {grip_trust_factor!r}")
        self.trusted_grip_range_N = trusted_grip_range(
            self.training_grip_force_N, self.grip_trust_factor
        )
        self.shape_ = unit_shape(surface, exponent=self.fitted_exponent, pressure=pressure)
        self._h = normalized_boundary(self.shape_)
        self._ops = shape_ops(surface, self.fitted_exponent, self.shape_, self._h)
        X = np.vstack([f_slip_gp.X_train_, tau_slip_gp.X_train_])
        span = X.max(axis=0) - X.min(axis=0)
        self.pose_low_ = X.min(axis=0) - self.pose_tolerance * span
        self.pose_high_ = X.max(axis=0) + self.pose_tolerance * span

    # ------------------------------------------------------------------ inputs
    @property
    def model_adequate(self) -> bool:
        """Whether the fit vouches for its bounds (no :attr:`adequacy_notes`)."""
        return not self.adequacy_notes

    @property
    def n_features_in_(self) -> int:
        return int(self.f_slip_gp.n_features_in_)

    def _poses(self, grasp_pose) -> np.ndarray:
        X = as_finite("grasp_pose", grasp_pose)
        d = self.n_features_in_
        if X.ndim == 0:
            X = X.reshape(1, 1)
        elif X.ndim == 1:
            X = X.reshape(-1, 1) if d == 1 else X.reshape(1, -1)
        if X.ndim != 2 or X.shape[1] != d:
            raise ValueError(
                f"grasp_pose must have {d} feature(s) per pose (shape (n, {d})), got shape "
                f"{np.shape(grasp_pose)}"
            )
        check_magnitudes(X, None, None)
        return X

    def _wrenches(self, wrench_H, n: int) -> np.ndarray:
        W = as_finite("wrench_H", wrench_H)
        if W.shape[-1:] != (6,) or W.ndim > 2:
            raise ValueError(
                f"wrench_H must be a 6-vector [fx, fy, fz, tx, ty, tz] or shape (n, 6), got "
                f"shape {W.shape}"
            )
        W = np.atleast_2d(W)
        if W.shape[0] not in (1, n) and n != 1:
            raise ValueError(f"wrench_H has {W.shape[0]} rows but {n} grasp poses were given")
        check_magnitudes(np.zeros((0, 1)), W, None)
        return W

    # ------------------------------------------------------------------ limits
    def slip_limits(self, grasp_pose, grip_force_N=None):
        """Predictive ``(f_mean, f_std, tau_mean, tau_std, extrapolating)`` at poses and grip.

        The std is that of a new slip observation (latent + noise): the threshold a new
        push at this pose will meet.
        """
        X = self._poses(grasp_pose)
        g = self._grip(grip_force_N, X.shape[0])
        mf, sf, mt, st, codes = self._limits(X, g)
        return mf, sf, mt, st, codes != 0

    def _grip(self, grip_force_N, n: int) -> np.ndarray:
        if grip_force_N is None:
            return np.full(n, self.training_grip_force_N)
        g = np.atleast_1d(as_positive("grip_force_N", grip_force_N)).astype(float)
        if g.size not in (1, n):
            raise ValueError(f"grip_force_N has {g.size} values but {n} grasp poses were given")
        check_magnitudes(np.zeros((0, 1)), None, g)
        return np.broadcast_to(g, (n,)).copy()

    def _limits(self, X: np.ndarray, g: np.ndarray):
        pf, pt = self.f_slip_gp.predictor_, self.tau_slip_gp.predictor_
        mf, sf = pf.predict_batch(X, return_std=True, kind="observation")
        mt, st = pt.predict_batch(X, return_std=True, kind="observation")
        lf = np.sqrt(np.maximum(sf * sf - pf.noise_var, 0.0))  # latent std
        lt = np.sqrt(np.maximum(st * st - pt.noise_var, 0.0))
        # what the model was not trained on: bits of affordance.query.trust.FLAGS
        g_lo, g_hi = self.trusted_grip_range_N
        codes = np.where(np.any((self.pose_low_ > X) | (self.pose_high_ < X), axis=1), POSE, 0)
        codes |= np.where(lf > self.max_std_ratio * self.f_slip_gp.sigma_f_, STD_F, 0)
        codes |= np.where(lt > self.max_std_ratio * self.tau_slip_gp.sigma_f_, STD_TAU, 0)
        codes |= np.where(g < g_lo, GRIP_LOW, 0) | np.where(g > g_hi, GRIP_HIGH, 0)
        s = g / self.training_grip_force_N
        sk = s**self.torsion_exponent
        return mf * s, sf * s, mt * sk, st * sk, codes

    # ------------------------------------------------------------------ query
    def query(self, grasp_pose, wrench_H, grip_force_N=None, *, margin: float = 0.0) -> QueryReport:
        """Evaluate loads at grasp poses; vectorized over ``n`` queries.

        Parameters
        ----------
        grasp_pose : array_like, shape (n, d) or (n,) for one feature
        wrench_H : array_like, shape (6,) or (n, 6)
            ``[fx, fy, fz, tx, ty, tz]`` in the hand frame H (N, N m).
        grip_force_N : float or array_like (n,), optional
            Default: the training grip force.
        margin : float in [0, 1)
            Margin for ``min_grip_force_N``: the load must sit at ``1 - margin`` of the
            lower-bound boundary along its ray.

        Returns
        -------
        QueryReport
        """
        if not 0.0 <= float(margin) < 1.0:
            raise ValueError(f"margin must be in [0, 1), got {margin!r}")
        X = self._poses(grasp_pose)
        W = self._wrenches(wrench_H, X.shape[0])
        n = max(X.shape[0], W.shape[0])
        X = np.broadcast_to(X, (n, X.shape[1]))
        W = np.broadcast_to(W, (n, 6))
        g = self._grip(grip_force_N, n)
        f = np.hypot(W[:, 1], W[:, 2])  # f_t = |(f_y, f_z)| (hand_loads, normal axis x_H)
        tau = np.abs(W[:, 3])  # tau_n = |t_x|
        mf, sf, mt, st, codes = self._limits(X, g)
        k = self.k_sigma
        f_lo = np.maximum(mf - k * sf, 0.0)
        t_lo = np.maximum(mt - k * st, 0.0)
        ops = self._ops
        held = (f_lo > 0) & (t_lo > 0)
        codes = codes | np.where(held, 0, NO_BOUND)
        extrap = codes != 0
        x_ok, y_ok, lam, n_f, n_t = _normalized(ops, held, f, tau, f_lo, t_lo)
        r_y, r_x, rotate, max_f, max_t = _on_shape(ops, held, x_ok, y_ok, lam, n_f, n_t, f_lo, t_lo)
        if not held.all():
            lam = np.where(held, lam, np.inf)
            rotate = np.where(held, rotate, tau > f)
        safe = held & (lam <= 1.0) & ~extrap & self.model_adequate
        p = slip_probability_unchecked(f, tau, mf, sf, mt, st, self._h, n_nodes=self.n_nodes)
        mode = _MODES.take(rotate.view(np.uint8))  # "rotate" where True, else "translate"
        kt = self.torsion_exponent
        with np.errstate(divide="ignore", invalid="ignore"):  # used where held, lam > 0
            slope = (x_ok * n_f + kt * y_ok * n_t) / lam
        g_min = min_grip(ops, f, tau, f_lo / g, t_lo / g**kt, kt, 1.0 - margin, (g, lam, slope))
        lam = np.where(held | (f > 0) | (tau > 0), lam, 0.0)
        return QueryReport(
            safe=safe,
            slip_probability=p,
            R_y=r_y,
            R_x=r_x,
            load_ratio=lam,
            slip_mode=mode,
            max_translation_force_N=max_f,
            max_rotation_torque_Nm=max_t,
            min_grip_force_N=g_min,
            extrapolating=extrap,
            extrapolation_reason=explain_all(codes, self),
            tangential_force_N=f,
            torsion_Nm=tau,
            f_slip_mean_N=mf,
            f_slip_std_N=sf,
            tau_slip_mean_Nm=mt,
            tau_slip_std_Nm=st,
            f_slip_lower_N=f_lo,
            tau_slip_lower_Nm=t_lo,
            grip_force_N=g,
            model_adequate=np.full(n, self.model_adequate),
        )

    def query_one(self, grasp_pose: float, wrench_H, grip_force_N: float | None = None) -> dict:
        """One query on floats through the fast path (:mod:`affordance.query.fast`).

        Returns the fields of :class:`QueryReport` as a dict of Python scalars; for a 1-D
        pose and the linear, elliptic or fitted shape it takes ~20 µs.
        """
        return fast.query_one(self, grasp_pose, wrench_H, grip_force_N)

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> None:
        """Write the model to one versioned file (see :mod:`affordance.query.io`)."""
        io.save_affordance_model(self, path)

    @classmethod
    def load(cls, path, *, means: dict | None = None) -> AffordanceModel:
        """Read a model written by :meth:`save`; a damaged or wrong file raises a clear error.

        ``means``: ``{"f_slip": fn, "tau_slip": fn}`` for GPs fitted with a custom prior mean
        (a file holds no code; :mod:`affordance.query.io`).
        """
        return io.load_affordance_model(path, cls=cls, means=means)

    def settings(self) -> dict:
        """The constructor settings (without the GPs), JSON-ready."""
        return {
            "training_grip_force_N": self.training_grip_force_N,
            "surface": self.surface,
            "torsion_exponent": self.torsion_exponent,
            "k_sigma": self.k_sigma,
            "max_std_ratio": self.max_std_ratio,
            "pose_tolerance": self.pose_tolerance,
            "pressure": self.pressure,
            "fitted_exponent": self.fitted_exponent,
            "n_nodes": self.n_nodes,
            "grip_trust_factor": self.grip_trust_factor,
            "adequacy_notes": list(self.adequacy_notes),
        }


def _normalized(ops, held, f, tau, f_lo, t_lo) -> tuple:
    """``(x, y, load ratio, n_f, n_t)``: the loads over the lower bounds (0 where none is
    held), their gauge on the shape ``ops`` and its gradient."""
    all_held = bool(held.all())
    with np.errstate(divide="ignore", invalid="ignore"):
        x_ok = f / f_lo if all_held else np.where(held, f / np.where(held, f_lo, 1.0), 0.0)
        y_ok = tau / t_lo if all_held else np.where(held, tau / np.where(held, t_lo, 1.0), 0.0)
    return x_ok, y_ok, *ops.lam_grad(x_ok, y_ok)


def _on_shape(ops, held, x_ok, y_ok, lam, n_f, n_t, f_lo, t_lo) -> tuple:
    """``(R_y, R_x, rotate, max force N, max torque N m)`` of the normalized loads; where
    no bound is held, ``-inf`` margins and no capacity (``rotate`` is the caller's there)."""
    mm, ff = ops.m_max(x_ok), ops.f_max(y_ok)
    r_y, r_x = margins(x_ok, y_ok, lam, mm, ff)
    max_f, max_t = f_lo * ff, t_lo * mm
    tie = np.abs(n_t - n_f) <= _TIE * (np.abs(n_t) + np.abs(n_f))
    rotate = np.where(tie, y_ok > x_ok, n_t > n_f)
    if not bool(held.all()):
        r_y = np.where(held, r_y, -np.inf)
        r_x = np.where(held, r_x, -np.inf)
        max_f = np.where(held, max_f, 0.0)
        max_t = np.where(held, max_t, 0.0)
    return r_y, r_x, rotate, max_f, max_t
