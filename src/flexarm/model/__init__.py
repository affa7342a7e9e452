"""WHAT THE BEAM IS: the immutable model, its modes and modal integrals, the packed terms.

Built once, frozen, no caches (the bottom floor: imports nothing else of flexarm).
"""

from .checks import check_real
from .integrals import ModalIntegrals, modal_integrals
from .model import EFFECTS, TIP_STIFFENING_OPTIONS, VARIANTS, Model

__all__ = ["Model", "EFFECTS", "VARIANTS", "TIP_STIFFENING_OPTIONS", "ModalIntegrals", "modal_integrals",
           "check_real"]
