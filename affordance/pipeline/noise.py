"""The extraction's noise and systematic error: what the sensor and the procedure vouch for.

A GP fitted by ML-II chooses its noise level ``sigma_n`` freely.  On a few poses of an
object with sharp friction edges it may call an unresolved edge noise (a long length scale
and a ``sigma_n`` many times the measurement's), and on a smooth one it may shrink the band
below what any F/T sensor can vouch for.  This module supplies the two numbers that stop
both (issue 15; [Vina] Sec. III-B takes ``sigma_n`` from ML-II alone):

* **the random error of one extracted slip value** (N or N m), measured by the campaign itself from
  replicate episodes (the same commanded pose and grip force, other sensor-noise seeds),
  pooled with the lab's calibration of the procedure as a prior worth ``PRIOR_DOF``
  replicate degrees of freedom (a scaled-inverse-chi-square prior: the estimate is
  ``(r s^2 + r0 s0^2) / (r + r0)``).  Its ``alpha``-confidence interval bounds ML-II's
  ``sigma_n`` (:meth:`NoiseEstimate.bounds`), and a free ML-II ``sigma_n`` above the
  interval flags a misfit: the model calls structure noise;
* **the known bias and a systematic floor**: the procedure's mean bias on the reference
  objects (``value / truth - 1`` against the simulated world's limit at each pose) is
  divided out of its readings; what is left (the spread of the error about that bias from
  pose to pose and object to object), the world's own pose-to-pose roughness of the limit
  (strip edges re-cutting the pads' polygons) and the sensor's calibration (gain) accuracy
  are added in quadrature to the latent band, relative to the value and common to every
  pose (:class:`~affordance.gp.SlipBoundGP` ``systematic_rel``), so a uniform object is not
  claimed to 0.1 %.  The references include textured faces: where the friction changes
  under the pads the extraction errs more than on a plain face.

The calibration (:data:`CALIBRATION`) is the lab's once-off characterization of each
procedure on reference objects of known friction, ``benchmarks/calibrate_extraction.py`` (its table:
``docs/experiments/extraction_noise.md``); a real station would put its own replicate
study and its sensor's datasheet accuracy here (ATI specifies a Mini45's to 1-2 % of full
scale; the simulated sensor has no gain error, so ``sensor_gain_rel`` is 0 by default).
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pandas as pd
from scipy import stats

__all__ = [
    "CALIBRATION",
    "PRIOR_DOF",
    "ErrorBudget",
    "NoiseEstimate",
    "estimate_noise",
    "replicate_spread",
]

#: Weight of the lab calibration in the noise estimate, in replicate degrees of freedom.
PRIOR_DOF = 4.0
#: Columns that make two episodes replicates of each other.
_SAME = ("pose_x_m", "pose_y_m", "pose_angle_rad", "grip_force_N")


@dc.dataclass(frozen=True)
class ErrorBudget:
    """What one procedure's extracted slip values can vouch for (the lab calibration).

    ``grip_N``: the grip forces it was measured at (increasing); ``random_std``: the std
    of a replicate at each (N or N m: the sensor's noise through the extraction, nearly
    the same at any signal level); ``spread_rel``: what is left of the procedure's
    systematic error once its mean bias is corrected (the RMS over the reference poses of
    the replicates' mean relative error about that bias, net of the random part);
    ``mean_bias_rel``: that signed mean bias, ``value / truth - 1`` (the fit divides it out:
    a lab corrects a known bias, it does not widen its band by it; default 0);
    ``roughness_rel``: the world's own pose-to-pose roughness of the limit (the pads'
    polygons re-cut by strip edges, ``docs/experiments/truth_ripple.md``), which no GP
    resolves between poses millimetres apart (default 0); ``sensor_gain_rel``: the F/T
    sensor's calibration (gain) accuracy (0: the simulated sensor; a real one's datasheet
    value otherwise).  Between and beyond the grip forces the numbers are interpolated
    linearly and held constant.
    """

    grip_N: tuple[float, ...]
    random_std: tuple[float, ...]
    spread_rel: tuple[float, ...]
    mean_bias_rel: tuple[float, ...] | None = None
    roughness_rel: tuple[float, ...] | None = None
    sensor_gain_rel: float = 0.0

    def __post_init__(self) -> None:
        n = len(self.grip_N)
        for name in ("random_std", "spread_rel", "mean_bias_rel", "roughness_rel"):
            v = getattr(self, name)
            if v is not None and len(v) != n:
                raise ValueError(f"{name} must have one value per grip force ({n}), got {v!r}")

    def _at(self, values, grip_N: float) -> float:
        return 0.0 if values is None else float(np.interp(grip_N, self.grip_N, values))

    def random_at(self, grip_N: float) -> float:
        """The calibrated replicate std at ``grip_N``."""
        return self._at(self.random_std, grip_N)

    def mean_bias_at(self, grip_N: float) -> float:
        """The procedure's signed mean bias at ``grip_N`` (``value / truth - 1``)."""
        return self._at(self.mean_bias_rel, grip_N)

    def systematic_at(self, grip_N: float) -> float:
        """``hypot(spread, roughness, sensor_gain)`` at ``grip_N``: the latent band's floor."""
        spread, rough = self._at(self.spread_rel, grip_N), self._at(self.roughness_rel, grip_N)
        return float(math.hypot(spread, rough, self.sensor_gain_rel))


#: The lab calibration per procedure: the uniform box and two textured reference boxes
#: (not in the object suite), 5-7 poses x 2 replicates at 10 and 25 N, against the
#: simulated world's limits at each pose (``benchmarks/calibrate_extraction.py``;
#: ``docs/experiments/extraction_noise.md``).
CALIBRATION: dict[str, ErrorBudget] = {
    # grip N, replicate std (N or N m), spread about the bias, mean bias, roughness
    "sliding": ErrorBudget((10.0, 25.0), (0.0291, 0.0222), (0.00375, 0.00497),
                           (0.00053, -0.00027), (0.00087, 0.00076)),
    "pushing": ErrorBudget((10.0, 25.0), (0.000645, 0.000446), (0.00236, 0.00054),
                           (-0.00371, -0.00402), (0.00766, 0.00492)),
    "rotating": ErrorBudget((10.0, 25.0), (0.000897, 0.000423), (0.0032, 0.00051),
                            (-0.00236, -0.00163), (0.00766, 0.00492)),
}  # fmt: skip


@dc.dataclass(frozen=True)
class NoiseEstimate:
    """The random error of one procedure's slip values (value units: N or N m).

    ``sigma``: pooled estimate; ``dof``: its degrees of freedom (replicates + prior);
    ``replicate_sigma`` / ``replicate_dof``: the campaign's own replicates (None / 0 when
    it has none); ``calibrated_sigma``: the lab prior at this signal level;
    ``systematic_rel``: the floor of the latent band (relative); ``mean_bias_rel``: the
    procedure's calibrated mean bias, divided out of the targets (0: none).
    """

    procedure: str
    sigma: float
    dof: float
    replicate_sigma: float | None
    replicate_dof: int
    calibrated_sigma: float
    systematic_rel: float
    mean_bias_rel: float = 0.0

    def bounds(self, alpha: float = 0.01) -> tuple[float, float]:
        """The two-sided ``1 - alpha`` confidence interval of ``sigma`` (chi-square)."""
        lo = self.sigma * math.sqrt(self.dof / stats.chi2.ppf(1.0 - alpha / 2.0, self.dof))
        hi = self.sigma * math.sqrt(self.dof / stats.chi2.ppf(alpha / 2.0, self.dof))
        return float(lo), float(hi)

    def to_dict(self) -> dict:
        return {**dc.asdict(self), "bounds_99": list(self.bounds())}


def replicate_spread(rows: pd.DataFrame, values) -> tuple[float | None, int]:
    """Pooled within-group std of replicate episodes and its degrees of freedom.

    Replicates share ``pose_x_m``, ``pose_y_m``, ``pose_angle_rad`` and ``grip_force_N``
    (commanded); ``values`` are their slip values (same order as ``rows``).

    >>> rows = pd.DataFrame({"pose_x_m": [0.0, 0.0, 0.1], "pose_y_m": 0.0,
    ...                      "pose_angle_rad": 0.0, "grip_force_N": 10.0})
    >>> s, dof = replicate_spread(rows, [1.0, 1.2, 5.0])
    >>> round(s, 12), dof
    (0.141421356237, 1)
    """
    y = np.asarray(values, dtype=float)
    if len(rows) != y.size:
        raise ValueError(f"values must have {len(rows)} entries, got {y.size}")
    keys = rows.reindex(columns=list(_SAME)).fillna(0.0).to_numpy(float).round(9)
    ss, dof = 0.0, 0
    for key in np.unique(keys, axis=0):
        g = y[np.all(keys == key, axis=1) & np.isfinite(y)]
        if g.size > 1:
            ss += float(np.sum((g - g.mean()) ** 2))
            dof += g.size - 1
    return (math.sqrt(ss / dof) if dof else None), dof


def estimate_noise(
    procedure: str,
    rows: pd.DataFrame,
    values,
    *,
    grip_N: float,
    budget: ErrorBudget | None = None,
    prior_dof: float = PRIOR_DOF,
) -> NoiseEstimate:
    """The noise of ``procedure``'s slip values from its replicates and the calibration.

    ``rows``: the procedure's completed episodes; ``values``: their slip values (moved to
    the reference grip force ``grip_N`` like the GP's targets).  ``budget`` defaults to
    :data:`CALIBRATION`; its replicate std at ``grip_N`` is the prior.
    """
    budget = CALIBRATION[procedure] if budget is None else budget
    y = np.asarray(values, dtype=float)
    prior = budget.random_at(grip_N)
    s, r = replicate_spread(rows, y)
    pooled = (r * (s or 0.0) ** 2 + prior_dof * prior**2) / (r + prior_dof)
    return NoiseEstimate(
        procedure=procedure,
        sigma=float(math.sqrt(pooled)),
        dof=float(r + prior_dof),
        replicate_sigma=s,
        replicate_dof=int(r),
        calibrated_sigma=float(prior),
        systematic_rel=budget.systematic_at(grip_N),
        mean_bias_rel=budget.mean_bias_at(grip_N),
    )
