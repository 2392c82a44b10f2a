"""affordance: learn slip bounds of grasps in a simulated dual-arm Drake station.

Data flow: simulated procedures -> slip events -> Gaussian processes ->
limit surface -> affordance queries and grip control.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
