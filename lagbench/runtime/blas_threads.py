"""One BLAS thread in a ``lagbench`` process, unless the environment says otherwise.

The compiled loops hold the cores (``lagbench run --threads``); BLAS serves only small
dense products, such as the coarsest level of an AMG cycle, a residual's norm or the
particles' heights, where OpenBLAS's threads cost more in waking and spinning than they
compute, and many times more when other processes share the cores. After a call, its
threads spin on the cores for a while, waiting for the next: on two cores, an l0/4 dam-break
step on two compiled threads took 2.3x as long with two OpenBLAS threads as with one
(104 against 45 ms).

BLAS reads the variables below once, when NumPy loads it, so the package imports this
module first (lagbench/__init__.py), which serves the command line and every script that
imports lagbench before NumPy. A script that imported NumPy (or SciPy) first has its BLAS
loaded with a thread per core: threadpoolctl sets the loaded libraries to one thread
then. A variable the user set is left alone, and so is the BLAS it governs.
"""

import os
import sys

BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

_USER_SET = [name for name in BLAS_THREAD_VARIABLES if name in os.environ]
for name in BLAS_THREAD_VARIABLES:
    os.environ.setdefault(name, "1")


def limit_loaded_blas() -> bool:
    """One thread for every BLAS library this process has loaded already; False when there
    was none to limit (NumPy not imported yet: it will read the variables) or the user set
    a thread variable."""
    if _USER_SET or "numpy" not in sys.modules:  # SciPy loads NumPy first
        return False
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    return True


limit_loaded_blas()
