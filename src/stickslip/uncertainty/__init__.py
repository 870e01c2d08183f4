"""Uncertainty: from identified parameters to confidence bands on where stick-slip begins and
ends (issue 17; so far the uncertain parameters and the first-order sensitivities of the
special points)."""

from .parameters import DISTRIBUTIONS, Marginal, UncertainParameters
from .sensitivity import PointSensitivity, linear_propagation, special_point_sensitivities

__all__ = ["DISTRIBUTIONS", "Marginal", "PointSensitivity", "UncertainParameters",
           "linear_propagation", "special_point_sensitivities"]
