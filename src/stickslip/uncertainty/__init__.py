"""Uncertainty: from identified parameters to confidence bands on where stick-slip begins and
ends (issue 17; first-order sensitivities of special points so far, see ``sensitivity``)."""

from .sensitivity import PointSensitivity, linear_propagation, special_point_sensitivities

__all__ = ["PointSensitivity", "linear_propagation", "special_point_sensitivities"]
