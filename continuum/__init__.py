"""Continuum predictions of cohesive plane shear: velocity profiles and shear banding from a fitted law.

A 1D through-height model of the Lees-Edwards cell (period L = H, the DEM cell height) on scikit-fem,
with the generalised dynamic fluidity regularisation of docs/equations.rst (C1-C5):
`flow_curve` (a law at fixed C, K), `cell` (periodic mesh, v = I y + w), `forms` (weak forms),
`steady` (model B), `transient` (model A), `selection` (equal-area rule, lever rule), `stability`
(threshold and banding map), `profile` (Delta v, bands), `plots`.
"""
from .convergence import ConvergenceError
from .flow_curve import FlowCurve, example_flow_curve, flow_curve_from_law, flow_curve_from_points
from .profile import ShearProfile
from .selection import Binodal, equal_area_stress, lever_rule_delta_v
from .stability import BandingMap, banding_map, critical_period, is_unstable
from .steady import SteadyState, mesh_spacing_bound, solve_steady
from .transient import TransientRun, solve_transient

__all__ = ["ConvergenceError", "FlowCurve", "example_flow_curve", "flow_curve_from_law", "flow_curve_from_points",
           "ShearProfile",
           "Binodal", "equal_area_stress", "lever_rule_delta_v", "BandingMap", "banding_map",
           "critical_period", "is_unstable", "SteadyState", "mesh_spacing_bound", "solve_steady",
           "TransientRun", "solve_transient"]
