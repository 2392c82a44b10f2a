"""Universal approximators of the normalized virtual limit surface ([Costanzo] Sec. II-A).

The normalized curves ``f~(c~) = f_t / (mu f_n)`` and ``tau~(c~) = tau_n / tau_max``
of :mod:`.pressure` depend only on the pressure shape, so [Costanzo] fits them once
with universal approximators: a sum of sigmoids for ``f~`` and a sum of Gaussians
for ``tau~`` (its Fig. 2).  Here

    f~(c~)   = sum_i w_i sigma(k_i (ln c~ - b_i)),          w = softmax(alpha), k_i > 0,
    tau~(c~) = (1 + sum_j v_j [g_j(c~) - g_j(0)]) / sqrt(1 + (c~ / kappa)^2),
    g_j(c~)  = exp(-(c~ - m_j)^2 / (2 s_j^2)) + exp(-(c~ + m_j)^2 / (2 s_j^2)).

The sigmoids live in ``ln c~`` (f~ rises like ``c~`` at 0 and saturates like
``1 - O(c~^-2)``); positive weights summing to one make ``f~`` increasing with the
exact limits ``f~(0) = 0``, ``f~(inf) = 1``.  The Gaussians are mirrored (``tau~`` is
even in ``c~``: flat at 0) and ride on the exact far-field envelope, ``kappa`` being
the shape's tail coefficient, so ``tau~(0) = 1`` and ``tau~ ~ kappa / c~`` exactly.

Coefficients for ``"uniform"`` and ``"hertz"`` ship in ``approximators.json``,
produced by ``python -m affordance.limit_surface`` (deterministic
Levenberg-Marquardt fits from fixed starts; ``--check`` re-derives and compares
without writing); other shapes are fitted on first use and cached.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from affordance._datafile import atomic_write_text
from affordance.limit_surface.pressure import PressureShape, normalized_wrench, pressure_shape

__all__ = ["CorApproximator", "approximator_for", "fit_approximator"]

JSON_PATH = Path(__file__).with_name("approximators.json")
N_SIGMOIDS = 8
N_GAUSSIANS = 8

# fit and check grids in c~ (dense around the patch edge c~ = 1, log-spaced tails)
_C_FIT = np.unique(np.concatenate([np.linspace(0.0, 4.0, 401), np.logspace(-4, 4, 400)]))
_C_CHECK = np.unique(np.concatenate([[0.0], np.linspace(0.0, 4.0, 2001), np.logspace(-6, 6, 4001)]))


def _expit(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


@dataclass(frozen=True)
class CorApproximator:
    """Fitted ``f~(c~)`` (sigmoids) and ``tau~(c~)`` (Gaussians) for one pressure shape.

    >>> ap = approximator_for(pressure_shape("uniform"))
    >>> np.round(ap.force(np.array([0.0, 1.0, 1e9])), 3).tolist()
    [0.0, 0.849, 1.0]
    >>> np.round(ap.torque(np.array([0.0, 1.0])), 2).tolist()
    [1.0, 0.42]
    >>> ap.max_error_force < 5e-4 and ap.max_error_torque < 5e-4
    True
    """

    shape_name: str
    torque_coefficient: float
    tail_coefficient: float
    force_logits: tuple[float, ...]
    force_centres: tuple[float, ...]
    force_log_slopes: tuple[float, ...]
    torque_weights: tuple[float, ...]
    torque_centres: tuple[float, ...]
    torque_log_widths: tuple[float, ...]
    max_error_force: float = math.nan
    max_error_torque: float = math.nan
    _arrays: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        logits = np.asarray(self.force_logits, dtype=float)
        w = np.exp(logits - logits.max())
        m = np.asarray(self.torque_centres, dtype=float)
        s = np.exp(np.asarray(self.torque_log_widths, dtype=float))
        v = np.asarray(self.torque_weights, dtype=float)
        arrays = {
            "w": w / w.sum(),
            "b": np.asarray(self.force_centres, dtype=float),
            "k": np.exp(np.asarray(self.force_log_slopes, dtype=float)),
            "v": v,
            "m": m,
            "s": s,
            "g0": float(np.sum(v * 2.0 * np.exp(-0.5 * (m / s) ** 2))),
        }
        object.__setattr__(self, "_arrays", arrays)

    # -- evaluation (c~ >= 0 arrays) ------------------------------------------------
    def force(self, c_tilde: np.ndarray) -> np.ndarray:
        """``f~(c~)``, the normalized tangential friction force."""
        return self.log_force(np.asarray(c_tilde, dtype=float))[2]

    def torque(self, c_tilde: np.ndarray) -> np.ndarray:
        """``tau~(c~)``, the normalized torsional friction moment."""
        return self.log_torque(np.asarray(c_tilde, dtype=float))[2]

    def log_force(self, c_tilde: np.ndarray):
        """``(ln f~, d ln f~ / d ln c~, f~)`` at ``c~`` (> 0 for the logs)."""
        a = self._arrays
        c = np.asarray(c_tilde, dtype=float)[..., None]
        with np.errstate(divide="ignore"):
            z = a["k"] * (np.log(c) - a["b"])
        sig = _expit(z)
        f = sig @ a["w"]
        df = (sig * (1.0 - sig)) @ (a["w"] * a["k"])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log(f), df / f, f

    def log_torque(self, c_tilde: np.ndarray):
        """``(ln tau~, d ln tau~ / d ln c~, tau~)`` at ``c~``."""
        a = self._arrays
        c = np.asarray(c_tilde, dtype=float)
        cc = c[..., None]
        s2 = a["s"] ** 2
        gp = np.exp(-0.5 * (cc - a["m"]) ** 2 / s2)
        gm = np.exp(-0.5 * (cc + a["m"]) ** 2 / s2)
        g = 1.0 - a["g0"] + (gp + gm) @ a["v"]
        dg = (-(cc - a["m"]) * gp - (cc + a["m"]) * gm) / s2 @ a["v"]
        q = (c / self.tail_coefficient) ** 2
        env = 1.0 / np.sqrt(1.0 + q)
        t = g * env
        dlog = c * dg / g - q / (1.0 + q)
        return np.log(t), dlog, t

    def to_dict(self) -> dict:
        """JSON-ready parameters."""
        d = asdict(self)
        d.pop("_arrays")
        return d

    @classmethod
    def from_dict(cls, d: dict) -> CorApproximator:
        keys = {k: v for k, v in d.items() if k != "_arrays"}
        tuples = {k: tuple(float(x) for x in v) for k, v in keys.items() if isinstance(v, list)}
        return cls(**{**keys, **tuples})


# -- fitting --------------------------------------------------------------------------
def _force_model(p: np.ndarray, c: np.ndarray, jac: bool = False):
    n = p.size // 3
    w = np.exp(p[:n] - p[:n].max())
    w /= w.sum()
    b, k = p[n : 2 * n], np.exp(p[2 * n :])
    z = k * (np.log(c)[:, None] - b)
    sig = _expit(z)
    val = sig @ w
    if not jac:
        return val
    ds = sig * (1.0 - sig)
    return val, np.hstack([w * (sig - val[:, None]), -w * k * ds, w * ds * z])


def _torque_model(p: np.ndarray, c: np.ndarray, kappa: float, jac: bool = False):
    n = p.size // 3
    v, m, s = p[:n], p[n : 2 * n], np.exp(p[2 * n :])
    env = (1.0 / np.sqrt(1.0 + (c / kappa) ** 2))[:, None]
    dp = (c[:, None] - m) / s
    dm = (c[:, None] + m) / s
    d0 = m / s
    gp, gm, g0 = np.exp(-0.5 * dp * dp), np.exp(-0.5 * dm * dm), 2.0 * np.exp(-0.5 * d0 * d0)
    val = env[:, 0] * (1.0 + (gp + gm - g0) @ v)
    if not jac:
        return val
    jv = env * (gp + gm - g0)
    jm = env * v * (gp * dp - gm * dm + g0 * d0) / s
    js = env * v * (gp * dp * dp + gm * dm * dm - g0 * d0 * d0)
    return val, np.hstack([jv, jm, js])


def fit_approximator(
    shape: PressureShape,
    *,
    n_sigmoids: int = N_SIGMOIDS,
    n_gaussians: int = N_GAUSSIANS,
    max_nfev: int = 400,
) -> CorApproximator:
    """Least-squares fit of the [Costanzo] approximators to the exact curves of ``shape``.

    Deterministic (fixed starts, Levenberg-Marquardt with analytic Jacobians);
    records the max abs errors over ``c~`` in [0, 1e6] and checks monotonicity.
    """
    k, kappa = shape.torque_coefficient, shape.tail_coefficient
    f_fit, t_fit = normalized_wrench(shape, _C_FIT)
    t_fit = t_fit / k
    pos = _C_FIT > 0
    c_pos, f_pos = _C_FIT[pos], f_fit[pos]
    n, g = n_sigmoids, n_gaussians
    p0 = np.concatenate(
        [np.zeros(n), np.linspace(math.log(0.1), math.log(3.0), n), np.full(n, 0.4)]
    )
    rf = _lm(
        lambda p: _force_model(p, c_pos) - f_pos,
        lambda p: _force_model(p, c_pos, True)[1],
        p0,
        max_nfev,
    )
    q0 = np.concatenate([np.zeros(g), np.linspace(0.2, 2.5, g), np.full(g, math.log(0.4))])
    rt = _lm(
        lambda q: _torque_model(q, _C_FIT, kappa) - t_fit,
        lambda q: _torque_model(q, _C_FIT, kappa, True)[1],
        q0,
        max_nfev,
    )
    ap = CorApproximator(
        shape_name=shape.name,
        torque_coefficient=k,
        tail_coefficient=kappa,
        force_logits=tuple(rf.x[:n].tolist()),
        force_centres=tuple(rf.x[n : 2 * n].tolist()),
        force_log_slopes=tuple(rf.x[2 * n :].tolist()),
        torque_weights=tuple(rt.x[:g].tolist()),
        torque_centres=tuple(rt.x[g : 2 * g].tolist()),
        torque_log_widths=tuple(rt.x[2 * g :].tolist()),
    )
    return _checked(ap, shape)


def _lm(residual, jac, x0: np.ndarray, max_nfev: int):
    """Levenberg-Marquardt to tight tolerances (``scipy.optimize.least_squares``)."""
    return least_squares(
        residual, x0, jac=jac, method="lm", max_nfev=max_nfev, xtol=1e-12, ftol=1e-12
    )


def _checked(ap: CorApproximator, shape: PressureShape) -> CorApproximator:
    """``ap`` with its max abs errors against ``shape`` over the check grid; ``ValueError``
    if it is not monotone (force rising, torque falling in ``c~``)."""
    k = shape.torque_coefficient
    f_chk, t_chk = normalized_wrench(shape, _C_CHECK)
    fa, ta = ap.force(_C_CHECK), ap.torque(_C_CHECK)
    if np.any(np.diff(fa) < -1e-15) or np.any(np.diff(ta) > 1e-15):
        raise ValueError(f"pressure {shape.name!r}: the fitted approximators are not monotone")
    return CorApproximator(
        **{
            **ap.to_dict(),
            "max_error_force": float(np.max(np.abs(fa - f_chk))),
            "max_error_torque": float(np.max(np.abs(ta - t_chk / k))),
        }
    )


@functools.cache
def _shipped() -> dict[str, CorApproximator]:
    data = json.loads(JSON_PATH.read_text())
    return {name: CorApproximator.from_dict(d) for name, d in data["shapes"].items()}


@functools.lru_cache(maxsize=64)
def _fitted(key: object, shape: PressureShape) -> CorApproximator:
    return fit_approximator(shape)


def approximator_for(shape: PressureShape) -> CorApproximator:
    """Shipped coefficients for the built-in shapes, a cached fit otherwise."""
    if shape.key in ("uniform", "hertz"):
        return _shipped()[shape.key]
    return _fitted(shape.key, shape)


def derive_all() -> dict:
    """Re-derive the shipped coefficients (what ``approximators.json`` holds)."""
    shapes = {
        name: fit_approximator(pressure_shape(name)).to_dict() for name in ("uniform", "hertz")
    }
    return {
        "generated_by": "python -m affordance.limit_surface",
        "n_sigmoids": N_SIGMOIDS,
        "n_gaussians": N_GAUSSIANS,
        "shapes": shapes,
    }


def main(argv: list[str] | None = None) -> int:
    """Write ``approximators.json`` (atomically), or ``--check`` it against a re-fit."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args(argv)
    data = derive_all()
    for name, d in data["shapes"].items():
        print(
            f"{name}: max |f~ error| {d['max_error_force']:.2e}, "
            f"max |tau~ error| {d['max_error_torque']:.2e}"
        )
    if args.check:
        # compare the curves: the fit is deterministic only up to summation order
        old = _shipped()
        ok = all(
            np.max(
                np.abs(
                    getattr(CorApproximator.from_dict(d), fn)(_C_CHECK)
                    - getattr(old[n], fn)(_C_CHECK)
                )
            )
            < 5e-5
            for n, d in data["shapes"].items()
            for fn in ("force", "torque")
        )
        print("shipped coefficients match" if ok else "shipped coefficients DIFFER")
        return 0 if ok else 1
    atomic_write_text(JSON_PATH, json.dumps(data, indent=1) + "\n")
    print(f"wrote {JSON_PATH}")
    return 0
