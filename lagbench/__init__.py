"""lagbench: benchmarking Lagrangian meshless particle methods."""

from .runtime import blas_threads  # noqa: F401, I001  (first: before NumPy loads BLAS)
from .runtime import allocator  # noqa: F401, I001
