"""lagbench: benchmarking Lagrangian meshless particle methods."""

from . import blas_threads  # noqa: F401, I001  (first: before NumPy loads BLAS)
from . import allocator  # noqa: F401, I001
