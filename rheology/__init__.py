"""Cohesive granular rheology: dimensionless numbers, the six cohesive friction laws, fitting and comparison.

This package knows nothing of the DEM (`dem`) or the continuum solver (`continuum`); both import it.
"""
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("cohesive-rheology")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"
