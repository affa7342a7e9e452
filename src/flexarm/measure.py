"""Alias of :mod:`flexarm.paper.measure`, kept for one release."""
from .paper.measure import *  # noqa: F401,F403
