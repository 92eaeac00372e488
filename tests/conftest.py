"""Test configuration: a bounded, reproducible hypothesis profile for the property tests."""

from __future__ import annotations

from hypothesis import HealthCheck, settings

# Property tests are reproducible and bounded: the same examples on every run.
settings.register_profile(
    "lagbench",
    max_examples=25,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("lagbench")
