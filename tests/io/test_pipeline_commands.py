"""``guideway tolerance`` and ``guideway report`` go through the scenario pipeline (issue 12):
the tolerance command's response at the amplitude it finds is the pipeline's solve of that
scenario, and the sweep report renders the pipeline's metrics."""

from __future__ import annotations

import copy
import html
import re
import tomllib

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from guideway.cli import main
from guideway.io.pipeline import is_headline_metric, single_profile_scenario, solve_scenario
from guideway.io.runner import run_tolerance
from guideway.io.scenario import parse_scenario
from guideway.io.sweep_cases import load_sweep
from tests.conftest import REPO

AMPLITUDE_KEYS = ("step_height_m", "slope", "camber_m")


def _six_suspension() -> dict:
    return tomllib.loads(
        (REPO / "examples" / "six_suspension_span_joints.toml").read_text(encoding="utf-8")
    )


def _toml(data: dict) -> str:
    """A small TOML writer for the scenario dictionaries of these tests."""

    def value(v: object) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in data.items() if not isinstance(v, dict | list)]
    for key, v in data.items():
        if isinstance(v, dict):
            lines += [f"[{key}]", *(f"{k} = {value(x)}" for k, x in v.items())]
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for entry in v:
                lines += [f"[[{key}]]", *(f"{k} = {value(x)}" for k, x in entry.items())]
    return "\n".join(lines) + "\n"


def _tolerance_cases() -> list:
    base = _six_suspension()
    base["outputs"] = {"plots": False}
    gap = copy.deepcopy(base)
    gap["tolerance"]["gap_limit_m"] = 0.0004  # tighter than the ride limit for both profiles
    points = copy.deepcopy(base)
    points["vehicle"]["length_m"] = 30.0
    points["outputs"]["points_m"] = [14.0]  # ahead of the front suspension (10.625 m)
    train = copy.deepcopy(base)
    train["train"] = {"cars": 2}
    train["profile"][0] = {"type": "ramp", "span_length_m": 25.0, "slope": -0.0004}
    train["operation"]["direction"] = "reverse"
    return [
        pytest.param(base, "acceleration", id="ride-limit"),
        pytest.param(gap, "gap", id="gap-limit"),
        pytest.param(points, "acceleration", id="points_m"),
        pytest.param(train, "acceleration", id="train-ramp-reverse"),
    ]


@pytest.mark.parametrize(("data", "governs"), _tolerance_cases())
def test_tolerance_response_at_the_found_amplitude_is_the_pipeline_solve(tmp_path, data, governs):
    """For each profile: the scenario with only that profile, at the amplitude
    ``guideway tolerance`` reports, solved by :func:`solve_scenario` (the solve of
    ``guideway run``), has exactly the reported RMS acceleration and gap, and the governing
    one is at its limit."""
    path = tmp_path / "case.toml"
    path.write_text(_toml(data), encoding="utf-8")
    result = CliRunner().invoke(main, ["tolerance", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(tmp_path / "o" / "tolerance.csv")
    assert len(table) == len(data["profile"])
    for i, row in table.iterrows():
        assert row["governing_constraint"] == governs
        at_limit = copy.deepcopy(data)
        at_limit.pop("roughness")
        entry = at_limit["profile"][i]
        key = next(k for k in AMPLITUDE_KEYS if k in entry)
        assert row["amplitude_field"] == key
        sign = 1.0 if entry[key] > 0 else -1.0
        entry[key] = sign * row["amplitude"]
        at_limit["profile"] = [entry]
        metrics = solve_scenario(parse_scenario(at_limit)).metrics()
        acc, gap = metrics["periodic.acc_rms_g.max"], metrics["periodic.gap_rms_m.max"]
        assert acc == pytest.approx(row["acc_rms_g"], rel=1e-9)
        assert gap == pytest.approx(row["gap_rms_m"], rel=1e-9)
        if governs == "acceleration":
            assert acc == pytest.approx(data["tolerance"]["acc_limit_g"], rel=1e-9)
        else:
            assert gap == pytest.approx(data["tolerance"]["gap_limit_m"], rel=1e-9)
            assert acc < data["tolerance"]["acc_limit_g"]


def test_tolerance_honours_output_points(tmp_path):
    """An output point ahead of the front suspension is where the ride limit governs, as in
    ``guideway run``: a smaller tolerable amplitude than without the point."""
    data = _six_suspension()
    data["outputs"] = {"plots": False}
    data["vehicle"]["length_m"] = 30.0
    without, _ = run_tolerance(parse_scenario(copy.deepcopy(data)), tmp_path / "a")
    data["outputs"]["points_m"] = [14.0]
    sc = parse_scenario(data)
    with_point, _ = run_tolerance(sc, tmp_path / "b")
    assert list(with_point["governing_location"]) == ["x+14m", "x+14m"]
    assert (with_point["amplitude"] < 0.95 * without["amplitude"]).all()
    run = solve_scenario(sc).rms()["rms_periodic"]["acceleration"]  # both profiles, as run
    assert str(run["point_location"].values[int(np.argmax(run.values))]) == "x+14m"


def test_single_profile_scenario_keeps_one_periodic_profile_and_no_roughness():
    sc = parse_scenario(_six_suspension())
    one = single_profile_scenario(sc, 1)
    assert [p.type for p in one.profile] == ["camber"]
    assert one.roughness is None
    result = solve_scenario(one)
    assert result.random is None
    assert result.periodic is not None
    assert type(result.periodic.profile).__name__ == "CamberProfile"
    with pytest.raises(Exception, match=r"profile.*2 span-periodic"):
        single_profile_scenario(sc, 2)


def _report_cells(text: str) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the report's results table (the last table of the page)."""
    table = text[text.rindex("<table>") :]
    header = [html.unescape(h) for h in re.findall(r"<th>(.*?)</th>", table)]
    rows = [
        [html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row)]
        for row in re.findall(r"<tr[^>]*>(.*?)</tr>", table.split("<tbody>")[1])
    ]
    return header, rows


def test_sweep_report_renders_the_pipeline_metrics(tmp_path):
    """``guideway report`` on a sweep store: the results table has one column per key of
    :meth:`ScenarioResult.metrics` and each cell is that metric of the case's own
    :func:`solve_scenario`; one figure per headline metric."""
    text = (REPO / "examples" / "six_suspension_span_joints.toml").read_text(encoding="utf-8")
    text = text.replace("plots = true", "plots = false")
    text += '\n[sweep]\n[[sweep.axis]]\npath = "suspension.zeta_s"\nvalues = [0.2, 0.4]\n'
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(text, encoding="utf-8")
    store = tmp_path / "s.sqlite"
    runner = CliRunner()
    result = runner.invoke(main, ["sweep", str(sweep), "--store", str(store), "--serial", "-q"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(main, ["report", str(store), "--out", str(tmp_path / "r.html")])
    assert result.exit_code == 0, result.output
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    header, rows = _report_cells(page)
    base, spec, _ = load_sweep(sweep)
    cases = spec.cases(base)
    assert len(rows) == spec.n_cases == 2
    expected = [solve_scenario(parse_scenario(c.resolved)).metrics() for c in cases]
    keys = list(expected[0])
    assert {"random.acc_rms_g.max", "periodic.acc_rms_g.max"} <= set(keys)
    assert {h for h in header if h.startswith(("random.", "periodic."))} == set(keys)
    by_case = {int(r[header.index("case")]): r for r in rows}
    for case, metrics in zip(cases, expected, strict=True):
        cells = by_case[case.index]
        for key, value in metrics.items():
            assert cells[header.index(key)] == f"{value:.5g}", key
    assert page.count("<img ") == sum(is_headline_metric(k) for k in keys) == 4
