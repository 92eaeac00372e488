"""Test configuration: one thread for the compiled loops, and the hypothesis profiles of
the property tests.

The tests run the compiled loops on one thread, their serial builds: the parallel builds
take about 50 s to compile with an empty compilation cache, as in CI. The thread-count
tests (tests/test_compiled.py, slow) run the parallel builds and compare them with the
serial ones bit for bit; subprocesses (``python -m lagbench``) keep their own default.

``lagbench`` (the default, for CI): 25 examples per test, derandomised, so every run
draws the same clouds and a failure reproduces at once.

``thorough`` (by hand): 500 examples per test, drawn at random on every run, to look for
clouds the default profile never draws. Select it with the environment variable or
hypothesis' own option:

    LAGBENCH_HYPOTHESIS_PROFILE=thorough python -m pytest tests/test_properties.py
    python -m pytest tests/test_properties.py --hypothesis-profile=thorough

A failing example is printed with the arguments that reproduce it (``print_blob``). Tests
that set their own ``max_examples`` (a dense factorisation per example) keep it under
either profile.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

from lagbench.compiled import set_threads


@pytest.fixture(autouse=True)
def one_thread():
    """Every test starts on one thread (an in-process ``lagbench run`` sets the cores)."""
    set_threads(1)

PROFILE_VARIABLE = "LAGBENCH_HYPOTHESIS_PROFILE"

settings.register_profile(
    "lagbench",
    max_examples=25,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    max_examples=500,
    derandomize=False,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
# --hypothesis-profile, when given, is applied by hypothesis' plugin after this.
settings.load_profile(os.environ.get(PROFILE_VARIABLE, "lagbench"))
