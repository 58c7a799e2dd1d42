"""The reference-study report, ``report.html`` and ``report.md``, from the files of a folder
written by ``guideway reference``: one document (:func:`reference_document`), two renderings
(:func:`render_html`, :func:`render_markdown`) with the same content.

Layout: a table of contents; the agreement summary with the overview of relative errors;
then section by section each table of [NMI92] in its printed (wide) layout, computed value
above the printed one, cells outside the tolerance marked, discrepancy notes as footnotes,
and right after each table its figures (parity plot, tolerance chart, ...); Section 5 with
the published check values beside Figs. 5.1/5.2 and Section 5.3, and Table 5.3 as printed.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import math
from collections.abc import Collection
from pathlib import Path

import numpy as np
import pandas as pd

from guideway.studies.report_layout import (
    PARAMETER_WORDS,
    SECTION_5_NAMES,
    TABLE_5_3_SEARCH_LIMIT_CM,
    PublicationLayout,
    agreement_overview,
    publication_layout,
    section_5_checks,
    section_5_summary,
)

__all__ = [
    "FIGURE_FILES",
    "read_comparison",
    "reference_document",
    "render_html",
    "render_markdown",
]

_FLOAT_COLUMNS = ("value", "value_consistent", "published", "relative_error")
_BOOL_COLUMNS = ("within_printed_digit", "within_tolerance")


def read_comparison(path: Path) -> pd.DataFrame:
    """A ``comparison_X_Y.csv`` back as the frame ``run_reference_study`` returned (key
    columns as printed strings, values as floats, flags as booleans)."""
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    for col in _FLOAT_COLUMNS:
        if col in df:
            df[col] = pd.to_numeric(df[col].replace("", np.nan))
    for col in _BOOL_COLUMNS:
        if col in df:
            df[col] = df[col].map({"True": True, "False": False, "": pd.NA}).astype("boolean")
    return df


# --- the document ---------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Heading:
    level: int
    anchor: str
    text: str


@dataclasses.dataclass(frozen=True)
class Paragraph:
    text: str
    css: str = "note"


@dataclasses.dataclass(frozen=True)
class WideTable:
    layout: PublicationLayout


@dataclasses.dataclass(frozen=True)
class PlainTable:
    """A table of labelled columns; ``outside``: rows to mark; ``table``: what it belongs to."""

    frame: pd.DataFrame
    table: str
    outside: tuple[bool, ...] = ()
    css: str = "plain"


@dataclasses.dataclass(frozen=True)
class Table53:
    frame: pd.DataFrame


@dataclasses.dataclass(frozen=True)
class Figure:
    """A PNG of the folder; ``table``: the result it belongs to (it follows that result's
    table); ``wide``: drawn across the page, not beside the table."""

    file: str
    caption: str
    table: str
    wide: bool = False


@dataclasses.dataclass(frozen=True)
class Footnotes:
    notes: tuple[str, ...]


Block = Heading | Paragraph | WideTable | PlainTable | Table53 | Figure | Footnotes

#: figure files of a reference folder and the result each belongs to
FIGURE_FILES = {
    "errors_overview.png": "summary",
    "fig_3_1_tradeoff.png": "fig-3-1",
    "fig_3_2_third_octave.png": "fig-3-2",
    "fig_4_period_step.png": "4.1",
    "fig_5_1.png": "fig_5_1",
    "fig_5_2.png": "fig_5_2",
    "fig_section_5_3.png": "section_5_3",
}


def _anchor(table: str) -> str:
    return "table-" + table.replace(".", "-")


def _csv(path: Path) -> pd.DataFrame | None:
    if not path.is_file() or path.stat().st_size == 0:
        return None
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return None
    return frame if len(frame) else None


def _pct(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2%}"


def _table_caption(layout: PublicationLayout) -> str:
    shown = [PARAMETER_WORDS[c] for c in layout.row_keys if c in PARAMETER_WORDS]
    constants = [
        f"{_key_label(k).split(' [')[0]} = {v}"
        for k, v in layout.constants.items()
        if k != "input" and v
    ]
    if layout.has_published:
        what = (
            "Each cell: the computed value, below it (grey) the value printed in [NMI92] "
            f"where the toolkit ships it. Red cells lie outside the tolerance "
            f"({layout.tolerance}); their footnotes give the evidence for the documented "
            "publication discrepancies."
        )
    else:
        what = (
            "Computed values in the printed layout; the publication's values of this table "
            "are not shipped with the toolkit, so nothing is compared here."
        )
    quirk = any(c is not None and c.quirk for r in layout.rows for c in r.cells)
    parts = [what]
    if any(c is None for r in layout.rows for c in r.cells):
        parts.append("-: the publication gives no value there (not in its case list).")
    if shown:
        parts.append("Row parameters: " + "; ".join(shown) + " (NA: not in the model).")
    if constants:
        parts.append("The same for every row: " + ", ".join(constants) + ".")
    if quirk:
        parts.append(
            "† Model I front/rear accelerations as the publication printed them (its pitch "
            "acceleration omits the absolute damper's moment); comparison_X_Y.csv's "
            "value_consistent column holds the physical value."
        )
    return " ".join(parts)


def _summary_blocks(root: Path, comparisons: dict[str, pd.DataFrame], flexible: dict) -> list:
    blocks: list[Block] = [Heading(2, "summary", "Agreement with the published values")]
    summary = _csv(root / "summary.csv")
    if summary is not None:
        order = summary["table"].astype(str).map(lambda t: tuple(int(p) for p in t.split(".")))
        summary = summary.iloc[order.argsort(kind="stable")].reset_index(drop=True)
        overview = agreement_overview(summary)
        blocks.append(
            Paragraph(
                "Per table: values computed, how many the toolkit compares with a printed "
                "value, their relative errors, and the tolerance. Rows outside it are "
                "documented publication discrepancies (docs/validation.md) when the count in "
                "brackets equals the count before it."
            )
        )
        blocks.append(PlainTable(overview, table="summary"))
    s5 = section_5_summary(flexible)
    if len(s5):
        frame = pd.DataFrame(
            {
                "result": s5["name"],
                "compared with": s5["compared_with"],
                "within tolerance": [
                    f"{w} of {n}" if n else "-"
                    for w, n in zip(s5["within"], s5["checks"], strict=True)
                ],
                "max |rel. error|": [_pct(x) for x in s5["max_abs_relative_error"]],
                "tolerance": s5["tolerance"],
            }
        )
        blocks += [
            Paragraph("Section 5 (flexible guideway): the check values the publication quotes."),
            PlainTable(
                frame,
                table="summary-5",
                outside=tuple(
                    bool(n) and w < n for w, n in zip(s5["within"], s5["checks"], strict=True)
                ),
            ),
        ]
    if (root / "errors_overview.png").is_file() and comparisons:
        blocks.append(
            Figure(
                "errors_overview.png",
                "Relative error of every published value, one column per table (log scale; "
                "black bar: median; red crosses: outside the table's tolerance, each a "
                "documented publication discrepancy when the summary says so).",
                "summary",
            )
        )
    return blocks


def _table_blocks(root: Path, table: str, comparison: pd.DataFrame) -> list[Block]:
    layout = publication_layout(table, comparison)
    blocks: list[Block] = [
        Heading(3, _anchor(table), layout.title),
        Paragraph(_table_caption(layout)),
        WideTable(layout),
    ]
    if layout.footnotes:
        blocks.append(Footnotes(layout.footnotes))
    stem = table.replace(".", "_")
    if (root / f"parity_{stem}.png").is_file():
        n_off = len(layout.outside_cases)
        blocks.append(
            Figure(
                f"parity_{stem}.png",
                f"Table {table}: computed against printed value (log-log) for every published "
                f"value; grey bars: each value's tolerance interval ({layout.tolerance}); "
                f"{n_off} outside it, labelled in red.",
                table,
            )
        )
    if (root / f"fig_table_{stem}_tolerance.png").is_file():
        blocks.append(
            Figure(
                f"fig_table_{stem}_tolerance.png",
                f"Table {table} as a chart: the tolerable disturbance of each design row and "
                "the RMS gap it causes (six suspensions, 0.04 g RMS).",
                table,
            )
        )
    if table == "4.1" and (root / "fig_4_period_step.png").is_file():
        blocks.append(
            Figure(
                "fig_4_period_step.png",
                "One period of a two-suspension Model II car (fs 0.75 Hz, fu 5 Hz, ζs 0.25) on "
                "1 cm span steps at 125 m/s: guideway, body accelerations and gaps.",
                table,
            )
        )
    return blocks


def _checks_table(checks: pd.DataFrame, key: str) -> PlainTable:
    mine = checks[checks["result"] == key]
    frame = pd.DataFrame(
        {
            "check": mine["check"],
            "quoted": [f"{q:g}" for q in mine["quoted"]],
            "computed": [f"{c:.4g}" for c in mine["computed"]],
            "rel. error": [f"{e:+.1%}" for e in mine["relative_error"]],
            "within 3 %": ["yes" if w else "NO" for w in mine["within_tolerance"]],
        }
    )
    return PlainTable(
        frame,
        table=key,
        outside=tuple(not bool(w) for w in mine["within_tolerance"]),
        css="checks",
    )


def _section_5_blocks(root: Path, flexible: dict[str, pd.DataFrame]) -> list[Block]:
    if not flexible:
        return []
    checks = section_5_checks(flexible)
    blocks: list[Block] = [
        Heading(2, "section-5", "Section 5 - flexible guideway"),
        Paragraph(
            "25 m spans, modal damping 0.02, 125 m/s. The publication prints no tables for "
            "Figs. 5.1/5.2 and Section 5.3; it quotes check values (listed in "
            "docs/models.md §5.4), compared here within 3 % (they carry two significant "
            "digits) and marked on the figures as black diamonds."
        ),
    ]
    for key in ("fig_5_1", "fig_5_2"):
        if key in flexible:
            blocks += _pressure_figure_blocks(root, checks, key)
    if "section_5_3" in flexible:
        blocks += _section_5_3_blocks(root, checks, flexible["section_5_3"])
    if "table_5_3" in flexible:
        blocks += _table_5_3_blocks(flexible["table_5_3"])
    return blocks


def _pressure_figure_blocks(root: Path, checks: pd.DataFrame, key: str) -> list[Block]:
    """Fig. 5.1 or 5.2 (``key``): its check values and, if drawn, the figure."""
    blocks: list[Block] = [
        Heading(3, key.replace("_", "-"), SECTION_5_NAMES[key].replace(" (", " - ").rstrip(")")),
        _checks_table(checks, key),
    ]
    if (root / f"{key}.png").is_file():
        blocks.append(
            Figure(
                f"{key}.png",
                "Largest midspan deflection over y* of a uniform load W/L_s of length L_p "
                "against the crossing-frequency ratio V_c = (v/L_s)/f*, one curve per "
                "L_p/L_s; black diamonds: the published check values (tolerance 3 %). "
                "Curves that coincide are named on the figure.",
                key,
            )
        )
    return blocks


def _section_5_3_blocks(root: Path, checks: pd.DataFrame, runs: pd.DataFrame) -> list[Block]:
    """Section 5.3: the window rule, its check values, the figure if drawn, every run."""
    blocks: list[Block] = [
        Heading(3, "section-5-3", "Section 5.3 - vehicles and trains on flexible spans"),
        Paragraph(
            "RMS values are over one period of the guideway (one span for single spans, "
            "two spans for two-span continuous beams) once the train's rear is 15 spans "
            "in, checked against the period before; the maximum midspan deflection is the "
            "steady-state one. Earlier releases took the RMS over one span after 5 spans "
            "and the maximum over the whole run: the two-span rows moved by about 10 % "
            "(up to 26 %), single spans by a few per cent, the maximum deflection by at "
            "most 3.7 % (docs/validation.md lists every row before and after)."
        ),
        _checks_table(checks, "section_5_3"),
    ]
    if (root / "fig_section_5_3.png").is_file():
        blocks.append(
            Figure(
                "fig_section_5_3.png",
                "RMS acceleration at front, centre and rear against y* for every case "
                "(colour: suspension; line: span type; marker: one car or a three-car "
                "train; dashed grey: the 0.04 g ride limit; black diamonds: the quoted "
                "values, tolerance 3 %).",
                "section_5_3",
                wide=True,
            )
        )
    return [
        *blocks,
        Paragraph("Every run (worst car of a train for each column):"),
        PlainTable(_section_5_3_frame(runs), table="section_5_3-runs"),
    ]


def _table_5_3_blocks(frame: pd.DataFrame) -> list[Block]:
    """Table 5.3 and, if a row is beyond the searched range, its footnote."""
    blocks: list[Block] = [
        Heading(3, "table-5-3", "Table 5.3 - least span stiffness for a ride limit"),
        Paragraph(
            "For each suspension and span type: the largest y* (least stiffness) at which "
            "the worst RMS acceleration over front, centre and rear of every car of a "
            "three-car train stays within the limit, and the RMS gap over y* there. The "
            "RMS values are over one period of the guideway after 15 spans, as in Section "
            "5.3 (earlier releases: one span after 5 spans): the two-span rows moved by "
            "about 9-18 %, single spans by at most 1.2 % (docs/validation.md gives the "
            "earlier and the present table). The publication's values of this table are "
            "not shipped with the toolkit."
        ),
        Table53(frame),
    ]
    if frame["y_star_cm"].isna().any():
        blocks.append(
            Footnotes(
                (
                    f"beyond the searched range: the limit holds for every y* searched, up "
                    f"to {TABLE_5_3_SEARCH_LIMIT_CM:g} cm (the publication prints "
                    f"'>{TABLE_5_3_SEARCH_LIMIT_CM:g}').",
                )
            )
        )
    return blocks


_SECTION_5_3_WORDS = {
    "model": "model",
    "f_u_hz": "fu [Hz]",
    "span_type": "spans",
    "train_cars": "cars",
    "y_star_cm": "y* [cm]",
    "f_star_hz": "f* [Hz]",
    "crossing_frequency_ratio": "V_c",
    "max_midspan_deflection_over_ystar": "max midspan y/y*",
    "acc_rms_g_front": "RMS acc. front [g]",
    "acc_rms_g_center": "RMS acc. centre [g]",
    "acc_rms_g_rear": "RMS acc. rear [g]",
    "gap_rms_m": "RMS gap [mm]",
}


def _section_5_3_frame(runs: pd.DataFrame) -> pd.DataFrame:
    out = runs[[c for c in _SECTION_5_3_WORDS if c in runs]].copy()
    if "gap_rms_m" in out:
        out["gap_rms_m"] = out["gap_rms_m"] * 1000.0
    return out.rename(columns=_SECTION_5_3_WORDS)


_SECTIONS = (
    ("section-1", "Section 1 - a sinusoidal guideway (Table 1.1)", ()),
    ("section-3", "Section 3 - random guideway roughness", ("3.1", "3.2", "3.3", "3.4")),
    (
        "section-4",
        "Section 4 - span-periodic guideways (steps, ramps, camber)",
        ("4.1", "4.2", "4.3", "4.4", "4.5", "4.6", "4.7", "4.8", "4.9"),
    ),
)


def _beyond_blocks(beyond: dict[str, pd.DataFrame]) -> list[Block]:
    """The clearly marked section that is not in [NMI92] (guideway.studies.beyond)."""
    if not beyond:
        return []
    blocks: list[Block] = [
        Heading(2, "beyond", "Beyond the publication: today's comfort standards"),
        Paragraph(
            "NOT A RESULT OF [NMI92]. The 1992 study judged ride by RMS acceleration and the "
            "1978 ISO boundary; this section applies ISO 2631-1:1997 (Wk), EN 12299 "
            "(simplified vertical-only N_MV = 6 aZP95 with Wb: guideway's cars have no "
            "lateral or longitudinal outputs) and Sperling's Wz (band method) to the study's "
            "cars, on its roughness and on two standard spectra, each over the part of "
            "0.1-80 Hz inside its validity band (docs/comfort.md). There is nothing to "
            "compare with.",
            css="lead",
        ),
    ]
    if "beyond_comfort" in beyond:
        blocks += [
            Heading(3, "beyond-comfort", "Comfort of the study's cars (Model II, 125 m/s)"),
            PlainTable(beyond["beyond_comfort"], table="beyond"),
        ]
    if "beyond_monte_carlo" in beyond:
        frame = beyond["beyond_monte_carlo"]
        runs = int(frame["runs"].iloc[0]) if len(frame) else 0
        blocks += [
            Heading(3, "beyond-monte-carlo", "Monte Carlo band on flexible spans"),
            Paragraph(
                f"The Section 5.3 Model II car (f_u = 3.5 Hz) on single spans (y* = 5 mm) over "
                f"{runs} profiles sampled from the study's roughness (Gaussian realisations): "
                "mean with its 95 % interval, 5/50/95 % percentiles with distribution-free "
                "95 % intervals (with few runs an interval spans the extreme runs)."
            ),
            PlainTable(frame, table="beyond_mc"),
        ]
    return blocks


def reference_document(folder: str | Path, *, include: Collection[str] | None = None) -> list:
    """The report's blocks, in order, for the results in ``folder`` (``include``: the file
    stems of one run, see :func:`guideway.io.html_report.reference_report`)."""
    root = Path(folder)

    def wanted(stem: str) -> bool:
        return include is None or stem in include

    def frames(stems: tuple[str, ...]) -> dict[str, pd.DataFrame]:
        return {
            stem: frame
            for stem in stems
            if wanted(stem) and (frame := _csv(root / f"{stem}.csv")) is not None
        }

    comparisons = {
        p.stem.removeprefix("comparison_").replace("_", "."): read_comparison(p)
        for p in sorted(root.glob("comparison_*.csv"))
        if wanted(p.stem)
    }
    flexible = frames(("fig_5_1", "fig_5_2", "section_5_3", "table_5_3"))
    blocks: list[Block] = [
        Paragraph(
            "Recomputation of [NMI92] (Wormley et al., DOT/FRA/NMI-92/23, 1992) and the [PH] "
            "design example: g = 9.80 m/s², v = 125 m/s, roughness A = 6.1e-8 m, band "
            "0.1-80 Hz. The CSV files beside this report hold every value (one a row, for "
            "machines); this report lays each table out as the publication printed it.",
            css="lead",
        ),
        *_summary_blocks(root, comparisons, flexible),
    ]
    if "table_1_1" in (t11 := frames(("table_1_1",))):
        blocks += _section_1_blocks(t11["table_1_1"])
    for anchor, title, tables in _SECTIONS[1:]:
        figs = [
            f
            for f in _SECTION_FIGURES.get(anchor, ())
            if wanted(Path(f).stem) and (root / f).is_file()
        ]
        blocks += _results_section_blocks(
            root,
            Heading(2, anchor, title),
            {t: comparisons[t] for t in tables if t in comparisons},
            figs,
        )
    blocks += _section_5_blocks(root, flexible)
    blocks += _beyond_blocks(frames(("beyond_comfort", "beyond_monte_carlo")))
    if "ph_cg_offset" in (ph := frames(("ph_cg_offset",))):
        blocks += _ph_blocks(ph["ph_cg_offset"])
    return blocks


def _section_1_blocks(t11: pd.DataFrame) -> list[Block]:
    """Section 1: Table 1.1 (a sinusoidal guideway)."""
    anchor, title, _ = _SECTIONS[0]
    return [
        Heading(2, anchor, title),
        Paragraph(
            "A sinusoidal guideway of amplitude 1 cm passed at 125 m/s: the "
            "frequency, the guideway's acceleration amplitude and the "
            "transmissibility that keeps the car at 0.04 g RMS."
        ),
        PlainTable(
            t11.rename(
                columns={
                    "wavelength_m": "wavelength [m]",
                    "frequency_hz": "frequency [Hz]",
                    "acceleration_amplitude_g": "acceleration amplitude [g]",
                    "transmissibility_for_0_04g_rms": "transmissibility for 0.04 g RMS",
                }
            ),
            table="1.1",
        ),
    ]


#: the figures each results section ends with, in order
_SECTION_FIGURES = {"section-3": ("fig_3_1_tradeoff.png", "fig_3_2_third_octave.png")}

_FIGURE_BLOCKS: dict[str, tuple[Block, ...]] = {
    "fig_3_1_tradeoff.png": (
        Heading(3, "fig-3-1", "Figure 3.1 - ride against gap for families of designs"),
        Figure(
            "fig_3_1_tradeoff.png",
            "RMS car-body acceleration against RMS gap, one curve per design family "
            "(a damping ratio swept along it; open marker: lightest damping); dashed: "
            "0.04 g. One-dimensional vehicle, 125 m/s, A = 6.1e-8 m.",
            "fig-3-1",
        ),
    ),
    "fig_3_2_third_octave.png": (
        Heading(3, "fig-3-2", "Figure 3.2 - one-third-octave spectra"),
        Figure(
            "fig_3_2_third_octave.png",
            "One-third-octave RMS acceleration (with the ISO 2631 reduced-comfort "
            "boundary) and gap per design; one-dimensional vehicle, 125 m/s.",
            "fig-3-2",
        ),
    ),
}


def _results_section_blocks(
    root: Path, heading: Heading, comparisons: dict[str, pd.DataFrame], figures: list[str]
) -> list[Block]:
    """Section 3 or 4: the tables it has results for, then its figures (none: no section)."""
    if not comparisons and not figures:
        return []
    blocks: list[Block] = [heading]
    for table, comparison in comparisons.items():
        blocks += _table_blocks(root, table, comparison)
    for name in figures:
        blocks += _FIGURE_BLOCKS[name]
    return blocks


def _ph_blocks(ph: pd.DataFrame) -> list[Block]:
    """The [PH] heave and pitch modes against the c.g. offset."""
    return [
        Heading(2, "ph", "[PH] heave and pitch modes against the c.g. offset"),
        Paragraph(
            "Natural frequencies and damping ratios of the [PH Table 1] car for radii of "
            "gyration r² = 0.5, 1, 2 and c.g. offsets η from -0.2 to 0.2."
        ),
        PlainTable(
            ph.rename(
                columns={
                    "r2": "r²",
                    "eta": "η",
                    "heave_frequency_hz": "heave frequency [Hz]",
                    "pitch_frequency_hz": "pitch frequency [Hz]",
                    "heave_damping_ratio": "heave damping ratio",
                    "pitch_damping_ratio": "pitch damping ratio",
                }
            ),
            table="ph",
        ),
    ]


def _toc(blocks: list) -> list[Heading]:
    return [b for b in blocks if isinstance(b, Heading)]


# --- HTML ---------------------------------------------------------------------------

CSS = """
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.5rem auto;
       max-width: 1320px; padding: 0 1rem; color: #1d1d1d; line-height: 1.4; }
h1 { font-size: 1.6rem; margin-bottom: 0.3rem; }
h2 { font-size: 1.3rem; margin-top: 2.4rem; border-bottom: 2px solid #345; padding-bottom: 2px; }
h3 { font-size: 1.08rem; margin: 1.8rem 0 0.3rem; color: #234; }
p.lead { font-size: 0.95rem; color: #333; max-width: 70rem; }
p.note { color: #444; font-size: 0.85rem; max-width: 80rem; margin: 0.3rem 0; }
nav.toc { background: #f5f7f9; border: 1px solid #dde3e8; padding: 0.5rem 1rem;
          font-size: 0.85rem; columns: 2; column-gap: 2rem; }
nav.toc ol { margin: 0.2rem 0; padding-left: 1.4rem; }
nav.toc ul { margin: 0.1rem 0 0.3rem; padding-left: 1.1rem; list-style: circle; }
nav.toc li { break-inside: avoid; }
.pair { display: flex; flex-wrap: wrap; gap: 0 1.5rem; align-items: flex-start; }
.pair-table { flex: 0 1 auto; max-width: 100%; }
.pair-table ol.footnotes { width: 0; min-width: 100%; }
.pair-figs { flex: 1 1 420px; max-width: 660px; position: sticky; top: 0.5rem; }
nav.toc a { color: #1f4e79; text-decoration: none; }
.wrap { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; font-size: 0.76rem; margin: 0.4rem 0 0.6rem;
        font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #d4d9de; padding: 2px 5px; text-align: right; vertical-align: top; }
thead th { background: #e9eef2; text-align: center; font-weight: 600; }
tbody th { background: #f6f8fa; font-weight: normal; white-space: nowrap; }
tr.group th { background: #dfe7ee; text-align: left; font-weight: 600; }
td .c { display: block; }
td .p { display: block; color: #777; font-size: 0.92em; }
td.off { background: #ffd9d4; }
td.off .c { font-weight: 700; color: #a0140a; }
td.na { color: #999; text-align: center; }
td.text { text-align: left; }
table.plain td:first-child, table.checks td:first-child { text-align: left; }
tr.off td { background: #ffd9d4; }
sup.fn { color: #a0140a; font-weight: 700; }
ol.footnotes { font-size: 0.8rem; color: #333; margin: 0.2rem 0 0.8rem; max-width: 80rem; }
figure { margin: 0.6rem 0 1.4rem; }
figure img { max-width: 100%; height: auto; border: 1px solid #e3e3e3; }
figure.wide img { width: 100%; }
figcaption { font-size: 0.82rem; color: #444; max-width: 60rem; margin-top: 0.2rem; }
@page { size: A4 landscape; margin: 12mm; }
@media print {
  body { max-width: none; margin: 0; padding: 0; font-size: 9pt; }
  nav.toc { break-after: page; }
  h2 { break-before: page; }
  h3 { break-after: avoid; }
  figure, tr, ol.footnotes { break-inside: avoid; }
  thead { display: table-header-group; }
  .wrap { overflow: visible; }
  .pair { display: block; }
  .pair-figs { position: static; max-width: 60%; }
  a { color: inherit; text-decoration: none; }
  table { font-size: 7.5pt; }
  figure img { max-height: 165mm; width: auto; }
}
"""


def _e(x: object) -> str:
    return html.escape(str(x))


def _fmt(v: object) -> str:
    if isinstance(v, float | np.floating):
        return "" if math.isnan(v) else f"{float(v):.4g}"
    return str(v)


def _wide_html(layout: PublicationLayout) -> str:
    labels = [layout.column_label(c) for c in layout.columns]
    two_rows = any(p for _, p in labels) and len({p for _, p in labels}) > 1
    keys = [_key_label(k) for k in layout.row_keys]
    n_cols = len(keys) + len(labels)
    if two_rows:
        groups: list[tuple[str, int]] = []
        for q, _ in labels:
            if groups and groups[-1][0] == q:
                groups[-1] = (q, groups[-1][1] + 1)
            else:
                groups.append((q, 1))
        head = (
            "<tr>"
            + "".join(f'<th rowspan="2">{_e(k)}</th>' for k in keys)
            + "".join(f'<th colspan="{n}">{_e(q)}</th>' for q, n in groups)
            + "</tr><tr>"
            + "".join(f"<th>{_e(p)}</th>" for _, p in labels)
            + "</tr>"
        )
    else:
        head = (
            "<tr>"
            + "".join(f"<th>{_e(k)}</th>" for k in keys)
            + "".join(f"<th>{_e(q)}</th>" for q, _ in labels)
            + "</tr>"
        )
    body = []
    model = None
    for row in layout.rows:
        if row.model != model:
            model = row.model
            body.append(f'<tr class="group"><th colspan="{n_cols}">Model {_e(model)}</th></tr>')
        cells = "".join(f"<th>{_e(v or 'NA')}</th>" for v in row.keys)
        for cell in row.cells:
            if cell is None:
                cells += '<td class="na">-</td>'
                continue
            mark = "†" if cell.quirk else ""
            fn = f'<sup class="fn">{cell.footnote}</sup>' if cell.footnote else ""
            printed = f'<span class="p">{_e(cell.printed)}</span>' if cell.printed else ""
            css = ' class="off"' if cell.outside else ""
            cells += (
                f'<td{css} data-case="{_e(cell.case)}"><span class="c">'
                f"{_e(_fmt(cell.value))}{mark}{fn}</span>{printed}</td>"
            )
        body.append(f"<tr>{cells}</tr>")
    return (
        f'<div class="wrap"><table class="wide" id="wide-{_e(layout.table)}" '
        f'data-table="{_e(layout.table)}"><thead>{head}</thead>'
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )


def _key_label(key: str) -> str:
    from guideway.studies.report_layout import DESIGN_LABELS

    return DESIGN_LABELS.get(key, key)


def _plain_html(block: PlainTable) -> str:
    frame = block.frame
    flags = list(block.outside) or [False] * len(frame)
    head = "".join(f"<th>{_e(c)}</th>" for c in frame.columns)
    rows = []
    for flag, row in zip(flags, frame.itertuples(index=False), strict=True):
        cells = "".join(
            f'<td class="text">{_e(v)}</td>' if isinstance(v, str) and len(v) > 24 else
            f"<td>{_e(_fmt(v))}</td>"
            for v in row
        )  # fmt: skip
        rows.append(f'<tr class="off">{cells}</tr>' if flag else f"<tr>{cells}</tr>")
    return (
        f'<div class="wrap"><table class="{block.css}" data-table="{_e(block.table)}">'
        f"<thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
    )


def _t53_rows(frame: pd.DataFrame) -> tuple[list[float], list[tuple[str, str, str, list[str]]]]:
    limits = list(dict.fromkeys(float(x) for x in frame["rms_limit_g"]))
    rows = []
    for (model, f_u, span), grp in frame.groupby(["model", "f_u_hz", "span_type"], sort=False):
        cells = []
        for limit in limits:
            sel = grp[np.isclose(grp["rms_limit_g"].astype(float), limit)]
            y = float(sel["y_star_cm"].iloc[0]) if len(sel) else math.nan
            r = float(sel["gap_rms_over_ystar"].iloc[0]) if len(sel) else math.nan
            if math.isnan(y):
                cells += [f">{TABLE_5_3_SEARCH_LIMIT_CM:g}", ""]
            else:
                cells += [f"{y:.2f}", f"{r:.3f}"]
        span_words = "single spans" if str(span) == "single" else "two-span beams"
        rows.append((str(model), f"{float(str(f_u)):g}", span_words, cells))
    return limits, rows


def _t53_html(frame: pd.DataFrame) -> str:
    limits, rows = _t53_rows(frame)
    head = (
        '<tr><th rowspan="2">model</th><th rowspan="2">fu [Hz]</th><th rowspan="2">spans</th>'
        + "".join(f'<th colspan="2">RMS limit {lim:g} g</th>' for lim in limits)
        + "</tr><tr>"
        + "<th>y* [cm]</th><th>gap RMS / y*</th>" * len(limits)
        + "</tr>"
    )
    body = []
    for model, f_u, span, cells in rows:
        tds = ""
        for i, c in enumerate(cells):
            if c.startswith(">"):
                tds += f'<td class="beyond">{_e(c)}<sup class="fn">a</sup></td>'
            elif i % 2 == 1 and not c and cells[i - 1].startswith(">"):
                tds += '<td class="na">-</td>'
            else:
                tds += f"<td>{_e(c)}</td>"
        body.append(f"<tr><th>{_e(model)}</th><th>{_e(f_u)}</th><th>{_e(span)}</th>{tds}</tr>")
    return (
        '<div class="wrap"><table class="wide t53" data-table="5.3">'
        f"<thead>{head}</thead><tbody>{''.join(body)}</tbody></table></div>"
    )


def _pair_key(b: Block) -> str | None:
    """The result a table block belongs to, if its figures go beside it."""
    if isinstance(b, WideTable):
        return b.layout.table
    if isinstance(b, PlainTable) and b.css == "checks":
        return b.table
    return None


def _toc_html(toc: list[Heading]) -> str:
    items: list[str] = []
    open_sub = False
    for h in toc:
        link = f'<a href="#{_e(h.anchor)}">{_e(h.text)}</a>'
        if h.level == 2:
            if open_sub:
                items.append("</ul></li>")
                open_sub = False
            elif items:
                items.append("</li>")
            items.append(f"<li>{link}")
        else:
            if not open_sub:
                items.append("<ul>")
                open_sub = True
            items.append(f"<li>{link}</li>")
    items.append("</ul></li>" if open_sub else "</li>" if items else "")
    return f'<nav class="toc" id="toc"><strong>Contents</strong><ol>{"".join(items)}</ol></nav>'


def _block_html(b: Block, root: Path) -> str:
    if isinstance(b, Heading):
        return f'<h{b.level} id="{_e(b.anchor)}">{_e(b.text)}</h{b.level}>'
    if isinstance(b, Paragraph):
        return f'<p class="{b.css}">{_e(b.text)}</p>'
    if isinstance(b, WideTable):
        return _wide_html(b.layout)
    if isinstance(b, PlainTable):
        return _plain_html(b)
    if isinstance(b, Table53):
        return _t53_html(b.frame)
    if isinstance(b, Footnotes):
        alpha = len(b.notes) == 1 and b.notes[0].startswith("beyond")
        lis = "".join(f"<li>{_e(n)}</li>" for n in b.notes)
        style = ' style="list-style-type: lower-alpha"' if alpha else ""
        return f'<ol class="footnotes"{style}>{lis}</ol>'
    path = root / b.file
    if not path.is_file():
        return ""
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    wide = ' class="wide"' if b.wide else ""
    return (
        f'<figure{wide} data-table="{_e(b.table)}" data-file="{_e(b.file)}">'
        f'<img alt="{_e(b.caption)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{_e(b.caption)}</figcaption></figure>"
    )


def render_html(
    blocks: list, folder: str | Path, *, title: str = "guideway reference study"
) -> str:
    """The self-contained HTML of ``blocks`` (figures from ``folder`` embedded)."""
    root = Path(folder)
    toc = _toc(blocks)
    parts = []
    i = 0
    while i < len(blocks) and isinstance(blocks[i], Paragraph) and blocks[i].css == "lead":
        parts.append(_block_html(blocks[i], root))  # the introduction above the contents
        i += 1
    parts.append(_toc_html(toc))
    while i < len(blocks):
        b = blocks[i]
        table = _pair_key(b)
        if table is not None:
            # the table with its footnotes, and beside it (or below, if too wide) its figures
            j = i + 1
            notes = []
            while j < len(blocks) and isinstance(blocks[j], Footnotes):
                notes.append(_block_html(blocks[j], root))
                j += 1
            figs = []
            while j < len(blocks) and isinstance(blocks[j], Figure) and blocks[j].table == table:
                figs.append(_block_html(blocks[j], root))
                j += 1
            parts.append(
                f'<div class="pair"><div class="pair-table">{_block_html(b, root)}'
                f'{"".join(notes)}</div><div class="pair-figs">{"".join(figs)}</div></div>'
            )
            i = j
            continue
        parts.append(_block_html(b, root))
        i += 1
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{_e(title)}</title><style>{CSS}</style></head><body>"
        f"<h1>{_e(title)}</h1>{''.join(parts)}</body></html>"
    )


# --- Markdown -------------------------------------------------------------------------


def _md(x: object) -> str:
    """A Markdown table cell: ``|`` escaped (``median |rel. error|``), no line breaks."""
    return _fmt(x).replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _md_rows(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(_md(h) for h in header) + " |"]
    lines.append("| " + " | ".join("---" for _ in header) + " |")
    lines += ["| " + " | ".join(_md(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


_SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


def _wide_md(layout: PublicationLayout) -> str:
    labels = [layout.column_label(c) for c in layout.columns]
    positions = len({p for _, p in labels}) > 1
    header = [
        "model",
        *(_key_label(k) for k in layout.row_keys),
        *((f"{q} {p}" if positions and p else q) for q, p in labels),
    ]
    rows = []
    for row in layout.rows:
        cells = [row.model, *(v or "NA" for v in row.keys)]
        for cell in row.cells:
            if cell is None:
                cells.append("-")
                continue
            text = _fmt(cell.value) + ("†" if cell.quirk else "")
            if cell.printed:
                text += f" ({cell.printed})"
            if cell.outside:
                text = f"**{text}** ✗"
            if cell.footnote:
                text += str(cell.footnote).translate(_SUPERSCRIPTS)
            cells.append(text)
        rows.append(cells)
    return _md_rows(header, rows)


def _t53_md(frame: pd.DataFrame) -> str:
    limits, rows = _t53_rows(frame)
    header = ["model", "fu [Hz]", "spans"]
    for lim in limits:
        header += [f"{lim:g} g: y* [cm]", f"{lim:g} g: gap RMS / y*"]
    out = []
    for model, f_u, span, cells in rows:
        out.append(
            [model, f_u, span, *((c + " ᵃ") if c.startswith(">") else (c or "-") for c in cells)]
        )
    return _md_rows(header, out)


def render_markdown(blocks: list, *, title: str = "guideway reference study") -> str:
    """``blocks`` as Markdown: the same headings, wide tables and footnotes; figures linked
    (the PNG files beside ``report.md``)."""
    toc = _toc(blocks)
    lines = [f"# {title}", "", "Contents:", ""]
    for h in toc:
        indent = "  " * (h.level - 2)
        lines.append(f"{indent}- [{h.text}](#{h.anchor})")
    lines.append("")
    for b in blocks:
        if isinstance(b, Heading):
            lines += [f'<a id="{b.anchor}"></a>', "", "#" * b.level + " " + b.text, ""]
        elif isinstance(b, Paragraph):
            lines += [b.text, ""]
        elif isinstance(b, WideTable):
            cap = (
                "Cells: computed (printed); **bold ✗**: outside the tolerance; superscripts: "
                "footnotes."
                if b.layout.has_published
                else "Cells: computed values (no printed values shipped)."
            )
            lines += [cap, "", _wide_md(b.layout), ""]
        elif isinstance(b, PlainTable):
            frame = b.frame
            flags = list(b.outside) or [False] * len(frame)
            rows = [
                [(f"**{_fmt(v)}**" if flag else _fmt(v)) for v in r]
                for flag, r in zip(flags, frame.itertuples(index=False), strict=True)
            ]
            lines += [_md_rows([str(c) for c in frame.columns], rows), ""]
        elif isinstance(b, Table53):
            lines += [_t53_md(b.frame), ""]
        elif isinstance(b, Footnotes):
            for i, note in enumerate(b.notes, start=1):
                mark = "ᵃ" if note.startswith("beyond") else str(i).translate(_SUPERSCRIPTS)
                lines.append(f"- {mark} {note}")
            lines.append("")
        elif isinstance(b, Figure):
            lines += [f"![{b.caption}]({b.file})", "", f"*{b.caption}*", ""]
    return "\n".join(lines)
