"""The chunked result store of a study: per-chunk result columns in a Zarr (v3) directory, so
that a study can be stopped at any moment and resumed (:func:`flexarm.scenario.run_sweep`
with ``store=PATH, resume=True``; ``flexarm sweep FILE --store PATH --resume``).

Layout (one Zarr group, ``zarr.open_group(PATH)``; xarray reads it with
``xarray.open_zarr(PATH, consolidated=False)``)::

    PATH/zarr.json           attrs["flexarm_study"]: format, identity, n_cases, chunk_size,
                             columns, flexarm version, kernel digest, swept keys
    PATH/case                int64 (n_cases,)   the case index (0..n-1) of every written row
    PATH/<column>            one 1-D array per result column (n_cases,): float64 metrics,
                             int64 status / nfev, variable-length strings (message)
    PATH/chunk_done          uint64 (n_chunks,), one Zarr chunk per study chunk: 0 = not done,
                             else 1 + the CRC-32 of the chunk's rows (all columns)

Why region writes into one array per column (and not one group per chunk): the Zarr chunk
shape of every column equals the study's chunk size, so study chunk ``j`` is exactly Zarr
chunk ``j`` of each array -- a write of one chunk never touches an object of another (no lock
is needed even with several writers), the store is one labelled table that
``xarray.open_zarr`` reads as it is, and assembling the result is one read per column instead
of one per column and chunk.

Why a kill never leaves a chunk marked complete with partial data: :meth:`StudyStore.write_chunk`
writes all columns of the chunk first and its ``chunk_done`` entry last, holding the CRC of the
rows it wrote (and zarr >= 3.1.3's local store writes each object to a temporary file and renames
it; with an older one a mark cut short by a kill is unreadable and counts as not done). A kill between the two leaves the chunk unmarked (redone on resume); a marked chunk
whose rows no longer match the CRC (a damaged or edited file) is found by
:meth:`StudyStore.complete_chunks` and redone too. (Not covered: power loss before the operating
system wrote its cache; there is no fsync.)

The identity (:func:`study_identity`): a SHA-256 over the study's definition (the scenario
data with its ``[sweep]`` table, or the base and the case table), the run keywords, the
result columns, the flexarm version and the digest of the compiled kernel's sources
(:func:`flexarm.physics.jit.kernel_digest`). Resuming into a store with another identity is
refused (:class:`StoreError`): it would mix the results of two studies or two code versions.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import shutil
import warnings
import zlib
from pathlib import Path

import numpy as np

from .schema import ScenarioError

__all__ = ["StudyStore", "StoreError", "study_identity", "FORMAT"]

#: the store layout version (attrs["flexarm_study"]["format"])
FORMAT = 1
_ATTR = "flexarm_study"
_DONE = "chunk_done"


class StoreError(ScenarioError):
    """A study store that cannot be used: another study's, not a flexarm store, or a store that
    exists while ``resume`` was not asked for (key ``store``; the command line exits 2)."""

    def __init__(self, reason, source=None):
        super().__init__("store", reason, source)

    def __reduce__(self):
        return (type(self), (self.reason, self.source))


def _canonical(value):
    """A JSON-able form of scenario data and run keywords (floats by repr: exact)."""
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, np.ndarray):
        return {"array": value.dtype.str, "shape": list(value.shape),
                "sha256": hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()}
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if value is None or isinstance(value, str):
        return value
    return repr(value)


def study_identity(definition, run_keywords: dict, columns) -> str:
    """The identity of a study (hex SHA-256): its ``definition`` (the scenario data including
    the ``[sweep]`` table, or any JSON-like description that fixes every case), the
    ``run_keywords`` passed to every case (``t_start``, ``max_step``, ...), the result
    ``columns`` (names, in order), the flexarm version and the kernel digest."""
    from ..physics.jit import kernel_digest

    text = json.dumps({"definition": _canonical(definition), "run": _canonical(dict(run_keywords)),
                       "columns": list(columns), "version": _version(), "kernel": kernel_digest()},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _version() -> str:
    """The installed flexarm's version (its package metadata; the package root is a floor above)."""
    from importlib import metadata

    try:
        return metadata.version("flexarm")
    except metadata.PackageNotFoundError:  # pragma: no cover - run from a source tree
        return "unknown"


@contextlib.contextmanager
def _quiet():
    """Zarr warns that variable-length strings are not in the v3 specification yet (they are
    read back by zarr-python and xarray): silenced around the store's own reads and writes."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(specification|not part of the Zarr).*")
        yield


def _crc(rows: dict, names) -> int:
    """1 + CRC-32 of a chunk's rows over ``names`` (bytes of each column in order; strings UTF-8)."""
    crc = 0
    for name in names:
        a = rows[name]
        if a.dtype.kind in "OTU":
            data = "\x00".join(str(x) for x in a).encode()
        else:
            data = np.ascontiguousarray(a).tobytes()
        crc = zlib.crc32(name.encode(), crc)
        crc = zlib.crc32(data, crc)
    return crc + 1


class StudyStore:
    """A study's results, chunk by chunk, in a Zarr v3 directory (see the module docstring).

    Open one with :meth:`open`; write a finished chunk with :meth:`write_chunk` (its rows first,
    its completion mark last); :meth:`complete_chunks` lists the chunks done (checked against
    their CRC); :meth:`read` returns every column once all chunks are done.

    Attributes
    ----------
    path : Path
    identity : str
    n_cases, chunk_size, n_chunks : int
    columns : list of str
        The result columns (without ``case``), in order.
    """

    def __init__(self, path, group, info):
        self.path = Path(path)
        self._group = group
        self.identity = info["identity"]
        self.n_cases = int(info["n_cases"])
        self.chunk_size = int(info["chunk_size"])
        self.n_chunks = max(1, math.ceil(self.n_cases / self.chunk_size))
        self.columns = list(info["columns"])
        self.info = dict(info)

    # ---------------------------------------------------------------- opening
    @classmethod
    def open(cls, path, *, identity: str, n_cases: int, chunk_size: int, columns, resume: bool = False,
             keys=(), description: str | None = None) -> "StudyStore":
        """Create the store at ``path`` or, with ``resume``, reopen it.

        A new store needs ``path`` not to exist (or to be an empty folder). ``resume=True`` on
        an existing store checks that it is a flexarm study store of the same ``identity``,
        ``n_cases`` and ``columns`` and takes its chunk size (the chunking is part of the
        layout; the results do not depend on it); on a missing path it creates the store.

        Raises
        ------
        StoreError
            ``path`` exists and ``resume`` is False; it is not a flexarm study store; or it
            holds another study (its identity differs: another scenario, sweep, run keywords,
            result columns or code version).
        """
        import zarr

        path = Path(path)
        src = str(path)
        exists = path.exists() and (not path.is_dir() or any(path.iterdir()))
        with _quiet():
            if exists:
                if not resume:
                    raise StoreError(f"{src} exists: resume it (--resume, run_sweep(..., resume=True)) or "
                                     f"remove it to start over")
                try:
                    group = zarr.open_group(path, mode="r+")
                    info = dict(group.attrs[_ATTR])
                except Exception as exc:  # not zarr, or zarr without our attrs
                    raise StoreError(f"{src} is not a flexarm study store ({type(exc).__name__}: {exc})") from None
                if info.get("format") != FORMAT:
                    raise StoreError(f"{src} has store format {info.get('format')!r}, this flexarm writes "
                                     f"{FORMAT}")
                if info.get("identity") != identity or int(info.get("n_cases", -1)) != n_cases \
                        or list(info.get("columns", [])) != list(columns):
                    raise StoreError(
                        f"{src} holds another study ({info.get('n_cases')} cases, identity "
                        f"{str(info.get('identity'))[:12]}, written by flexarm {info.get('version')}); this one "
                        f"has {n_cases} cases, identity {identity[:12]} (another scenario, sweep, run keywords, "
                        f"metrics or code version): use another --store path or remove it")
                return cls(path, group, info)
            from ..physics.jit import kernel_digest

            chunk_size = int(chunk_size)
            if chunk_size < 1:
                raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
            info = {"format": FORMAT, "identity": identity, "n_cases": int(n_cases), "chunk_size": chunk_size,
                    "columns": list(columns), "version": _version(), "kernel": kernel_digest(),
                    "keys": list(keys), "description": description}
            group = zarr.open_group(path, mode="w")
            n_chunks = max(1, math.ceil(n_cases / chunk_size))
            group.create_array(_DONE, shape=(n_chunks,), chunks=(1,), dtype="uint64", fill_value=0,
                               dimension_names=("chunk",))
            group.create_array("case", shape=(n_cases,), chunks=(chunk_size,), dtype="int64", fill_value=-1,
                               dimension_names=("case",))
            group.attrs[_ATTR] = info  # last: a store without it is not a flexarm store (refused, not reused)
        return cls(path, group, info)

    # ---------------------------------------------------------------- chunks
    def bounds(self, j: int) -> tuple[int, int]:
        """The case range ``[lo, hi)`` of chunk ``j``."""
        lo = j * self.chunk_size
        return lo, min(lo + self.chunk_size, self.n_cases)

    def write_chunk(self, j: int, rows: dict) -> None:
        """Write chunk ``j``: ``rows`` maps ``case`` and every column to a 1-D array of the
        chunk's length; the rows first, then the completion mark (1 + their CRC)."""
        lo, hi = self.bounds(j)
        case = np.asarray(rows["case"], dtype=np.int64)
        if case.shape != (hi - lo,) or not np.array_equal(case, np.arange(lo, hi)):
            raise ValueError(f"chunk {j}: expected cases {lo}..{hi - 1}, got {case[:3]}...")
        missing = [c for c in self.columns if c not in rows]
        if missing:
            raise ValueError(f"chunk {j}: missing columns {missing}")
        arrays = {"case": case, **{c: self._as_array(rows[c], hi - lo, c) for c in self.columns}}
        with _quiet():
            for name in ["case", *self.columns]:
                self._array(name, arrays[name])[lo:hi] = arrays[name]
            self._group[_DONE][j] = _crc(arrays, ["case", *self.columns])

    def complete_chunks(self) -> set[int]:
        """The chunks whose rows are written and intact (their CRC matches); a chunk marked
        done whose rows are damaged or missing has its mark cleared (it is redone)."""
        with _quiet():
            marks = self._marks()
            done = set()
            for j in np.flatnonzero(marks):
                j = int(j)
                try:
                    if _crc(self._read_rows(j), ["case", *self.columns]) == int(marks[j]):
                        done.add(j)
                        continue
                except Exception:  # a damaged object: unreadable
                    pass
                self._group[_DONE][j] = 0
        return done

    def read(self) -> dict:
        """Every column (and ``case``) over all cases, as NumPy arrays (strings as an object
        array). Raises ValueError when a chunk is not complete."""
        with _quiet():
            marks = self._marks()
            if not np.all(marks):
                raise ValueError(f"{self.path}: {int(np.sum(marks == 0))} of {self.n_chunks} chunks not done")
            return {name: self._column(name, slice(0, self.n_cases)) for name in ["case", *self.columns]}

    def read_chunks(self, chunks) -> dict:
        """The rows of the given chunks (in their order), as :meth:`read`."""
        parts = [self._read_rows(j) for j in chunks]
        names = ["case", *self.columns]
        if not parts:
            return {name: np.empty(0) for name in names}
        return {name: np.concatenate([p[name] for p in parts]) for name in names}

    def clear(self) -> None:
        """Remove the store folder."""
        shutil.rmtree(self.path)

    # ---------------------------------------------------------------- internals
    @staticmethod
    def _as_array(values, n, name):
        a = np.asarray(values)
        if a.dtype.kind in "OTU":  # (as stored: the CRC is taken of what is read back)
            a = np.array([str(x) for x in a], dtype=object)
        elif a.dtype.kind == "f":
            a = a.astype(np.float64)
        elif a.dtype.kind in "iub":
            a = a.astype(np.int64)
        if a.shape != (n,):
            raise ValueError(f"column {name}: expected {n} values, got shape {a.shape}")
        return a

    def _array(self, name, values):
        if name in self._group:
            return self._group[name]
        if values.dtype.kind == "O":
            dtype, fill = str, ""
        elif values.dtype.kind == "f":
            dtype, fill = "float64", math.nan
        elif values.dtype.kind in "iub":
            dtype, fill = "int64", 0
        else:
            raise ValueError(f"column {name}: cannot store dtype {values.dtype}")
        return self._group.create_array(name, shape=(self.n_cases,), chunks=(self.chunk_size,), dtype=dtype,
                                        fill_value=fill, dimension_names=("case",))

    def _marks(self) -> np.ndarray:
        """The ``chunk_done`` entries; one that cannot be read (a damaged object) counts as 0."""
        arr = self._group[_DONE]
        try:
            return arr[:]
        except Exception:  # one damaged mark: read them one by one
            out = np.zeros(self.n_chunks, dtype=np.uint64)
            for j in range(self.n_chunks):
                try:
                    out[j] = arr[j]
                except Exception:
                    pass
            return out

    def _column(self, name, where):
        a = self._group[name][where]
        if a.dtype.kind in "OTU":
            return np.array([str(x) for x in a], dtype=object)
        return a

    def _read_rows(self, j):
        lo, hi = self.bounds(j)
        names = ["case", *self.columns]
        return {name: self._column(name, slice(lo, hi)) for name in names}

    def __repr__(self):
        return f"StudyStore({str(self.path)!r}, cases={self.n_cases}, chunk_size={self.chunk_size})"
