"""Campbell data of a model: frozen-time frequencies against the free length and against the
hub rate on the default grids of ``flexarm campbell``, and their CSV file.

:func:`campbell_table` chooses the two grids and calls :func:`flexarm.analysis.campbell`;
:func:`write_campbell_csv` writes the table; :func:`flexarm.plots.plot_campbell` draws it.
(A module of its own rather than part of :mod:`flexarm.analysis`: this is grid choice and
file output on top of the analysis' public functions, not numerics.)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CampbellTable", "campbell_table", "write_campbell_csv"]


@dataclass(frozen=True)
class CampbellTable:
    """Frozen-time natural frequencies [rad/s] (NaN: an unstable mode), SI units.

    ``freq_vs_length[i]`` holds the ``n_modes`` frequencies at free length ``lengths[i]`` [m]
    and hub rate ``rate`` [rad/s]; ``freq_vs_rate[j]`` those at hub rate ``rates[j]`` [rad/s]
    and free length ``length`` [m]. ``hub`` is ``"locked"`` or ``"free"``; ``variant`` the
    model variant.
    """

    lengths: np.ndarray
    freq_vs_length: np.ndarray
    rates: np.ndarray
    freq_vs_rate: np.ndarray
    length: float
    rate: float
    hub: str
    variant: str

    @property
    def n_modes(self) -> int:
        return self.freq_vs_length.shape[1]


def campbell_table(model, length: float, rate: float = 0.0, *, min_length: float, points: int = 40,
                   hub: str = "locked") -> CampbellTable:
    """Frequencies against the free length (``points`` lengths from ``min_length`` to 0.99
    total_length, at hub rate ``rate``) and against the hub rate (``points`` rates from 0 to
    max(2 |rate|, 1.5 omega_1), omega_1 the first cantilever frequency at ``length``, at free
    length ``length``); :func:`flexarm.analysis.campbell` with the hub ``"locked"`` on its
    motion or ``"free"``. ValueError from the analysis (e.g. a length out of range)."""
    from .analysis import campbell, exact_cantilever_frequencies

    lengths = np.linspace(min_length, 0.99 * model.total_length, points)
    w1 = exact_cantilever_frequencies(model, length)[0]
    rates = np.linspace(0.0, max(2.0 * abs(rate), 1.5 * w1), points)
    fL, fW = campbell(model, lengths, rates, length, rate, hub=hub)
    return CampbellTable(lengths, fL, rates, fW, length, rate, hub, model.variant)


def write_campbell_csv(table: CampbellTable, path) -> Path:
    """Write the table as CSV: columns ``sweep`` (``length`` or ``angle_rate``), ``length`` [m],
    ``angle_rate`` [rad/s], ``omega1`` .. ``omega<k>`` [rad/s]; the length sweep first, numbers
    in full precision. Returns the path."""
    path = Path(path)
    k = table.n_modes
    header = ",".join(["sweep", "length", "angle_rate"] + [f"omega{i + 1}" for i in range(k)])
    rows = ([("length", L, table.rate, *f) for L, f in zip(table.lengths, table.freq_vs_length)]
            + [("angle_rate", table.length, W, *f) for W, f in zip(table.rates, table.freq_vs_rate)])
    with path.open("w") as fh:
        fh.write(header + "\n")
        for r in rows:
            fh.write(",".join([r[0]] + [repr(float(v)) for v in r[1:]]) + "\n")
    return path
