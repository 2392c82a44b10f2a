"""Affordance queries: what a grasp affords under a wrench ([Vina] Sec. IV, [Bogaard] Eq. 5).

* :class:`AffordanceModel`: two slip-bound GPs and a limit-surface shape; ``query`` answers
  safe / slip probability / margins / slip mode / affordances / minimum grip force.
* :func:`slip_probability`: P(load outside an uncertain limit surface), by quadrature.
"""

from affordance.query.io import AffordanceModelFormatError
from affordance.query.model import AffordanceModel
from affordance.query.probability import slip_probability, slip_probability_mc
from affordance.query.report import QueryReport
from affordance.query.shapes import SuperellipticLimitSurface, fit_superellipse_exponent, unit_shape

__all__ = [
    "AffordanceModel",
    "AffordanceModelFormatError",
    "QueryReport",
    "SuperellipticLimitSurface",
    "fit_superellipse_exponent",
    "slip_probability",
    "slip_probability_mc",
    "unit_shape",
]
