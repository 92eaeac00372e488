"""Running a study: validate every case, run the unfinished ones, tabulate, report.

The folder it writes is described in :mod:`lagbench.study.layout`. A case whose folder
holds a ``summary.json`` is finished and is not run again unless ``force``. Run folders
write their summary last and atomically, so a study killed at any moment leaves finished
cases whole and unfinished ones without a summary: the next invocation reruns exactly those,
each from its checkpoint when it has one of the same code (lagbench.checkpoint;
executors.run_case decides).
"""

from __future__ import annotations

import time
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

from ..output.folder import SUMMARY
from .cases import Case, expand
from .executors import Executor
from .layout import RESULTS, report_stamp, results_stamp, write_study_record
from .peers import PEERS_DIR, peer_cases, score_peers
from .progress import StudyProgress, clock
from .results import earlier_errors, write_results
from .studyfile import StudySpec


@dataclass
class StudyOutcome:
    out: Path
    total: int
    skipped: int
    """Cases finished by an earlier invocation."""
    ok: int
    failed: int
    errors: int
    seconds: float
    report: bool
    """Whether the report was (re)written."""

    def line(self, name: str) -> str:
        ran = self.total - self.skipped
        return (f"study {name}: {self.total} cases ({ran} run now, {self.skipped} done earlier); "
                f"{self.ok} ok, {self.failed} failed, {self.errors} errors; "
                f"{clock(self.seconds)}; results in {self.out / RESULTS}"
                + (f", report {self.out / 'report.html'}" if self.report else ""))


def default_out(spec: StudySpec) -> Path:
    return Path("runs") / spec.name


def task_of(out: Path, case: Case) -> dict:
    return {"scene": case.scene, "overrides": case.overrides, "folder": case.folder,
            "path": str((out / case.folder).resolve())}


def run_study(spec: StudySpec, out: Path, executor: Executor, force: bool = False,
              confirm: bool = False, progress: bool | None = None,
              report: bool = True) -> StudyOutcome:
    """Run ``spec`` into ``out`` with ``executor``; raises StudyFileError before any case runs
    when the file is wrong. ``progress`` None: on a terminal only."""
    start = time.perf_counter()
    out = Path(out)
    cases = expand(spec, confirm=confirm)
    peers = peer_cases(spec, cases)
    executor.check()
    write_study_record(out, spec, cases + [case for case, _ in peers])
    # Peers first: scoring is cheap, and a bad file must stop the study before any case runs.
    scored = score_peers(out, peers, force=force)
    todo = [c for c in cases if force or not (out / c.folder / SUMMARY).exists()]
    # Longest first, so that the last case to finish is a short one and no worker idles.
    todo.sort(key=lambda c: c.cost, reverse=True)
    meter = StudyProgress(len(cases), len(cases) - len(todo), executor.slots,
                          enabled=progress)
    meter.draw(force=True)
    # Errors of cases not run now stay as the last table had them; the rest are new.
    rerun = {c.folder for c in todo}
    errors = {k: v for k, v in earlier_errors(out).items() if k not in rerun}
    # closing(): on Ctrl-C the executor's cleanup (cancel what is queued) runs now, not when
    # the traceback lets go of the generator.
    try:
        with closing(executor.run(task_of(out, c) for c in todo)) as finished:
            for task, record in finished:
                meter.finished(record["status"] == "ok", record["wall_time_s"])
                if record["reason"] == "error":
                    errors[task["folder"]] = record
    finally:
        meter.close()
        # Even after Ctrl-C the table says what is done: it is read from the folders.
        table = write_results(out, cases + [case for case, _ in peers], errors)
    previous = report_stamp(out)
    wrote = False
    if report and (todo or scored or previous is None or previous != results_stamp(out)):
        from .report import write_report  # here: the report's imports would slow every run

        write_report(out)
        wrote = True
    reasons = table[~table["folder"].str.startswith(f"{PEERS_DIR}/")]["reason"]
    return StudyOutcome(
        out=out, total=len(cases), skipped=len(cases) - len(todo),
        ok=int((reasons == "ok").sum()), failed=int((~reasons.isin(["ok", "error",
                                                                     "not_run"])).sum()),
        errors=int((reasons == "error").sum()), seconds=time.perf_counter() - start,
        report=wrote,
    )
