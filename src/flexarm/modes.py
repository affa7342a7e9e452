"""Kept for one release: moved to :mod:`flexarm.model.modes`."""
from .model.modes import *  # noqa: F401,F403
from .model.modes import __all__  # noqa: F401
