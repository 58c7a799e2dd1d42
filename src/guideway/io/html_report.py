"""Self-contained HTML reports (no external resources; figures embedded as data URIs).

* :func:`sweep_report` — a results store: scenario, counts, the results table (each case's
  metrics, those of :meth:`guideway.io.pipeline.ScenarioResult.metrics`; failed cases
  highlighted) and figures of the main metrics against the sweep axes.
* :func:`reference_report` — a reference-study folder (:mod:`guideway.io.reference_report`).
* :func:`magnet_report` — a ``guideway run`` folder of a ``[magnets]`` scenario
  (:mod:`guideway.io.magnet_report`: touchdowns, minimum gap, current and voltage, gap
  exceedance, ride; the run's figures embedded).
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Collection, Iterable
from pathlib import Path

import pandas as pd

from guideway.files import write_text_atomic
from guideway.io.magnet_report import is_magnet_run, magnet_sections
from guideway.io.pipeline import is_headline_metric
from guideway.io.reference_report import reference_document, render_html

__all__ = ["magnet_report", "reference_report", "sweep_label", "sweep_report", "write_report"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.6rem; }
h2 { font-size: 1.25rem; margin-top: 2rem; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 0.8rem; margin: 0.5rem 0; }
th, td { border: 1px solid #ddd; padding: 2px 6px; text-align: right; }
td.text { text-align: left; max-width: 32rem; }
th { background: #f3f3f3; position: sticky; top: 0; }
tr.off td, tr.failed td { background: #ffe3e0; }
.wrap { max-height: 480px; overflow: auto; border: 1px solid #eee; }
figure { margin: 1rem 0; } img { max-width: 100%; border: 1px solid #eee; }
pre { background: #f7f7f7; padding: 0.6rem; font-size: 0.8rem; overflow: auto; }
.note { color: #555; font-size: 0.9rem; }
"""


def _table(
    frame: pd.DataFrame,
    *,
    highlight: Iterable[bool] | None = None,
    css: str = "off",
    max_rows: int = 2000,
) -> str:
    flags = list(highlight) if highlight is not None else [False] * len(frame)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = []
    for flag, (_, row) in zip(flags[:max_rows], frame.head(max_rows).iterrows(), strict=False):
        cells = "".join(
            f'<td class="text">{html.escape(v)}</td>'
            if isinstance(v, str) and len(v) > 24
            else f"<td>{html.escape(_fmt(v))}</td>"
            for v in row
        )
        rows.append(f'<tr class="{css}">{cells}</tr>' if flag else f"<tr>{cells}</tr>")
    more = (
        f'<p class="note">{len(frame) - max_rows} more rows in the data files.</p>'
        if len(frame) > max_rows
        else ""
    )
    body = "".join(rows)
    return (
        f'<div class="wrap"><table><thead><tr>{head}</tr></thead>'
        f"<tbody>{body}</tbody></table></div>{more}"
    )


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return "" if v != v else f"{v:.5g}"
    return str(v)


def _img(png: bytes, caption: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (
        f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


def _page(title: str, body: str) -> str:
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title>"
        f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>{body}</body></html>"
    )


def reference_report(folder: str | Path, *, include: Collection[str] | None = None) -> str:
    """HTML for a folder written by ``guideway reference``
    (:mod:`guideway.io.reference_report`: the publication's table layout, parity plots,
    Section 5 with its check values, a table of contents).

    ``include``: the file stems (``comparison_3_1``, ``table_5_3``, ``fig_5_1``, ...) of one
    run, so that files an earlier run left in the folder are not shown with it; None shows
    every result file in the folder.
    """
    return render_html(reference_document(folder, include=include), folder)


def magnet_report(folder: str | Path) -> str:
    """HTML for a folder written by ``guideway run`` on a ``[magnets]`` scenario: the
    sections of :func:`guideway.io.magnet_report.magnet_sections` and the run's PNG
    figures (``magnet_gaps.png``, written with ``outputs.plots``)."""
    root = Path(folder)
    parts = []
    for section in magnet_sections(root):
        parts += [f"<h2>{html.escape(section.title)}</h2>", f"<p>{html.escape(section.note)}</p>"]
        if section.table is not None:
            parts.append(_table(section.table, highlight=section.highlight or None))
    figures = sorted(root.glob("magnet*.png"))
    if figures:
        parts.append("<h2>Figures</h2>")
        parts += [_img(p.read_bytes(), p.name) for p in figures]
    return _page(f"guideway magnet run: {root.resolve().name}", "".join(parts))


_WORDS = {
    "zeta_s": "secondary damping ratio ζs",
    "zeta_u": "magnetic damping ratio ζu",
    "zeta_a": "absolute damping ratio ζa",
    "mass_ratio": "mass ratio",
    "f_s": "secondary frequency fs",
    "f_u": "magnetic frequency fu",
    "f_star": "span frequency f*",
    "y_star": "span deflection scale y*",
    "speed": "speed",
    "sprung_mass": "sprung mass",
    "pitch_inertia": "pitch inertia",
    "coefficient": "roughness coefficient A",
    "acc_rms": "largest RMS acceleration",
    "gap_rms": "largest RMS gap",
    "max_deflection_over_ystar": "largest midspan deflection / y*",
    "span_length": "span length",
}
_UNITS = (
    ("_m_per_s", "m/s"), ("_kg_m2", "kg m²"), ("_kg_m", "kg/m"), ("_kg", "kg"), ("_hz", "Hz"),
    ("_g", "g"), ("_m", "m"), ("_s", "s"),
)  # fmt: skip
_KINDS = {
    "random": "random roughness",
    "periodic": "span-periodic profile",
    "combined": "roughness and profile",
    "measured": "measured profile",
    "coupled": "flexible guideway",
}


def sweep_label(key: str, *, unit: bool = True) -> str:
    """A sweep axis or metric key in words with its unit: ``"suspension.zeta_s"`` ->
    ``"secondary damping ratio ζs"``, ``"operation.speed_m_per_s"`` -> ``"speed [m/s]"``,
    ``"random.acc_rms_g.max"`` -> ``"largest RMS acceleration [g], random roughness"``;
    unknown keys keep their last part with underscores as spaces."""
    parts = key.split(".")
    kind = _KINDS.get(parts[0]) if len(parts) > 1 else None
    leaf = next((p for p in reversed(parts) if p not in ("max", "min", "mean")), parts[-1])
    if leaf in ("center", "front", "rear") and len(parts) >= 2:
        leaf = parts[-2]
    name, found_unit = leaf, ""
    for suffix, u in _UNITS:
        if leaf.endswith(suffix) and leaf not in _WORDS:
            name, found_unit = leaf.removesuffix(suffix), u
            break
    words = _WORDS.get(leaf, _WORDS.get(name, name.replace("_", " ")))
    if parts[-1] in ("center", "front", "rear"):
        words = words.replace("largest ", "") + f" at the {parts[-1].replace('center', 'centre')}"
    text = f"{words} [{found_unit}]" if unit and found_unit else words
    return f"{text}, {kind}" if kind else text


def sweep_report(store_path: str | Path) -> str:
    """HTML for a sweep results store."""
    from guideway.studies.sweeps import ResultStore

    with ResultStore(store_path, readonly=True, field="source") as store:
        frame = store.frame()
        meta = store.meta()
    axes = [a for a in meta.get("sweep_axes", "").split(",") if a]
    status = frame["status"] if len(frame) else pd.Series([], dtype=str)
    n_done, n_failed = int((status == "done").sum()), int((status == "failed").sum())
    mode = html.escape(meta.get("sweep_mode", ""))
    parts = [
        f'<p class="note">toolkit {html.escape(meta.get("toolkit_version", "?"))}, '
        f"{len(frame)} cases stored: {n_done} done, {n_failed} failed; "
        f"axes {html.escape(', '.join(axes))} ({mode}).</p>"
    ]
    if "scenario" in meta:
        parts += ["<h2>Scenario</h2>", f"<pre>{html.escape(meta['scenario'])}</pre>"]
    metrics = [c for c in frame.columns if is_headline_metric(c)]  # ScenarioResult.metrics()
    if len(frame) and axes and metrics:
        parts.append("<h2>Figures</h2>")
        done = frame[frame["status"] == "done"]
        for metric in metrics:
            parts.append(_sweep_figure(done, axes, metric))
    if len(frame):
        parts.append("<h2>Results</h2>")
        cols = [c for c in frame.columns if c not in ("key", "finished_at")]
        parts.append(_table(frame[cols], highlight=frame["status"].eq("failed"), css="failed"))
    return _page(f"guideway sweep: {Path(store_path).name}", "".join(parts))


def write_report(
    source: str | Path, out: str | Path | None = None, *, include: Collection[str] | None = None
) -> Path:
    """Write ``report.html`` for a results store (``*.sqlite``), a magnet run folder (with
    ``magnet_summary.csv``) or a reference folder (``include``: see :func:`reference_report`)."""
    src = Path(source)
    if src.is_dir() and is_magnet_run(src):
        text = magnet_report(src)
        target = Path(out) if out else src / "report.html"
    elif src.is_dir():
        _check_reference_folder(src)
        text = reference_report(src, include=include)
        target = Path(out) if out else src / "report.html"
    elif src.is_file():
        text = sweep_report(src)
        target = Path(out) if out else src.with_suffix(".html")
    else:
        from guideway.errors import GuidewayValueError

        raise GuidewayValueError(
            "source", str(src), "must be a results store file or a reference-study folder"
        )
    write_text_atomic(target, text)
    return target


#: files of a folder written by ``guideway reference`` (any one of them makes it one)
_REFERENCE_FILES = ("summary.csv", "table_*.csv", "comparison_*.csv", "fig_5_*.csv",
                    "section_5_3.csv")  # fmt: skip


def _check_reference_folder(src: Path) -> None:
    """A folder with none of the reference study's files is a mistake (a wrong path, a run
    not made yet): say so instead of writing an empty report."""
    if not any(next(src.glob(pattern), None) for pattern in _REFERENCE_FILES):
        from guideway.errors import GuidewayValueError

        raise GuidewayValueError(
            "source", str(src),
            "holds no results: give a folder written by `guideway reference` (summary.csv, "
            "table_*.csv, ...) or by `guideway run` on a [magnets] scenario "
            "(magnet_summary.csv), or a results store file",
        )  # fmt: skip


def _sweep_figure(done: pd.DataFrame, axes: list[str], metric: str) -> str:
    """One metric against the first axis (a line per value of the second). Mathtext is
    off: swept values and names are the user's text, and a ``$`` in them (``"a$b"``,
    ``"$\\frac{$"``) is drawn as written instead of failing the whole report."""
    import matplotlib

    from guideway.plots.figures import release, subplots

    with matplotlib.rc_context({"text.parse_math": False}):
        fig, ax = subplots(figsize=(7.0, 4.0), layout="constrained")

        x = axes[0]
        if len(axes) >= 2:
            for value, grp in done.groupby(axes[1]):
                grp = grp.sort_values(x)
                label = f"{sweep_label(axes[1], unit=False)} = {value!s}"
                ax.plot(grp[x], grp[metric], marker="o", ms=3, label=label)
            ax.legend(fontsize=7)
        else:
            grp = done.sort_values(x)
            ax.plot(grp[x], grp[metric], marker="o", ms=3)
        ax.set_xlabel(sweep_label(x))
        ax.set_ylabel(sweep_label(metric))
        ax.grid(True, alpha=0.3)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        release(fig)
        return _img(buf.getvalue(), f"{sweep_label(metric)} against {sweep_label(x)}")
