"""The C allocator keeps the memory a step frees for the next step (glibc only).

A step allocates and frees the same few hundred arrays of up to a few hundred kilobytes
per particle set (pairs, coefficients, matrix entries). By default glibc hands every block
above 128 KiB to the kernel as its own mapping and unmaps it when freed, and it returns
the free top of its heap to the kernel beyond 128 KiB, so each step faults all of its
large arrays' pages in anew. Keeping them (every block below 1 GiB from the heap, and the
heap's free top kept up to 2 GiB) took 5-12 % off a dam-break step of 14,738 particles
(30 steps from t = 0.3 s, one thread), and the process keeps its peak resident size
instead of giving it back between steps. The package imports this module
(lagbench/__init__.py); without glibc it does nothing.
"""

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's <malloc.h>


def keep_freed_memory() -> bool:
    """Set glibc's mmap and trim thresholds (module docstring); False where there is no
    glibc ``mallopt`` (macOS, Windows, musl) or it refuses."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, 2**30)) and bool(mallopt(_M_TRIM_THRESHOLD, 2**31 - 1))


keep_freed_memory()
