"""Stability maps: curves of special points in two parameters and the regions between them
(see ``docs/maps.md``)."""

from .assemble import GridComparison, MapOptions, StabilityMap, stability_map
from .curves import BoundaryCurve, CodimensionTwoPoint, CurveEnd, CurveEndReason, CurveOptions
from .plane import ParameterPlane
from .regions import REGION_NAMES, RegionRaster, region_name

__all__ = ["REGION_NAMES", "BoundaryCurve", "CodimensionTwoPoint", "CurveEnd",
           "CurveEndReason", "CurveOptions", "GridComparison", "MapOptions", "ParameterPlane",
           "RegionRaster", "StabilityMap", "region_name", "stability_map"]
