"""Running studies: parallel cases, failures recorded, reruns that do nothing, a real kill and
restart, the Dask path, and reports whose figures and pages are really there."""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from matplotlib.image import imread

from lagbench.cli import main
from lagbench.study import DaskExecutor, LocalExecutor, expand, load_study, run_study
from lagbench.study.progress import StudyProgress

# Coarse (10 x 20 fluid particles), kernel base: a case is a fraction of a second.
TINY = """
[study]
name = "tiny"
scenes = ["hydrostatic"]
[base]
l0 = 0.0146
t_end = 0.02
approximation = "kernel"
"""


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def summaries(out: Path) -> dict[Path, int]:
    return {p: p.stat().st_mtime_ns for p in out.glob("cases/*/summary.json")}


@pytest.fixture(scope="module")
def mixed_study(tmp_path_factory):
    """Runs once: l0 convergence on the tank, a dam break that blows up at once (p_limit far
    below hydrostatic) beside one that runs, and a case that raises inside the run."""
    tmp = tmp_path_factory.mktemp("mixed")
    path = write(tmp, TINY + """
[[sweep]]
name = "l0"
zip = { l0 = [0.0292, 0.0146, 0.0073] }
[[sweep]]
name = "blow-up"
scenes = ["dam_break"]
grid = { p_limit = [1e-3, 50.0] }
[[sweep]]
name = "broken"
set = { beta = 0.9 }
""")
    out = tmp / "out"
    # A file where the case's folder should be: the case cannot run, the others must.
    broken = [c for c in expand(load_study(path)) if c.groups == ["broken"]][0]
    (out / broken.folder).parent.mkdir(parents=True)
    (out / broken.folder).write_text("in the way")
    code = main(["study", str(path), "--out", str(out), "--workers", "2"])
    return path, out, code


@pytest.mark.slow  # the mixed study: about 15 s, shared with the report tests
def test_a_study_runs_every_case_and_tabulates_it(mixed_study):
    _, out, code = mixed_study
    assert code == 1  # one case raised: reported, and the study still finished
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 6
    by_reason = table.groupby("reason")["case"].count().to_dict()
    assert by_reason == {"ok": 4, "pressure_blowup": 1, "error": 1}
    broken = table[table.reason == "error"].iloc[0]
    assert broken.status.startswith("error: OutputExistsError: ")
    assert "is not a folder" in broken.status
    for column in ("status", "reason", "wall_time_s", "neighbours_s", "assembly_s", "solve_s",
                   "rest_s", "steps", "particles", "l0", "p_limit", "bottom_pressure_rel_error",
                   "front_error_mean_rel"):
        assert column in table.columns
    ok = table[table.reason == "ok"]
    assert (ok.wall_time_s > 0).all() and (ok.steps > 0).all()
    assert set(ok.l0) == {0.0292, 0.0146, 0.0073}


@pytest.mark.slow  # 12 s: the study runs twice more
def test_a_rerun_does_no_work_and_force_reruns(mixed_study, tmp_path, capsys):
    path, fixture_out, _ = mixed_study
    out = tmp_path / "mixed"  # a copy: the fixture's folder is read by other tests
    shutil.copytree(fixture_out, out)
    before = summaries(out)
    report = (out / "report.html").stat().st_mtime_ns
    code = main(["study", str(path), "--out", str(out)])
    line = capsys.readouterr().out
    # Only the case that raised is retried (it is not finished); nothing finished reruns.
    assert "(1 run now, 5 done earlier)" in line and code == 1
    assert summaries(out) == before
    assert (out / "report.html").stat().st_mtime_ns > report  # the retried case may differ

    small = write(tmp_path, TINY + "[[sweep]]\ngrid = { beta = [0.9, 0.95] }\n")
    assert main(["study", str(small), "--out", str(tmp_path / "s")]) == 0
    first = summaries(tmp_path / "s")
    html = (tmp_path / "s" / "report.html").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["study", str(small), "--out", str(tmp_path / "s")]) == 0
    assert "(0 run now, 2 done earlier)" in capsys.readouterr().out
    assert summaries(tmp_path / "s") == first
    assert (tmp_path / "s" / "report.html").stat().st_mtime_ns == html  # not even redrawn
    assert main(["study", str(small), "--out", str(tmp_path / "s"), "--force"]) == 0
    again = summaries(tmp_path / "s")
    assert again.keys() == first.keys() and all(again[p] > first[p] for p in first)


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    """Running (a zombie or a vanished process is not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _pdf_pages(path: Path) -> int:
    # matplotlib writes its page objects uncompressed; "/Type /Pages" is the page tree.
    return len(re.findall(rb"/Type\s*/Page\b(?!s)", path.read_bytes()))


@pytest.mark.slow  # the mixed study
def test_the_report_embeds_valid_figures_and_has_pages_per_section(mixed_study):
    _, out, _ = mixed_study
    text = (out / "report.html").read_text()
    sections = re.findall(r"<h2[^>]*>(.*?)</h2>", text)
    # Answers first (orders, dam-break errors), the full case table last.
    assert sections == ["Observed orders", "Dam-break errors", "Convergence",
                        "Error against run time", "Dam break", "Stability map",
                        "Study, software and machine", "Cases"]
    images = re.findall(r'<img [^>]*src="([^"]*)"', text)
    assert len(images) >= 6
    for src in images:
        assert src.startswith("data:image/png;base64,")  # embedded, nothing to fetch
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data.startswith(b"\x89PNG\r\n\x1a\n")
        pixels = imread(io.BytesIO(data), format="png")
        assert pixels.shape[0] > 100 and pixels.shape[1] > 100
        assert pixels.std() > 0  # not a blank canvas
    assert "pressure_blowup" in text and "21,492 Pa" in text
    # The orders table: one row per series over l0 (the tank at three spacings), its order
    # a number with a confidence interval.
    orders = re.search(r"<caption>Observed order per series.*?</table>", text, re.S).group(0)
    cells = re.findall(r"<td[^>]*>(.*?)</td>", orders)
    assert "hydrostatic" in cells and "l0" in cells
    assert re.search(r"-?\d+\.\d+ to -?\d+\.\d+", orders)
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", text, re.S)
    assert len(captions) == len(images) and all(len(c) > 60 for c in captions)
    # Tables typeset on their own pages, a page per figure, each holding its image.
    pdf = (out / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
    assert _pdf_pages(out / "report.pdf") >= len(images) + 2
    assert len(re.findall(rb"/Subtype\s*/Image", pdf)) == len(images)


@pytest.mark.slow  # the mixed study, its report drawn again: about 8 s
def test_report_regenerates_without_running_and_shows_only_sections_with_data(
        tmp_path, capsys):
    path = write(tmp_path, TINY + "[[sweep]]\ngrid = { beta = [0.9, 0.95] }\n")
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 0
    before = summaries(out)
    for name in ("report.html", "report.pdf", "results.csv"):
        (out / name).unlink()
    assert main(["report", str(out)]) == 0
    assert summaries(out) == before
    text = (out / "report.html").read_text()
    # One spacing and no dam break: no convergence and no dam-break section.
    assert re.findall(r"<h2[^>]*>(.*?)</h2>", text) == [
        "Error against run time", "Stability map", "Study, software and machine", "Cases"]
    assert len(pd.read_csv(out / "results.csv")) == 2
    capsys.readouterr()
    assert main(["report", str(tmp_path)]) == 2  # not a study folder
    assert "no study.json" in capsys.readouterr().err


@pytest.mark.slow  # 14 s: a study in a subprocess, killed and run again
def test_a_killed_study_restarts_losing_and_repeating_nothing(tmp_path):
    # Cases of ~0.3-0.5 s each, one worker, so the kill lands after some finished cases and
    # during a running one.
    path = write(tmp_path, TINY.replace("t_end = 0.02", "t_end = 0.12")
                 + "[[sweep]]\ngrid = { beta = [0.90, 0.92, 0.94, 0.96], "
                   "courant = [0.2, 0.3] }\n")
    out = tmp_path / "out"
    command = [sys.executable, "-m", "lagbench", "study", str(path), "--out", str(out),
               "--workers", "1"]
    study = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while len(summaries(out)) < 2 and time.monotonic() < deadline and study.poll() is None:
        time.sleep(0.05)
    assert study.poll() is None, "the study ended before it could be killed"
    workers = children(study.pid)
    study.send_signal(signal.SIGKILL)
    study.wait()
    # The orphaned worker notices its parent is gone and ends: wait until it has.
    deadline = time.monotonic() + 30
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(pid) for pid in workers), "a worker outlived its killed study"
    finished = summaries(out)
    assert 2 <= len(finished) < 8
    assert not (out / "results.csv").exists()  # killed, not interrupted: no table
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"({8 - len(finished)} run now, {len(finished)} done earlier)" in done.stdout
    after = summaries(out)
    assert len(after) == 8
    assert {p: after[p] for p in finished} == finished  # no finished case was touched
    table = pd.read_csv(out / "results.csv")
    assert (table.status == "ok").all() and len(table) == 8
    for folder in table.folder:  # every case is a whole run folder
        summary = json.loads((out / folder / "summary.json").read_text())
        assert 0.12 <= summary["t_end"] < 0.12 + 1e-3
        assert not list((out / folder).rglob(".*.part"))


@pytest.mark.slow  # a LocalCluster's start-up: about 10 s
def test_the_dask_executor_runs_a_study_on_a_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    spec = load_study(write(tmp_path, TINY + "[[sweep]]\ngrid = { beta = [0.9, 0.95] }\n"))
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        executor = DaskExecutor(cluster.scheduler_address)
        outcome = run_study(spec, tmp_path / "out", executor, report=False)
        assert executor.slots == 2
    assert (outcome.total, outcome.ok, outcome.errors) == (2, 2, 0)
    table = pd.read_csv(tmp_path / "out" / "results.csv")
    assert (table.status == "ok").all()
    # The same cases locally: same folders, so nothing reruns.
    again = run_study(spec, tmp_path / "out", LocalExecutor(1), report=False)
    assert again.skipped == 2


def test_progress_counts_cases_and_stays_quiet_off_a_terminal():
    stream = io.StringIO()
    meter = StudyProgress(total=5, skipped=1, slots=2, stream=stream, enabled=True)
    meter.finished(True, 2.0)
    meter.finished(False, 4.0)
    text = meter.text()
    assert "cases 3/5 done" in text and "(1 earlier)" in text
    assert "2 running" in text and "1 failed" in text and "left ~" in text
    meter.finished(True, 3.0)
    assert "1 running" in meter.text()  # fewer cases left than workers
    meter.close()
    assert stream.getvalue().endswith("\n")
    quiet = io.StringIO()
    StudyProgress(total=5, skipped=0, slots=2, stream=quiet).close()  # StringIO is no tty
    assert quiet.getvalue() == ""


@pytest.mark.slow  # spawned workers: about 4 s
def test_local_workers_get_one_blas_thread_each(tmp_path, monkeypatch):
    """The environment a spawned worker starts with: OMP/OpenBLAS/MKL threads = 1, and the
    parent's own environment restored afterwards."""
    from lagbench.study import executors

    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    seen = {}
    real = executors.ProcessPoolExecutor

    def spy(*args, **kwargs):
        seen.update({k: os.environ.get(k) for k in executors.THREAD_VARIABLES})
        return real(*args, **kwargs)

    monkeypatch.setattr(executors, "ProcessPoolExecutor", spy)
    spec = load_study(write(tmp_path, TINY))
    assert run_study(spec, tmp_path / "out", LocalExecutor(1), report=False).ok == 1
    assert set(seen.values()) == {"1"}
    assert os.environ["OMP_NUM_THREADS"] == "7"


def test_snapshots_read_back_as_written(tmp_path):
    import numpy as np

    from lagbench.output.snapshots import Snapshot, read_collection, write_pvd, write_vtp

    rng = np.random.default_rng(1)
    written = [Snapshot(t, rng.normal(size=(5, 2)), rng.normal(size=(5, 2)),
                        rng.normal(size=5), np.array([0, 0, 1, 2, 0], dtype=np.int32))
               for t in (0.0, 0.05)]
    for k, snap in enumerate(written):
        write_vtp(tmp_path / f"s{k}.vtp", snap)
    write_pvd(tmp_path / "p.pvd", [(s.t, f"s{k}.vtp") for k, s in enumerate(written)])
    read = read_collection(tmp_path / "p.pvd")
    assert [s.label for s in read] == ["initial", "scheduled"]
    for a, b in zip(written, read, strict=True):
        assert a.t == b.t
        for name in ("position", "velocity", "pressure", "kind"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.slow  # a study interrupted mid-case: about 7 s
def test_ctrl_c_stops_the_running_cases_at_once_and_keeps_the_table(tmp_path):
    # Cases of several seconds: the interrupt lands while they run.
    path = write(tmp_path, TINY.replace("t_end = 0.02", "t_end = 1.0")
                 + "[[sweep]]\ngrid = { beta = [0.90, 0.95] }\n")
    out = tmp_path / "out"
    study = subprocess.Popen(
        [sys.executable, "-m", "lagbench", "study", str(path), "--out", str(out)],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # A group of its own with SIGINT at its default, as a terminal's foreground job.
        preexec_fn=lambda: (signal.signal(signal.SIGINT, signal.SIG_DFL), os.setpgrp()),
    )
    deadline = time.monotonic() + 60
    while not list(out.glob("cases/*/snapshots")) and time.monotonic() < deadline:
        time.sleep(0.05)  # the cases are running
    assert study.poll() is None
    os.killpg(study.pid, signal.SIGINT)  # Ctrl-C reaches the study and its workers
    _, err = study.communicate(timeout=60)
    assert study.returncode == 130 and err.strip() == "lagbench: interrupted"
    table = pd.read_csv(out / "results.csv")
    # The running cases were stopped, not waited for: each case takes several seconds
    # and at most one can have finished since it started writing snapshots.
    assert len(table) == 2 and set(table.reason) <= {"ok", "not_run"}
    assert "not_run" in set(table.reason)


@pytest.mark.slow  # a two-case study: about 7 s
def test_a_case_the_method_cannot_carry_is_a_failed_case_not_a_bad_file(tmp_path):
    """A radius below the base's minimum: `lagbench run` refuses it (exit 2), a study
    records it as `failed: unsupported` and runs the rest; a rerun leaves it alone."""
    path = write(tmp_path, TINY + """
[[sweep]]
grid = { approximation = ["mls2"], radius = [1.2, 2.1] }
""")
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out)]) == 0
    table = pd.read_csv(out / "results.csv")
    status = dict(zip(table["radius"], table["status"], strict=True))
    assert status[2.1] == "ok"
    assert status[1.2].startswith("failed: unsupported: radius 1.2 l0 is too small")
    assert set(table["reason"]) == {"ok", "unsupported"}
    before = summaries(out)
    assert main(["study", str(path), "--out", str(out)]) == 0
    assert summaries(out) == before
