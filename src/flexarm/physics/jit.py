"""The one numba decorator of the package (a plain-Python fallback keeps the library importable
without numba, at interpreter speed)."""

try:
    from numba import njit, prange

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only without numba
    AVAILABLE = False
    prange = range

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

#: options of every kernel function: cached machine code, NumPy's floating-point error model
#: (a division by zero gives inf/nan, as in NumPy, instead of raising), released GIL (threads run
#: side by side: a run owns its workspace)
KERNEL = dict(cache=True, error_model="numpy", nogil=True)

__all__ = ["njit", "prange", "AVAILABLE", "KERNEL"]
