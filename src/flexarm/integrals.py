"""Kept for one release: moved to :mod:`flexarm.model.integrals`."""
from .model.integrals import *  # noqa: F401,F403
from .model.integrals import __all__, quadrature_rule  # noqa: F401
