"""Write the reference study: the CSV files of ``spec/OUTPUTS.md``, figures and a report."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from guideway.studies.reference import ReferenceStudyResult, tolerance_rule

__all__ = ["write_reference_study"]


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
    """The OUTPUTS.md file: the case file's key columns in order, then the values."""
    cols = [c for c in df.columns if c not in _RESULT_COLUMNS]
    out = df[cols].copy()
    out["value"] = df["value"].astype(float)
    out["value_consistent"] = df["value_consistent"]
    out["published"] = df["published"]
    return out


def write_reference_study(
    result: ReferenceStudyResult, out_dir: str | Path, *, plots: bool = True
) -> Path:
    """Write every file of the study to ``out_dir`` (CSV files, figures, ``report.md`` and the
    self-contained ``report.html``); returns the HTML report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.table_1_1.to_csv(out / "table_1_1.csv", index=False)
    result.ph_cg_offset.to_csv(out / "ph_cg_offset.csv", index=False)
    for name, df in result.tables.items():
        _table_file(df).to_csv(out / f"table_{name.replace('.', '_')}.csv", index=False)
        df.to_csv(out / f"comparison_{name.replace('.', '_')}.csv", index=False)
    for stem, frame in result.flexible.items():
        frame.to_csv(out / f"{stem}.csv", index=False)
    result.summary.to_csv(out / "summary.csv", index=False)
    result.tradeoff.to_csv(out / "fig_3_1_tradeoff.csv", index=False)
    result.spectra.to_csv(out / "fig_3_2_third_octave.csv", index=False)
    figures: list[str] = []
    if plots:
        import matplotlib.pyplot as plt

        from guideway.plots.periodic import plot_tolerance
        from guideway.plots.ride import plot_third_octave, plot_tradeoff

        drawn = [
            ("fig_3_1_tradeoff.png", plot_tradeoff(result.tradeoff)),
            ("fig_3_2_third_octave.png", plot_third_octave(result.spectra)),
        ]
        for table, what in (("4.3", "step"), ("4.6", "slope"), ("4.9", "camber")):
            if table in result.tables:
                drawn.append(
                    (
                        f"fig_table_{table.replace('.', '_')}_tolerance.png",
                        plot_tolerance(
                            result.tables[table],
                            title=f"[NMI92 Table {table}] tolerable {what}, 0.04 g, 6 susp.",
                        ),
                    )
                )
        from guideway.plots.flexible import plot_pressure_figure, plot_section_5_3

        for stem, label in (("fig_5_1", "single span"), ("fig_5_2", "two-span beam")):
            if stem in result.flexible:
                drawn.append(
                    (f"{stem}.png", plot_pressure_figure(result.flexible[stem], title=label))
                )
        if "section_5_3" in result.flexible:
            drawn.append(("fig_section_5_3.png", plot_section_5_3(result.flexible["section_5_3"])))
        if any(t in result.tables for t in ("4.1", "4.4", "4.7")):
            drawn.append(("fig_4_period_step.png", _period_figure()))
        for name, (fig, _) in drawn:
            fig.savefig(out / name, dpi=130)
            plt.close(fig)
            figures.append(name)
    (out / "report.md").write_text(_report_markdown(result, figures), encoding="utf-8")
    from guideway.io.html_report import write_report

    return write_report(out, out / "report.html")


def _period_figure() -> tuple[Any, Any]:
    """One period of a two-suspension Model II car on the study's span steps."""
    from guideway.models.parameter_sets import NMI92_TWO_SUSPENSION
    from guideway.models.suspension import SuspensionDesign, SuspensionModel
    from guideway.plots.periodic import plot_period
    from guideway.solvers.periodic import PeriodicSteadyStateSolver
    from guideway.studies.reference import STUDY_PROFILES

    design = SuspensionDesign(
        model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25
    )
    profile = STUDY_PROFILES["step"]
    steady = PeriodicSteadyStateSolver().solve(
        NMI92_TWO_SUSPENSION.car(design), profile=profile, speed_m_per_s=125.0
    )
    return plot_period(
        steady.time_history().history,
        profile,
        title="Model II (f_s 0.75, f_u 5 Hz, zeta_s 0.25), 1 cm span steps, 125 m/s",
        standard_gravity=9.80,
    )


def _fmt(x: object) -> str:
    if isinstance(x, float):
        return "" if math.isnan(x) else f"{x:.4g}"
    return str(x)


def _md_table(df: pd.DataFrame) -> str:
    head = "| " + " | ".join(df.columns) + " |"
    sep = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def _report_markdown(result: ReferenceStudyResult, figures: list[str]) -> str:
    lines = [
        "# guideway reference study",
        "",
        "Recomputation of [NMI92] (Wormley et al., DOT/FRA/NMI-92/23, 1992) and the [PH] design",
        f"example. g = {result.standard_gravity} m/s^2, v = 125 m/s, A = 6.1e-8 m, band 0.1-80 Hz.",
        "",
        "## Agreement with the published values",
        "",
        "Each table's tolerance is in the summary: the random-roughness tables to one unit of",
        "the printed last digit, the span-periodic tables to 2 % (gaps to one printed unit).",
        "Rows outside it that are documented publication discrepancies carry their evidence",
        "(docs/validation.md).",
        "",
        _md_table(result.summary) if len(result.summary) else "(no published values in this run)",
        "",
    ]
    for name, df in result.tables.items():
        have = df[df["published"].notna()]
        off = have[~have["within_tolerance"].astype(bool)]
        digit = int((~have["within_printed_digit"].astype(bool)).sum())
        lines += [
            f"## Table {name}",
            "",
            f"{len(df)} rows computed, {len(have)} with a published value"
            + (f" ({tolerance_rule(name)}): {len(have) - len(off)} within it" if len(have) else "")
            + (f", {digit} outside the printed digit." if len(have) else "."),
        ]
        if len(off):
            wanted = ("model", "n_suspensions", "zeta_s", "zeta_u", "zeta_a", "f_s_hz", "f_u_hz",
                      "position", "quantity", "value", "published", "relative_error",
                      "discrepancy_note")  # fmt: skip
            cols = [c for c in wanted if c in off]
            lines += ["", "Rows outside the tolerance:", "", _md_table(off[cols])]
        quirk = df["value_consistent"].notna()
        if quirk.any():
            ratio = float(np.mean(df.loc[quirk, "value_consistent"] / df.loc[quirk, "value"]))
            lines += [
                "",
                f"{int(quirk.sum())} Model I point accelerations are printed with the "
                "publication's output quirk (pitch acceleration without the absolute damper's "
                "moment, MODEL.md §3); "
                "`value_consistent` holds the physically consistent value "
                f"(on average {ratio:.2f} "
                "times the printed one).",
            ]
        lines.append("")
    if result.skipped:
        lines += ["## Not computed in this version", "", ", ".join(result.skipped), ""]
    lines += ["## Figures", ""] + [f"![{f}]({f})" for f in figures]
    lines += [
        "",
        "## Table 1.1 (sinusoidal guideway, 1 cm at 125 m/s)",
        "",
        _md_table(result.table_1_1),
    ]
    lines += ["", "## [PH] c.g. offset", "", _md_table(result.ph_cg_offset), ""]
    return "\n".join(lines)
