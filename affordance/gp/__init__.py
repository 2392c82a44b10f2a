"""Gaussian-process slip bounds (seed 001 Sec. III-B, IV, V-B).

* :class:`SlipBoundGP`: one GP per slip quantity against grasp-pose
  features, SE-ARD kernel + noise, ML-II hyperparameters, gpytorch or
  scikit-learn backend, latent / observation bands, ``lower_bound`` as the
  stability boundary (Fig. 10), versioned save / load, fast predictor.
* :class:`PhysicsInformedSlipGP`: learns ``mu(pose) = f_slip / f_n`` or
  ``beta(pose) = tau_slip / f_n**(4/3)`` (Eqs. 2-3) to predict at any grip force.
* :mod:`~affordance.gp.calibration`: coverage, calibration report and the
  procedure-consistency test of Fig. 12.
"""

from affordance.gp.calibration import (
    CalibrationReport,
    ConsistencyResult,
    calibration_report,
    consistency_test,
    coverage,
)
from affordance.gp.estimator import SlipBoundGP
from affordance.gp.exceptions import (
    GPConvergenceWarning,
    GPFormatError,
    HyperparameterBoundWarning,
)
from affordance.gp.fast import FastGPPredictor
from affordance.gp.physics import (
    FORCE_EXPONENT,
    TORQUE_EXPONENT,
    ExtrapolationComparison,
    PhysicsInformedSlipGP,
    compare_extrapolation,
)

__all__ = [
    "FORCE_EXPONENT",
    "TORQUE_EXPONENT",
    "CalibrationReport",
    "ConsistencyResult",
    "ExtrapolationComparison",
    "FastGPPredictor",
    "GPConvergenceWarning",
    "GPFormatError",
    "HyperparameterBoundWarning",
    "PhysicsInformedSlipGP",
    "SlipBoundGP",
    "calibration_report",
    "compare_extrapolation",
    "consistency_test",
    "coverage",
]
