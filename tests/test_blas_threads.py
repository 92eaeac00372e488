"""lagbench's BLAS runs one thread, whether a script imports NumPy before lagbench or not,
and a thread count the user set is kept (lagbench/runtime/blas_threads.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from lagbench.runtime.blas_threads import BLAS_THREAD_VARIABLES

NUMPY_FIRST = """
import json
import numpy
from threadpoolctl import threadpool_info

def blas_threads():
    return max(lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas")

before = blas_threads()
import lagbench
print(json.dumps([before, blas_threads()]))
"""


def threads_around_import(**variables: str) -> tuple[int, int]:
    """BLAS threads of a fresh interpreter that imports NumPy, then lagbench."""
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    result = subprocess.run([sys.executable, "-c", NUMPY_FIRST], env={**env, **variables},
                            capture_output=True, text=True, check=True)
    before, after = json.loads(result.stdout)
    if before < 2:
        pytest.skip("this machine's BLAS starts with one thread: nothing to limit")
    return before, after


def test_blas_loaded_before_lagbench_gets_one_thread():
    before, after = threads_around_import()
    assert after == 1, f"BLAS had {before} threads before lagbench, {after} after"


def test_a_thread_count_the_user_set_is_kept():
    assert threads_around_import(OPENBLAS_NUM_THREADS="2") == (2, 2)
