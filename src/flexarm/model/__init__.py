"""WHAT THE BEAM IS: the immutable model, its modes and modal integrals, the packed terms.

Built once, frozen, no caches and no scratch in a model (the bottom floor: imports nothing else
of flexarm). The one module-level table is :func:`modal_integrals`' pure dimensionless constants
per number of modes (read-only, shared by every model with that many modes).
"""

from .checks import check_real
from .integrals import ModalIntegrals, compute_modal_integrals, modal_integrals
from .model import EFFECTS, TIP_STIFFENING_OPTIONS, VARIANTS, Model

__all__ = ["Model", "EFFECTS", "VARIANTS", "TIP_STIFFENING_OPTIONS", "ModalIntegrals", "modal_integrals",
           "compute_modal_integrals", "check_real"]
