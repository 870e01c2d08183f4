"""Deprecated location of the bifurcation-diagram figures: see
:mod:`stickslip.plots.bifurcation`."""

from .bifurcation import draw_model_diagram, plot_diagram

__all__ = ["draw_model_diagram", "plot_diagram"]
