"""Gaussian-process slip bounds ([Vina] Sec. III-B, IV, V-B).

* :class:`SlipBoundGP`: one GP per slip quantity against grasp-pose
  features, SE-ARD kernel + noise, ML-II hyperparameters, gpytorch or
  scikit-learn backend, latent / observation bands, ``lower_bound`` as the
  stability boundary (Fig. 10), versioned save / load, fast predictor.
* :class:`PhysicsInformedSlipGP`: learns ``mu(pose) = f_slip / f_n`` or
  ``beta(pose) = tau_slip / f_n**(4/3)`` (Eqs. 2-3) to predict at any grip force.
* :mod:`~affordance.gp.calibration`: coverage, calibration report and the
  procedure-consistency test of Fig. 12.
* Kernels (``SlipBoundGP(kernel=...)``): [Vina]'s squared exponential, Matérn
  5/2, 3/2, 1/2 (:mod:`~affordance.gp.matern`), chosen per GP by
  :func:`select_kernel` (LOO predictive density or BIC).
* :meth:`SlipBoundGP.loo`: closed-form leave-one-out calibration (:mod:`~affordance.gp.loo`).
* Censored points (``fit(X, y, censored=...)``): bounds instead of values, Tobit
  likelihood by EP (:mod:`~affordance.gp.censored`).
"""

from affordance.gp.calibration import (
    CalibrationReport,
    ConsistencyResult,
    calibration_report,
    consistency_test,
    coverage,
)
from affordance.gp.censored import CENSORED_ABOVE, CENSORED_BELOW, EXACT
from affordance.gp.estimator import SlipBoundGP
from affordance.gp.exceptions import (
    GPConvergenceWarning,
    GPFormatError,
    HyperparameterBoundWarning,
)
from affordance.gp.fast import FastGPPredictor
from affordance.gp.kernel import KERNELS
from affordance.gp.loo import LOOResult, LOOSummary
from affordance.gp.physics import (
    FORCE_EXPONENT,
    TORQUE_EXPONENT,
    ExtrapolationComparison,
    PhysicsInformedSlipGP,
    compare_extrapolation,
)
from affordance.gp.selection import KernelCandidate, KernelSelection, select_kernel

__all__ = [
    "CENSORED_ABOVE",
    "CENSORED_BELOW",
    "EXACT",
    "FORCE_EXPONENT",
    "KERNELS",
    "TORQUE_EXPONENT",
    "CalibrationReport",
    "ConsistencyResult",
    "ExtrapolationComparison",
    "FastGPPredictor",
    "GPConvergenceWarning",
    "GPFormatError",
    "HyperparameterBoundWarning",
    "KernelCandidate",
    "KernelSelection",
    "LOOResult",
    "LOOSummary",
    "PhysicsInformedSlipGP",
    "SlipBoundGP",
    "calibration_report",
    "compare_extrapolation",
    "consistency_test",
    "coverage",
    "select_kernel",
]
