"""The HTML reports render in headless Chromium with no console errors and no external
requests, and the reference report reads like a validation document: a table of contents,
one wide table per published table with exactly the rows outside the tolerance marked,
each figure right after its table, nothing wider than a 1400 px window, and a PDF through
the browser's print (screenshots in ``test-artifacts/``).

Needs Playwright (a test dependency) driving the system Chromium (``/usr/bin/chromium``;
``.ci/run`` installs Debian's package when it is missing)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from guideway.cli import main
from guideway.studies.reference import load_published
from guideway.studies.report_layout import case_key, key_columns
from tests.conftest import REPO

ARTIFACTS = REPO / "test-artifacts"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ONLY = "3.1,3.3,4.3,4.7,5.1"
PUBLISHED = ("3.1", "3.3", "4.7")

_LAYOUT_JS = """() => {
  const after = (a, b) => !!(a.compareDocumentPosition(b) & Node.DOCUMENT_POSITION_FOLLOWING);
  const headings = Array.from(document.querySelectorAll('h2, h3'));
  const figures = Array.from(document.querySelectorAll('figure')).map(f => {
    const t = f.dataset.table;
    const table = document.querySelector(`table[data-table="${t}"]`);
    if (!table) return {table: t, file: f.dataset.file, found: false};
    const next = headings.find(h => after(table, h));
    return {table: t, file: f.dataset.file, found: true, afterTable: after(table, f),
            beforeNextHeading: next ? after(f, next) : true};
  });
  return {
    toc: Array.from(document.querySelectorAll('nav.toc a')).map(a => a.getAttribute('href')),
    headings: headings.map(h => ({id: h.id, text: h.textContent})),
    wide: Array.from(document.querySelectorAll('table.wide')).map(t => t.dataset.table),
    off: Object.fromEntries(Array.from(document.querySelectorAll('table.wide')).map(t =>
      [t.dataset.table, Array.from(t.querySelectorAll('td.off')).map(c => c.dataset.case)])),
    figures,
    scrollWidth: document.scrollingElement.scrollWidth,
    overflowing: Array.from(document.querySelectorAll('.wrap'))
      .filter(w => w.scrollWidth > w.clientWidth + 1).length,
  };
}"""


def _browser(p):
    return p.chromium.launch(
        executable_path=CHROMIUM,
        args=["--no-sandbox", "--disable-gpu", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--no-first-run"],
    )  # fmt: skip


def _render(html_path: Path, shot: Path, *, width: int = 1280, extra=None) -> dict[str, object]:
    playwright = pytest.importorskip(
        "playwright.sync_api",
        reason="the browser test needs Playwright: pip install 'guideway[test]'",
    )
    if CHROMIUM is None:
        pytest.skip("no system Chromium (.ci/run installs Debian's chromium)")
    console_errors: list[str] = []
    requests: list[str] = []
    with playwright.sync_playwright() as p:
        browser = _browser(p)
        page = browser.new_page(viewport={"width": width, "height": 900})
        page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: console_errors.append(str(e)))
        page.on("request", lambda r: requests.append(r.url))
        page.goto(html_path.resolve().as_uri())
        page.wait_for_load_state("load")
        info = {
            "tables": page.locator("table").count(),
            "images": page.locator("img").count(),
            "loaded_images": page.evaluate(
                "Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length"
            ),
            "title": page.title(),
        }
        if extra is not None:
            info.update(extra(page))
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(shot), full_page=False)
        browser.close()
    external = [u for u in requests if not (u.startswith("file://") or u.startswith("data:"))]
    info["console_errors"] = console_errors
    info["external"] = external
    return info


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    result = CliRunner().invoke(main, ["reference", "--out", str(out), "--only", ONLY, "-q"])
    assert result.exit_code == 0, result.output
    return out


def _expected_outside(out: Path, table: str) -> set[str]:
    """Case keys of the rows of ``comparison_X_Y.csv`` outside the tolerance."""
    df = pd.read_csv(out / f"comparison_{table.replace('.', '_')}.csv", dtype=str,
                     keep_default_na=False)  # fmt: skip
    keys = key_columns(df)
    off = df[(df["published"] != "") & (df["within_tolerance"] != "True")]
    return {case_key(r, keys) for _, r in off.iterrows()}


def test_reference_report_reads_like_a_validation_document(reference_run):
    out = reference_run
    html = out / "report.html"
    text = html.read_text(encoding="utf-8")
    assert "http://" not in text
    assert "https://" not in text

    def layout(page):
        data = page.evaluate(_LAYOUT_JS)
        pdf = page.pdf(format="A4", landscape=True, print_background=True)
        ARTIFACTS.mkdir(exist_ok=True)
        (ARTIFACTS / "reference_report.pdf").write_bytes(pdf)
        data["pdf_pages"] = len(re.findall(rb"/Type\s*/Page(?![s\w])", pdf))
        return data

    info = _render(html, ARTIFACTS / "reference_report.png", width=1400, extra=layout)
    assert info["console_errors"] == []
    assert info["external"] == []
    assert info["loaded_images"] == info["images"]
    # the table of contents links every heading, in order
    headings = info["headings"]
    assert info["toc"] == [f"#{h['id']}" for h in headings]
    texts = [h["text"] for h in headings]
    assert "Table 3.3 - two suspensions, random roughness" in texts
    assert "Fig. 5.1 - pressure load, single span" in texts
    assert not any("_" in t for t in texts), texts  # headings in words, not file names
    # one wide table per table of the run; the marked cells are the rows outside tolerance
    assert info["wide"] == ["3.1", "3.3", "4.3", "4.7"]
    for table in PUBLISHED:
        assert set(info["off"][table]) == _expected_outside(out, table), table
    assert len(info["off"]["3.1"]) == 2
    assert info["off"]["4.3"] == []  # no published values shipped: nothing marked
    # every figure right after its table (before the next heading)
    figures = info["figures"]
    files = {f["file"] for f in figures}
    assert {"parity_3_1.png", "parity_3_3.png", "parity_4_7.png", "fig_5_1.png",
            "fig_table_4_3_tolerance.png", "errors_overview.png"} <= files  # fmt: skip
    for fig in figures:
        if fig["table"].startswith("fig-3"):
            continue  # Figs. 3.1/3.2 have no table of their own
        assert fig["found"], fig
        assert fig["afterTable"], fig
        assert fig["beforeNextHeading"], fig
    # nothing wider than the window, no table scrolled sideways
    assert info["scrollWidth"] <= 1400
    assert info["overflowing"] == 0
    assert int(info["pdf_pages"]) >= 5


def test_report_md_carries_the_same_content(reference_run):
    markdown = (reference_run / "report.md").read_text(encoding="utf-8")
    html = (reference_run / "report.html").read_text(encoding="utf-8")
    for heading in re.findall(r'<h[23] id="[^"]+">([^<]+)</h[23]>', html):
        assert f" {heading.replace('&#x27;', chr(39))}\n" in markdown, heading
    for png in re.findall(r'data-file="([^"]+)"', html):
        assert f"]({png})" in markdown, png
        assert (reference_run / png).is_file()
    # a marked cell: computed (printed), bold and crossed
    csv = pd.read_csv(reference_run / "comparison_3_1.csv", dtype=str, keep_default_na=False)
    off = csv[(csv["published"] != "") & (csv["within_tolerance"] == "False")].iloc[0]
    published = load_published("3.1")
    keys = [c for c in published.columns if c not in ("value", "note")]
    text = published.loc[(published[keys] == off[keys]).all(axis=1), "value"].item()
    value = float(off["value"])
    assert f"**{value:.4g} ({text})** ✗" in markdown


def test_sweep_report_renders(tmp_path):
    store = tmp_path / "s.sqlite"
    sweep = REPO / "examples" / "sweep_damping_speed.toml"
    assert (
        CliRunner()
        .invoke(main, ["sweep", str(sweep), "--store", str(store), "-q", "--serial"])
        .exit_code
        == 0
    )
    result = CliRunner().invoke(main, ["report", str(store), "--out", str(tmp_path / "sweep.html")])
    assert result.exit_code == 0, result.output
    text = (tmp_path / "sweep.html").read_text(encoding="utf-8")
    assert "largest RMS acceleration [g], random roughness against secondary damping ratio" in text
    assert "random.acc_rms_g.max vs" not in text  # figure captions in words, not keys
    info = _render(tmp_path / "sweep.html", ARTIFACTS / "sweep_report.png")
    assert info["console_errors"] == []
    assert info["external"] == []
    assert int(info["tables"]) == 1
    assert int(info["images"]) >= 2
    assert info["loaded_images"] == info["images"]


def test_report_of_a_missing_source_is_a_clear_error(tmp_path):
    result = CliRunner().invoke(main, ["report", str(tmp_path / "nothing")])
    assert result.exit_code == 2
    assert "results store file or a reference-study folder" in result.output


def test_report_of_a_folder_without_results_is_a_clear_error(tmp_path):
    folder = tmp_path / "empty"
    folder.mkdir()
    (folder / "notes.txt").write_text("not a result\n")
    result = CliRunner().invoke(main, ["report", str(folder)])
    assert result.exit_code == 2
    assert "holds no results" in result.output
    assert "guideway reference" in result.output
    assert not (folder / "report.html").exists()
