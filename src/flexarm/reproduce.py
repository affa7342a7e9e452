"""Alias of :mod:`flexarm.paper.reproduce`, kept for one release."""
from .paper.reproduce import *  # noqa: F401,F403
