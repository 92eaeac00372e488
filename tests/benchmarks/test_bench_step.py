"""Time-step benchmarks of the dam break (pytest-benchmark).

With the project's default ``--benchmark-disable`` each benchmark runs its target once, as a
smoke test. Time them with

    pytest tests/benchmarks --benchmark-enable [-m 'not slow']

Each round steps a freshly built scene once from rest (the state is not reused between
rounds, so every round measures the same work). The per-stage seconds of the stepper's
timer (neighbours, assembly, solve, rest) go to the benchmark's ``extra_info``: the median
over rounds for one step, the totals for a full run.
"""

from __future__ import annotations

import statistics

import numpy as np
import pandas as pd
import pytest

from lagbench.compiled import set_threads
from lagbench.config import build_config
from lagbench.errors import SimulationFailure
from lagbench.scenes.dam_break import dam_break_metrics
from lagbench.stepper import STAGES, Stepper, run_steps

SEED_L0 = 0.0073
APPROXIMATIONS = ["kernel", "mls2"]
CASES = {
    "seed-1298": dict(l0=SEED_L0, particles=1298, rounds=20),
    "fine-20k": dict(l0=SEED_L0 / 5, particles=22418, rounds=5),  # 100 x 200 fluid
}
CASE_PARAMS = [
    "seed-1298",
    # Slow: the first step above PARALLEL_FROM particles on two threads compiles every
    # parallel loop, about 45 s of a default run with an empty compilation cache.
    pytest.param("fine-20k", marks=pytest.mark.slow),
]


def fresh_stepper(config):
    stepper = Stepper(config, config.scene_object().build(config))
    return stepper, stepper.next_dt()


def bench_one_step(benchmark, config, rounds):
    stage_seconds = []

    def setup():
        return fresh_stepper(config), {}

    def one_step(stepper, dt):
        record = stepper.step(dt)
        stage_seconds.append(dict(stepper.timer.seconds))
        return stepper, record

    stepper, record = benchmark.pedantic(
        one_step, setup=setup, rounds=rounds, iterations=1, warmup_rounds=1
    )
    for stage in STAGES:
        timed = stage_seconds[-rounds:]  # not the warm-up round
        benchmark.extra_info[f"{stage}_s"] = statistics.median(s[stage] for s in timed)
    benchmark.extra_info.update(
        particles=stepper.ps.n, unknowns=record.n_unknowns, solver_iterations=record.iterations
    )
    return stepper, record


@pytest.mark.parametrize("case", CASE_PARAMS)
@pytest.mark.parametrize("approximation", APPROXIMATIONS)
def test_bench_one_step(benchmark, approximation, case):
    spec = CASES[case]
    config = build_config("dam_break", {"l0": spec["l0"], "approximation": approximation})
    stepper, record = bench_one_step(benchmark, config, spec["rounds"])
    assert stepper.ps.n == spec["particles"]
    assert np.isfinite(stepper.ps.pressure).all()
    assert record.p_max > 0


@pytest.mark.slow
@pytest.mark.parametrize("threads", [1, 2])
def test_bench_one_step_85k_threads(benchmark, threads):
    """One mls2 step at l0/10 (84,818 particles) on 1 and 2 threads of the compiled loops:
    their ratio is the speed-up of the parallel loops (the solve, pyamg, is serial)."""
    config = build_config("dam_break", {"l0": SEED_L0 / 10})
    set_threads(threads)
    stepper, record = bench_one_step(benchmark, config, rounds=3)
    benchmark.extra_info["threads"] = threads
    assert stepper.ps.n == 84818
    assert record.p_max > 0


@pytest.mark.slow
@pytest.mark.parametrize("approximation", APPROXIMATIONS)
def test_bench_seed_case_to_one_second(benchmark, approximation):
    """The paper's case to t = 1 s. A run that stops early fails, with what it reached in
    extra_info (reached_t, failure) so the timing is not mistaken for a full run."""
    config = build_config("dam_break", {"approximation": approximation})
    stepper = Stepper(config, config.scene_object().build(config))
    records = []

    def run():
        try:
            run_steps(stepper, config.t_end, on_step=records.append)
        except SimulationFailure as failure:
            return failure
        return None

    failure = benchmark.pedantic(run, rounds=1, iterations=1)
    seconds = stepper.timer.seconds
    benchmark.extra_info.update({f"{stage}_s": seconds[stage] for stage in STAGES})
    benchmark.extra_info.update(
        steps=len(records),
        reached_t=stepper.t,
        seconds_per_step=sum(seconds.values()) / max(len(records), 1),
        fallback_rows=stepper.fallback_total,
        failure=str(failure) if failure else "",
    )
    if failure is None:
        series = pd.DataFrame(
            [{"t": r.t, "p_max": r.p_max, **r.observables} for r in records]
        )
        benchmark.extra_info.update(dam_break_metrics(series, 0.146, config.g))
    else:
        pytest.fail(f"seed case ({approximation}) stopped at t = {stepper.t:.4f} s: {failure}")
    assert config.t_end <= stepper.t < config.t_end + config.dt_max
