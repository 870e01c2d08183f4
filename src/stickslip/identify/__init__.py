"""Parameter identification from measurements (least squares on the exact model)."""

from .fit import FitOptions, FitResult, check_identifiability, hac_covariance, identify
from .steady_friction import fit_lower_friction, lower_friction_points

__all__ = ["FitOptions", "FitResult", "check_identifiability", "fit_lower_friction",
           "hac_covariance", "identify", "lower_friction_points"]
