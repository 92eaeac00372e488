"""The memory guard's estimate against the measured peak memory of a step (slow: each size
is a fresh interpreter; figures printed with ``-s``). No time is asserted."""

from __future__ import annotations

import pytest

from lagbench.config import build_config
from lagbench.runtime.memory import estimate

from .memory import line, measure


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [{}, {"approximation": "mls2:moving=true"}],
                         ids=["weighted", "moving"])
@pytest.mark.parametrize("particles", [84818, 199658])  # fixed costs (compiled code) small
def test_the_guard_does_not_underestimate_a_step(particles, overrides):
    figures = measure(particles, overrides)
    print(line(figures))
    config = build_config("dam_break", {"l0": figures["l0"], **overrides})
    count, needed = estimate(config, config.scene_object())
    assert count == figures["particles"]
    assert figures["bytes_per_particle"] * count < needed
