"""Uncertainty: from identified parameters to confidence bands on where stick-slip begins and
ends (issue 17).

* :mod:`.parameters`: uncertain parameters from a fit or a TOML file of distributions;
* :mod:`.sensitivity`: first-order sensitivities of the special points from their defining
  systems, and linear propagation;
* :mod:`.montecarlo`: Monte Carlo by following each point from the nominal one;
* :mod:`.probability`: the probability of stick-slip and of a stable equilibrium;
* :mod:`.propagate`: all of it in one call (``stickslip uncertainty``).
"""

from .montecarlo import MonteCarloResult, monte_carlo
from .parameters import DISTRIBUTIONS, Marginal, UncertainParameters
from .probability import ProbabilityLine, stability_intervals
from .propagate import ProbabilityMap, UncertaintyResult, propagate
from .sensitivity import PointSensitivity, linear_propagation, special_point_sensitivities

__all__ = ["DISTRIBUTIONS", "Marginal", "MonteCarloResult", "PointSensitivity",
           "ProbabilityLine", "ProbabilityMap", "UncertainParameters", "UncertaintyResult",
           "linear_propagation", "monte_carlo", "propagate", "special_point_sensitivities",
           "stability_intervals"]
