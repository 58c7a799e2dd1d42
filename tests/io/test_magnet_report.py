"""``guideway report`` on a ``guideway run`` folder of a ``[magnets]`` scenario: the magnet
section (touchdowns, minimum gap, current and voltage, gap exceedance) shows the values of
the run's ``magnet_summary.csv`` and ``events.csv``."""

from __future__ import annotations

import html
import re
import shutil

import pandas as pd
import pytest
from click.testing import CliRunner

from guideway.cli import main
from guideway.io.magnet_report import EVENT_COLUMNS, magnet_sections
from tests.conftest import REPO


@pytest.fixture(scope="module")
def touchdown_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("magnets") / "td"
    result = CliRunner().invoke(
        main, ["run", str(REPO / "examples" / "ems_touchdown.toml"), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    return out


def _text(page: str) -> str:
    return html.unescape(re.sub(r"<[^>]+>", " ", page))


def _report(folder) -> str:
    result = CliRunner().invoke(main, ["report", str(folder)])
    assert result.exit_code == 0, result.output
    return (folder / "report.html").read_text(encoding="utf-8")


def test_the_report_of_a_touchdown_run_shows_the_runs_values(touchdown_run):
    summary = pd.read_csv(touchdown_run / "magnet_summary.csv")
    events = pd.read_csv(touchdown_run / "events.csv")
    assert len(events) == 1
    page = _report(touchdown_run)
    assert page.startswith("<!DOCTYPE html>")
    assert "http://" not in page  # self-contained
    assert "https://" not in page
    text = _text(page)
    for title in ("Touchdowns", "Minimum gap", "Current and voltage", "Gap exceedance"):
        assert title in text
    event = events.iloc[0]
    assert f"t = {event['time_s']:.4g} s, x = {event['position_m']:.5g} m" in text
    assert f"{event['time_s']:.5g}" in text  # the event's row
    row = summary.iloc[0]
    assert f"largest coil current {row['max_current_a']:.5g} A" in text
    assert f"{100 * row['p_exceed_0.001_m']:.5g}" in text  # time over 1 mm, in %
    assert f"{1e3 * row['rms_deviation_m']:.5g}" in text
    assert "time |g - g0| > 1 mm [%]" in text
    assert '<tr class="off">' in page  # the touchdown rows are highlighted
    # the sections are computed from the files (not from the run in memory)
    sections = {s.title: s for s in magnet_sections(touchdown_run)}
    used = sections["Minimum gap"].table["nominal gap used [%]"].iloc[0]
    nominal, smallest = row["nominal_gap_m"], row["min_gap_m"]
    assert used == pytest.approx(100 * (nominal - smallest) / nominal, rel=1e-12)


def test_a_run_without_touchdown_says_so_and_embeds_the_runs_figure(touchdown_run, tmp_path):
    folder = tmp_path / "quiet"
    shutil.copytree(touchdown_run, folder)
    pd.DataFrame(columns=list(EVENT_COLUMNS)).to_csv(folder / "events.csv", index=False)
    png = (REPO / "docs" / "images" / "magnets_linear_accuracy.png").read_bytes()
    (folder / "magnet_gaps.png").write_bytes(png)
    page = _report(folder)
    assert "No touchdown: every run reached its end time." in _text(page)
    assert "data:image/png;base64," in page


def test_a_magnet_run_file_without_a_needed_column_is_named(touchdown_run, tmp_path):
    folder = tmp_path / "broken"
    shutil.copytree(touchdown_run, folder)
    summary = pd.read_csv(folder / "magnet_summary.csv").drop(columns=["min_gap_m"])
    summary.to_csv(folder / "magnet_summary.csv", index=False)
    result = CliRunner().invoke(main, ["report", str(folder)])
    assert result.exit_code != 0
    assert "magnet_summary.csv" in result.output
    assert "min_gap_m" in result.output
    assert "Traceback" not in result.output


def test_the_report_of_an_eds_speed_list_run_has_drag_and_no_coil(tmp_path):
    out = tmp_path / "eds"
    result = CliRunner().invoke(
        main, ["run", str(REPO / "examples" / "eds_car_speed_sweep.toml"), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    summary = pd.read_csv(out / "magnet_summary.csv")
    assert len(summary) == 3  # one row per speed
    text = _text(_report(out))
    assert "No touchdown" in text
    sections = {s.title: s for s in magnet_sections(out)}
    table = sections["Current and voltage"].table
    assert table["largest current [A]"].isna().all()  # EDS: no controlled coil
    assert list(table["mean drag [N]"]) == list(summary["mean_drag_n"])
    for drag in summary["mean_drag_n"]:
        assert f"{drag:.5g}" in text
