"""``report.html`` (self-contained: figures inline as base64 PNG) and ``report.pdf``
(typeset tables and one page per figure, matplotlib's PdfPages: no browser needed), from a
study folder.

Both are drawn from ``results.csv``'s source, the case folders, so ``lagbench report DIR``
regenerates them at any time without running anything, even for a study that is still
running or was interrupted. A report opens with its answers (the observed orders, the
dam-break errors), then the figures, and ends with the full case table.

The report is a list of section builders, :data:`SECTIONS`: each takes the study's
:class:`ReportData` and returns the sections it has data for (none, one or more). A module
adds its own with :func:`register_section`. The HTML comes from the Jinja2 template
``templates/report.html.j2``, shipped with the package.
"""

from __future__ import annotations

import base64
import io
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from jinja2 import Environment, PackageLoader, select_autoescape
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from ..errors import ConfigError
from ..output.atomic import atomic_open, atomic_write_text
from ..output.folder import SUMMARY
from .answers import dam_break_table, orders_table
from .figures import (
    PAPER_PEAK_PA,
    convergence_figures,
    convergence_series,
    dam_break_figures,
    errors_of,
    snapshot_figures,
    stability_figure,
    work_precision_figures,
)
from .layout import (
    REPORT_HTML,
    REPORT_PDF,
    REPORT_SOURCE,
    RESULTS,
    STUDY_COPY,
    read_study_record,
)
from .peer_figures import peer_figures
from .refinement import refinement_section
from .results import metric_columns, write_results
from .scorecard import TITLE, scorecard_table, scorecard_text
from .studyfile import StudySpec, load_study
from .typeset import Table, figure_page, preformatted_pages, text_and_table_pages
from .wall_pressure import p1_section

DPI = 80


@dataclass
class Section:
    title: str
    text: str
    figures: list[tuple[str, Figure]] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    preformatted: str | None = None


@dataclass
class ReportData:
    """What every section builder reads: the folder, its record, the study file as run
    (None when it is missing or no longer parses), the labelled results table and its
    metric columns."""

    study_dir: Path
    record: dict
    spec: StudySpec | None
    table: pd.DataFrame
    metrics: list[str]


SectionBuilder = Callable[[ReportData], list[Section]]

SERIES_HIDDEN = ("l0", "seed")
"""Keys that do not name a series: a series is drawn across l0 and averaged over seeds."""


def labelled(table: pd.DataFrame, cases, base: dict) -> pd.DataFrame:
    """The table with ``label`` (each case's series in its first group), ``group_labels``
    (its series label in every group it belongs to) and ``group_points`` (everything each
    group varied for it, l0 and seed included: the case's name within that group), and
    ``is_base``: whether the case sets nothing but the study's [base] values."""
    by_folder = {c.folder: c for c in cases}
    found = [by_folder[f] for f in table["folder"]]
    return table.assign(
        label=[c.label(hide=SERIES_HIDDEN) for c in found],
        group_labels=[{g: c.label(g, SERIES_HIDDEN) for g in c.groups} for c in found],
        group_points=[{g: c.label(g) for g in c.groups} for c in found],
        group_ranks=[c.ranks for c in found],
        is_base=[all(k in base and base[k] == v for k, v in c.overrides.items())
                 for c in found],
    )


def orders_section(data: ReportData) -> list[Section]:
    series = convergence_series(data.table, data.metrics)
    if not series:
        return []
    orders = orders_table(series, data.spec, errors_of)
    bounded = orders[orders["verdict"] != ""]
    verdict = (f" {int((bounded['verdict'] == 'pass').sum())} of {len(bounded)} bounded "
               "orders reach their bound." if len(bounded) else "")
    return [Section("Observed orders", (
        "The observed order of each series: the least-squares slope of log error against "
        "log l0 over its spacings (errors averaged over seeds at each spacing), with the "
        "95 % confidence interval of the slope (Student's t, spacings - 2 degrees of "
        "freedom). Bounds are the study file's (a sweep's bounds); a series without one "
        f"has no verdict.{verdict}"),
        tables=[Table("Observed order per series and error metric.", orders,
                      highlight="verdict")])]


def dam_break_errors_section(data: ReportData) -> list[Section]:
    errors = dam_break_table(data.table)
    if errors.empty:
        return []
    return [Section("Dam-break errors", (
        "Each dam-break case against Martin & Moyce (1952): the mean relative error of the "
        "surge front and of the residual column height over the measured points, and the "
        f"largest fluid pressure of the run (the paper reports {PAPER_PEAK_PA:,.0f} Pa near "
        "t = 0.8 s). Best front first."),
        tables=[Table("Errors per dam-break case.", errors)])]


def figures_section(title: str, text: str, draw) -> SectionBuilder:
    def build(data: ReportData) -> list[Section]:
        figures = draw(data)
        return [Section(title, text, figures)] if figures else []

    build.__name__ = f"{title.lower().replace(' ', '_')}_section"
    return build


convergence_section = figures_section(
    "Convergence", "Error against particle spacing l0 for each series of cases that differ "
    "only in l0.", lambda d: convergence_figures(d.table, d.metrics))
work_precision_section = figures_section(
    "Error against run time", "Which choice is accurate for its cost: each finished case's "
    "error against its wall time.", lambda d: work_precision_figures(d.table, d.metrics))
peers_section = figures_section(
    "Beside other codes", "Other codes' results (the study's [[peer]] tables), scored by "
    "the same metrics, against run time beside the study's methods.",
    lambda d: peer_figures(d.table))
dam_break_section = figures_section(
    "Dam break", "The seed paper's dam break against Martin & Moyce (1952), its pressure "
    "history, and its particles.",
    lambda d: dam_break_figures(d.table, d.study_dir) + snapshot_figures(d.table,
                                                                          d.study_dir))


def stability_section(data: ReportData) -> list[Section]:
    table = data.table
    if not len(table):
        return []
    stopped = table[table["reason"] != "ok"]
    tables = []
    if len(stopped):
        frame = pd.DataFrame({
            "case": [next(iter(p.values())) for p in stopped["group_points"]],
            "groups": stopped["groups"], "status": stopped["status"],
            "t reached (s)": stopped["t_reached"]})
        tables.append(Table("Cases that did not run to t_end, and why.", frame))
    return [Section(
        "Stability map", f"{int((table['reason'] == 'ok').sum())} of {len(table)} cases ran "
        "to t_end; the table lists the others and why they stopped.",
        stability_figure(table), tables)]


def provenance_section(data: ReportData) -> list[Section]:
    path = Path(data.study_dir) / STUDY_COPY
    return [Section("Study, software and machine", _provenance(data),
                    preformatted=path.read_text() if path.exists() else None)]


def scorecard_section(data: ReportData) -> list[Section]:
    card = scorecard_table(data.table, data.study_dir)
    if card is None:
        return []
    return [Section(TITLE, scorecard_text(),
                    tables=[Table("Every method preset against every scene's bound.", card)])]


def cases_section(data: ReportData) -> list[Section]:
    table = data.table
    frame = table[["case", "groups", "status", "wall_time_s", "steps", "particles"]]
    frame = frame.rename(columns={"wall_time_s": "wall time (s)"})
    return [Section("Cases", f"All {len(table)} cases; results.csv has every column.",
                    tables=[Table("Every case of the study.", frame)])]


def verification_sections(data: ReportData) -> list[Section]:
    """P1 against Buchner (study/wall_pressure.py) and the solution verification
    (study/refinement.py), where the study has their data."""
    sections = []
    for extra in (p1_section(data.table, data.study_dir),
                  refinement_section(data.table, data.study_dir)):
        if extra is not None:
            tables = [Table(caption, frame) for caption, frame in extra.pop("tables", [])]
            sections.append(Section(**extra, tables=tables))
    return sections


SECTIONS: list[SectionBuilder] = [
    scorecard_section, orders_section, dam_break_errors_section, convergence_section,
    work_precision_section, peers_section, dam_break_section, verification_sections,
    stability_section, provenance_section, cases_section,
]
"""The report's sections in order: answers first, the full case table last."""


def register_section(builder: SectionBuilder, after: SectionBuilder | None = None) -> None:
    """Add a section builder after ``after`` (default: before the provenance and case
    table). Registering a builder twice keeps one."""
    if builder in SECTIONS:
        return
    anchor = after if after is not None else SECTIONS[SECTIONS.index(provenance_section) - 1]
    SECTIONS.insert(SECTIONS.index(anchor) + 1, builder)


def report_data(study_dir: Path) -> ReportData:
    record, cases = read_study_record(study_dir)
    results = write_results(study_dir, cases)
    try:
        spec = load_study(Path(study_dir) / STUDY_COPY)
    except ConfigError:
        spec = None
    return ReportData(Path(study_dir), record, spec,
                      labelled(results, cases, record.get("base", {})),
                      metric_columns(results))


def build_sections(study_dir: Path) -> tuple[dict, list[Section]]:
    data = report_data(study_dir)
    return data.record, [s for build in SECTIONS for s in build(data)]


def _provenance(data: ReportData) -> str:
    summary = None
    for folder in data.table["folder"]:
        path = data.study_dir / folder / SUMMARY
        if path.exists():
            summary = json.loads(path.read_text())
            break
    record = data.record
    total = pd.to_numeric(data.table["wall_time_s"], errors="coerce").sum()
    lines = [f"Study {record['name']!r} from {record.get('file')}. "
             f"{record.get('description', '')}".strip(),
             f"Sum of case wall times: {total:.1f} s."]
    if summary is not None:
        versions = ", ".join(f"{k} {v}" for k, v in summary.get("versions", {}).items())
        machine = ", ".join(f"{k} {v}" for k, v in summary.get("machine", {}).items())
        lines += [f"Software: {versions}.", f"Machine: {machine}."]
    return " ".join(lines)


def png_bytes(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()


def _environment() -> Environment:
    return Environment(loader=PackageLoader("lagbench.study", "templates"),
                       autoescape=select_autoescape(["html", "j2"]),
                       trim_blocks=True, lstrip_blocks=True)


def render_html(record: dict, sections: list[Section], images: dict[int, bytes]) -> str:
    """The HTML page; ``images`` holds each figure's PNG by ``id(figure)``."""
    numbered, number = [], 0
    for section in sections:
        figures = []
        for caption, fig in section.figures:
            number += 1
            figures.append({"number": number, "caption": caption,
                            "png": base64.b64encode(images[id(fig)]).decode("ascii")})
        numbered.append({"title": section.title, "text": section.text,
                         "tables": section.tables, "figures": figures,
                         "preformatted": section.preformatted})
    template = _environment().get_template("report.html.j2")
    return template.render(name=record["name"], description=record.get("description"),
                           sections=numbered)


def write_pdf(path: Path, record: dict, sections: list[Section],
              images: dict[int, bytes]) -> None:
    number = 0
    with atomic_open(path, "wb") as fh, PdfPages(fh) as pdf:
        for section in sections:
            title = f"{record['name']}: {section.title}"
            # A section of figures alone opens on its first figure's page.
            heading = None if section.tables or not section.figures else (title, section.text)
            if heading is None:
                for page in text_and_table_pages(title, section.text, section.tables):
                    pdf.savefig(page)
            if section.preformatted:
                for page in preformatted_pages(f"{title}: study file", section.preformatted):
                    pdf.savefig(page)
            for caption, fig in section.figures:
                number += 1
                pdf.savefig(figure_page(images[id(fig)], DPI, f"Figure {number}. {caption}",
                                        heading), dpi=DPI)
                heading = None


def write_report(study_dir: Path) -> list[str]:
    """Write report.html and report.pdf; returns the titles of the sections shown."""
    study_dir = Path(study_dir)
    record, sections = build_sections(study_dir)
    images = {id(fig): png_bytes(fig) for s in sections for _, fig in s.figures}
    atomic_write_text(study_dir / REPORT_HTML, render_html(record, sections, images))
    write_pdf(study_dir / REPORT_PDF, record, sections, images)
    atomic_write_text(study_dir / REPORT_SOURCE, (study_dir / RESULTS).read_text())
    return [s.title for s in sections]
