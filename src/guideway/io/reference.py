"""Write the reference study: the CSV files of ``docs/outputs.md``, figures and the report
(``report.md``, ``report.html``; :mod:`guideway.io.reference_report`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from guideway.files import atomic_output, write_text_atomic
from guideway.io.reference_report import read_comparison, reference_document, render_html
from guideway.io.reference_report import render_markdown as _render_markdown
from guideway.studies.reference import ReferenceStudyResult
from guideway.studies.report_layout import agreement_overview, outside_tolerance

__all__ = [
    "ReferenceCheckpoint",
    "agreement_overview",
    "outside_tolerance",
    "write_reference_figures",
    "write_reference_study",
]


_RESULT_COLUMNS = (
    "value",
    "value_consistent",
    "published",
    "relative_error",
    "within_printed_digit",
    "within_tolerance",
    "discrepancy_note",
)


def _table_file(df: pd.DataFrame) -> pd.DataFrame:
    """``table_X_Y.csv`` (docs/outputs.md): the case file's key columns in order, then the
    values."""
    cols = [c for c in df.columns if c not in _RESULT_COLUMNS]
    out = df[cols].copy()
    out["value"] = df["value"].astype(float)
    out["value_consistent"] = df["value_consistent"]
    out["published"] = df["published"]
    return out


def _stem(key: str) -> str:
    """``"3.1"`` -> ``table_3_1``; flexible results (``fig_5_1``, ...) keep their key."""
    return f"table_{key.replace('.', '_')}" if key[:1].isdigit() else key


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` to ``path`` atomically (a reader never sees half a file)."""
    with atomic_output(path) as tmp:
        frame.to_csv(tmp, index=False)


def _is_compared(key: str) -> bool:
    """Whether result ``key`` is a rigid-guideway table set beside published values
    (``"3.1"``, ..., ``"4.9"``), written as ``table_X_Y.csv`` and ``comparison_X_Y.csv``;
    flexible-guideway results (``"table_5_3"``, ``"fig_5_1"``, ...) have one file each."""
    return key[:1].isdigit()


def _write_result(out: Path, key: str, frame: pd.DataFrame) -> None:
    """The file(s) of one result: ``table_X_Y.csv`` (docs/outputs.md) and
    ``comparison_X_Y.csv`` for a table, ``<key>.csv`` for a flexible-guideway result."""
    stem = _stem(key)
    if _is_compared(key) and "value" in frame and "published" in frame:
        _write_csv(_table_file(frame), out / f"{stem}.csv")
        _write_csv(frame, out / f"comparison_{stem.removeprefix('table_')}.csv")
    else:
        _write_csv(frame, out / f"{stem}.csv")


class ReferenceCheckpoint:
    """Results of a reference-study run saved as they finish, so an interrupted run loses
    nothing finished and ``guideway reference --resume`` computes only what is missing.

    ``progress.json`` in the output folder lists the finished results with the toolkit
    ``version`` and ``g`` they were computed with; results of another version or ``g`` are
    never reused.
    """

    def __init__(self, out_dir: str | Path, *, version: str, standard_gravity: float) -> None:
        self.out = Path(out_dir)
        self.version = version
        self.standard_gravity = standard_gravity
        self.finished: list[str] = []

    @property
    def path(self) -> Path:
        return self.out / "progress.json"

    def _manifest(self, *, complete: bool) -> dict[str, Any]:
        return {
            "guideway_version": self.version,
            "standard_gravity": self.standard_gravity,
            "finished": self.finished,
            "complete": complete,
        }

    def _write_manifest(self, *, complete: bool) -> None:
        write_text_atomic(self.path, json.dumps(self._manifest(complete=complete), indent=2))

    def start(self) -> None:
        """Begin a fresh run: forget earlier progress (files are overwritten as they finish)."""
        self.out.mkdir(parents=True, exist_ok=True)
        self.finished = []
        self._write_manifest(complete=False)

    def save(self, key: str, frame: pd.DataFrame) -> None:
        """Write one finished result and record it."""
        self.out.mkdir(parents=True, exist_ok=True)
        _write_result(self.out, key, frame)
        if key not in self.finished:
            self.finished.append(key)
        self._write_manifest(complete=False)

    def mark_complete(self) -> None:
        self._write_manifest(complete=True)

    def load(self) -> dict[str, pd.DataFrame]:
        """The results an earlier run of this version and ``g`` finished (empty if none)."""
        if not self.path.is_file():
            return {}
        try:
            manifest = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            return {}
        if (
            manifest.get("guideway_version") != self.version
            or manifest.get("standard_gravity") != self.standard_gravity
        ):
            return {}
        frames: dict[str, pd.DataFrame] = {}
        for key in manifest.get("finished", []):
            stem = _stem(key)
            if _is_compared(key):
                path = self.out / f"comparison_{stem.removeprefix('table_')}.csv"
                if path.is_file():
                    frames[key] = read_comparison(path)
            elif (self.out / f"{stem}.csv").is_file():
                # a flexible-guideway result (``table_5_3``, ``fig_5_1``, ...): its own file
                frames[key] = pd.read_csv(self.out / f"{stem}.csv")
        self.finished = list(frames)
        return frames


def write_reference_study(
    result: ReferenceStudyResult, out_dir: str | Path, *, plots: bool = True
) -> Path:
    """Write every file of the study to ``out_dir`` (CSV files, figures, ``report.md`` and the
    self-contained ``report.html``); returns the HTML report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(result.table_1_1, out / "table_1_1.csv")
    _write_csv(result.ph_cg_offset, out / "ph_cg_offset.csv")
    for key, frame in [*result.tables.items(), *result.flexible.items()]:
        _write_result(out, key, frame)
    _write_csv(result.summary, out / "summary.csv")
    _write_csv(result.tradeoff, out / "fig_3_1_tradeoff.csv")
    _write_csv(result.spectra, out / "fig_3_2_third_octave.csv")
    figures = write_reference_figures(result, out) if plots else []
    this_run = {
        "summary",
        "table_1_1",
        "ph_cg_offset",
        *(f"comparison_{_stem(key).removeprefix('table_')}" for key in result.tables),
        *result.flexible,
        *(Path(f).stem for f in figures),
    }
    blocks = reference_document(out, include=this_run)
    write_text_atomic(out / "report.md", _render_markdown(blocks))
    target = out / "report.html"
    write_text_atomic(target, render_html(blocks, out))
    return target


def write_reference_figures(result: ReferenceStudyResult, out: Path) -> list[str]:
    """Draw the study's figures into ``out``; returns their file names. Per table with
    published values a parity plot (``parity_X_Y.png``), the overview of relative errors
    (``errors_overview.png``), the tolerance charts, Figs. 3.1/3.2, 5.1/5.2 and Section 5.3
    with the published check values marked, one period on span steps."""
    from guideway.plots.figures import release

    drawn = [*_table_figures(result), *_section_5_figures(result)]
    if any(t in result.tables for t in ("4.1", "4.4", "4.7")):
        drawn.append(("fig_4_period_step.png", _period_figure()))
    names = []
    for name, (fig, _) in drawn:
        with atomic_output(out / name) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        release(fig)
        names.append(name)
    return names


def _table_figures(result: ReferenceStudyResult) -> list[tuple[str, Any]]:
    """(file name, (figure, axes)) of Figs. 3.1/3.2, the parity plots, the overview of
    relative errors and the tolerance charts of Tables 4.3/4.6/4.9."""
    from guideway.plots.periodic import plot_tolerance
    from guideway.plots.reference import plot_error_overview, plot_parity
    from guideway.plots.ride import plot_third_octave, plot_tradeoff
    from guideway.studies.reference import tolerance_rule
    from guideway.studies.report_layout import parity_data, relative_error_overview, table_title

    drawn: list[tuple[str, Any]] = [
        ("fig_3_1_tradeoff.png", plot_tradeoff(result.tradeoff)),
        ("fig_3_2_third_octave.png", plot_third_octave(result.spectra)),
    ]
    for table, frame in result.tables.items():
        if "published" in frame and frame["published"].notna().any():
            drawn.append(
                (
                    f"parity_{table.replace('.', '_')}.png",
                    plot_parity(
                        parity_data(table, frame),
                        title=table_title(table, frame),
                        tolerance=tolerance_rule(table),
                    ),
                )
            )
    errors = relative_error_overview(result.tables)
    if len(errors):
        drawn.append(("errors_overview.png", plot_error_overview(errors)))
    for table, what in (("4.3", "step height"), ("4.6", "slope"), ("4.9", "camber")):
        if table in result.tables:
            drawn.append(
                (
                    f"fig_table_{table.replace('.', '_')}_tolerance.png",
                    plot_tolerance(
                        result.tables[table],
                        title=f"Table {table}: tolerable span {what} for 0.04 g RMS, "
                        "six suspensions, 125 m/s",
                    ),
                )
            )
    return drawn


def _section_5_figures(result: ReferenceStudyResult) -> list[tuple[str, Any]]:
    """(file name, (figure, axes)) of Figs. 5.1/5.2 and Section 5.3, the published check
    values marked."""
    from guideway.plots.flexible import plot_pressure_figure, plot_section_5_3
    from guideway.studies.report_layout import section_5_checks

    drawn: list[tuple[str, Any]] = []
    checks = section_5_checks(result.flexible)
    for stem, label in (("fig_5_1", "single span"), ("fig_5_2", "two-span beam")):
        if stem in result.flexible:
            drawn.append(
                (
                    f"{stem}.png",
                    plot_pressure_figure(
                        result.flexible[stem],
                        title=label,
                        checks=checks[checks["result"] == stem],
                    ),
                )
            )
    if "section_5_3" in result.flexible:
        drawn.append(
            (
                "fig_section_5_3.png",
                plot_section_5_3(
                    result.flexible["section_5_3"],
                    checks=checks[checks["result"] == "section_5_3"],
                ),
            )
        )
    return drawn


def _period_figure() -> tuple[Any, Any]:
    """Draws one period of a Model II car on span steps (computed by
    :func:`guideway.studies.reference.period_step_history`)."""
    from guideway.plots.periodic import plot_period
    from guideway.studies.reference import period_step_history

    period = period_step_history()
    return plot_period(period.history, period.profile, title=period.title, standard_gravity=9.80)
