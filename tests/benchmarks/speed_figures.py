"""Wall-clock figures of the dam break against a baseline tree, alternating in one run.

    PYTHONPATH=$PWD python tests/benchmarks/speed_figures.py --baseline DIR [--rounds 3]
        [--only seed,run,step22k,step85k,startup,solve,l0_4]

DIR is a checkout of lagbench to compare with (for example a ``git worktree`` of an
earlier commit). Every measure runs in a fresh interpreter with PYTHONPATH set to one tree,
baseline and this tree taking turns, so that both see the same load; the table gives the
range over the rounds. Measures:

- ``seed``: the seed dam break's time loop to t = 1 s (run_steps, after one step that
  loads the compiled code);
- ``run``: the whole ``python -m lagbench run dam_break`` (start-up, figures, snapshots);
- ``step22k`` / ``step85k``: the median of one step from rest over a few fresh scenes at
  22,418 and 84,818 particles (mls2), on 1 and 2 threads for this tree;
- ``startup``: this tree's first step in a new process with an empty compilation cache
  (cold) and with the cache it has just written (warm);
- ``l0_4``: the dam break at l0/4 (12,800 fluid particles) to t = 1 s, once each;
- ``numpy_first``: the dam break at l0/4 to t = 0.1 s on 2 threads in a script that
  imports NumPy before lagbench, with no BLAS thread variable set (NumPy loads OpenBLAS
  with a thread per core);
- ``solve``: the pressure solve (solver ``auto``) of steps 3-8 from rest, median, at
  14,738, 22,418 and 84,818 particles (dam break) and 56,675 (dam_break_pressure at
  H/160), one thread. From rest the step is dt_max, not the Courant step, which makes
  these systems harder for ILU(0) than those of a flow under way.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[2]
SEED_L0 = 0.0073

LOOP = """
import json, sys, time
from lagbench.config import build_config
from lagbench.stepper import STAGES, Stepper, run_steps
try:
    from lagbench.compiled import set_threads
    set_threads({threads})
except ImportError:
    pass
config = build_config("dam_break", {overrides})
import inspect
def next_dt(stepper):
    # Trees whose stepper shortens a step to land on an output take the stop time.
    takes_stop = len(inspect.signature(stepper.next_dt).parameters) == 1
    return stepper.next_dt(config.t_end) if takes_stop else stepper.next_dt()
start = time.perf_counter()
stepper = Stepper(config, config.scene_object().build(config))
built = time.perf_counter()
stepper.step(next_dt(stepper))
first = time.perf_counter()
if {steps} == 0:
    stepper.timer.seconds = dict.fromkeys(STAGES, 0.0)
    records = run_steps(stepper, config.t_end)
    done = time.perf_counter()
    out = dict(loop=done - first, steps=len(records), t=stepper.t,
               stages={{k: v / len(records) for k, v in stepper.timer.seconds.items()}})
else:
    times, stages = [], []
    for _ in range({steps}):
        stepper = Stepper(config, config.scene_object().build(config))
        dt = next_dt(stepper)
        t0 = time.perf_counter()
        stepper.step(dt)
        times.append(time.perf_counter() - t0)
        stages.append(dict(stepper.timer.seconds))
    out = dict(step=sorted(times)[len(times) // 2], particles=stepper.ps.n,
               stages={{k: sorted(s[k] for s in stages)[len(stages) // 2] for k in STAGES}})
out.update(build=built - start, first_step=first - built)
print(json.dumps(out))
"""

SOLVE = """
import json
from lagbench.compiled import set_threads
from lagbench.config import build_config
from lagbench.stepper import Stepper
set_threads(1)
config = build_config({scene!r}, {overrides})
stepper = Stepper(config, config.scene_object().build(config))
times, unknowns = [], 0
for k in range(8):
    before = stepper.timer.seconds["solve"]
    record = stepper.step(stepper.next_dt())
    if k >= 2:
        times.append(stepper.timer.seconds["solve"] - before)
        unknowns = record.n_unknowns
print(json.dumps(dict(solve=sorted(times)[len(times) // 2], unknowns=unknowns)))
"""
SOLVE_CASES = (
    ("dam_break", {"l0": SEED_L0 / 4}, "14,738"),
    ("dam_break", {"l0": SEED_L0 / 5}, "22,418"),
    ("dam_break_pressure", {"particles_per_height": 160}, "56,675"),
    ("dam_break", {"l0": SEED_L0 / 10}, "84,818"),
)


ONE_BLAS_THREAD = dict.fromkeys(("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"),
                                "1")
"""Both trees run their BLAS on one thread: the threads measured are the compiled loops'."""


def child(tree: Path, code: str, env: dict | None = None, blas_as_loaded=False) -> dict:
    """The JSON the code prints last, run on ``tree``; ``blas_as_loaded``: without the
    BLAS thread variables (BLAS takes its own default)."""
    environment = dict(os.environ, PYTHONPATH=str(tree), **ONE_BLAS_THREAD, **(env or {}))
    if blas_as_loaded:
        environment = {k: v for k, v in environment.items() if k not in ONE_BLAS_THREAD}
    result = subprocess.run([sys.executable, "-c", code], env=environment, cwd=tree,
                            capture_output=True, text=True, check=True)
    return json.loads(result.stdout.strip().splitlines()[-1])


def whole_run(tree: Path) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lagbench", "run", "dam_break", "--out", out,
                        "--force", "--quiet"],
                       env=dict(os.environ, PYTHONPATH=str(tree), **ONE_BLAS_THREAD),
                       cwd=tree, capture_output=True, check=True)
        return time.perf_counter() - start


def loop_code(overrides: dict, steps: int = 0, threads: int | None = None) -> str:
    return LOOP.format(overrides=repr(overrides), steps=steps, threads=threads)


def span(values: list[float], scale: float = 1.0, digits: int = 2) -> str:
    low, high = min(values) * scale, max(values) * scale
    return f"{low:.{digits}f}" if low == high else f"{low:.{digits}f}-{high:.{digits}f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--only", default="seed,run,step22k,step85k,startup,solve")
    args = parser.parse_args()
    only = set(args.only.split(","))
    trees = {"baseline": args.baseline.resolve(), "this tree": HERE}
    rows: list[tuple[str, str, str]] = []

    def alternate(name, measure, unit, scale=1.0, rounds=args.rounds, digits=2):
        values = {label: [] for label in trees}
        for _ in range(rounds):
            for label, tree in trees.items():
                values[label].append(measure(tree))
        rows.append((f"{name} [{unit}]", span(values["baseline"], scale, digits),
                     span(values["this tree"], scale, digits)))
        print(rows[-1], f"load {os.getloadavg()[0]:.1f}", flush=True)

    if "seed" in only:
        loops = {label: [] for label in trees}

        def seed_loop(tree):
            out = child(tree, loop_code({}))
            loops["this tree" if tree == HERE else "baseline"].append(out)
            return out["loop"]

        alternate("seed dam break, time loop to 1 s", seed_loop, "s")
        for stage in loops["baseline"][0]["stages"]:
            rows.append((f"  of which {stage} per step [ms]",
                         *(span([o["stages"][stage] for o in loops[label]], 1e3)
                           for label in trees)))
    if "run" in only:
        alternate("seed dam break, whole lagbench run", whole_run, "s")
    if "step22k" in only:
        code = loop_code({"l0": SEED_L0 / 5}, steps=5, threads=1)
        alternate("one step, 22,418 particles, 1 thread", lambda t: child(t, code)["step"],
                  "ms", 1e3, digits=0)
    if "step85k" in only:
        for threads in (1, 2):
            code = loop_code({"l0": SEED_L0 / 10}, steps=3, threads=threads)
            alternate(f"one step, 84,818 particles, {threads} thread(s)",
                      lambda t, c=code: child(t, c)["step"], "ms", 1e3, digits=0)
    if "startup" in only:
        with tempfile.TemporaryDirectory() as cache:
            env = {"NUMBA_CACHE_DIR": cache}
            code = loop_code({"t_end": 0.001}, steps=1)
            cold = child(HERE, code, env)
            warm = child(HERE, code, env)
        rows.append(("first step in a new process, cold / warm cache [s]", "",
                     f"{cold['first_step']:.1f} / {warm['first_step']:.2f}"))
    if "solve" in only:
        for scene, overrides, particles in SOLVE_CASES:
            code = SOLVE.format(scene=scene, overrides=repr(overrides))
            alternate(f"pressure solve from rest, {particles} particles, 1 thread",
                      lambda t, c=code: child(t, c)["solve"], "ms", 1e3, rounds=1, digits=0)
    if "l0_4" in only:
        alternate("dam break at l0/4 to 1 s, time loop",
                  lambda t: child(t, loop_code({"l0": SEED_L0 / 4}))["loop"], "s", rounds=1,
                  digits=0)
    if "numpy_first" in only:
        code = "import numpy\n" + loop_code({"l0": SEED_L0 / 4, "t_end": 0.1}, threads=2)
        alternate("dam break at l0/4 to 0.1 s, 2 threads, NumPy imported first",
                  lambda t: child(t, code, blas_as_loaded=True)["loop"], "s")
    width = max(len(r[0]) for r in rows)
    print(f"\n{'measure':<{width}}  {'baseline':>14}  {'this tree':>14}")
    for name, base, new in rows:
        print(f"{name:<{width}}  {base:>14}  {new:>14}")


if __name__ == "__main__":
    main()
