"""Parameter identification from measurements (least squares on the exact model).

Modules: :mod:`.fit` (:func:`identify`, :class:`FitOptions`, :class:`FitResult`),
:mod:`.problem` (:class:`FitProblem`: residuals, bounds, unit check), :mod:`.response`
(:class:`FitResponse`), :mod:`.identifiability`, :mod:`.covariance` (Newey-West standard
errors) and :mod:`.steady_friction` (stage 1 of a two-stage fit). See
``docs/identification.md``.
"""

from .covariance import hac_covariance
from .fit import FitOptions, FitResult, identify
from .identifiability import check_identifiability
from .problem import FitProblem
from .response import FitResponse
from .steady_friction import fit_lower_friction, lower_friction_points

__all__ = ["FitOptions", "FitProblem", "FitResponse", "FitResult", "check_identifiability",
           "fit_lower_friction", "hac_covariance", "identify", "lower_friction_points"]
