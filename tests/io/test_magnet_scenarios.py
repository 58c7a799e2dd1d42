"""[magnets] scenarios: the three examples through `guideway run`, and bad input named."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from click.testing import CliRunner

from guideway.cli import main
from guideway.errors import GuidewayValueError, ScenarioError
from guideway.io.magnet_scenario import run_magnets
from guideway.io.scenario import parse_scenario
from guideway.models.magnets import GRAVITY_M_S2
from tests.conftest import REPO

EXAMPLES = REPO / "examples"


def _load(name: str) -> dict[str, Any]:
    return tomllib.loads((EXAMPLES / name).read_text(encoding="utf-8"))


def summary_peak_acc_g(out: Path) -> float:
    return float(pd.read_csv(out / "magnet_summary.csv")["body_acc_peak_g"].iloc[0])


def test_touchdown_example_exits_0_prints_and_writes_the_event(tmp_path):
    out = tmp_path / "td"
    result = CliRunner().invoke(
        main, ["run", str(EXAMPLES / "ems_touchdown.toml"), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "TOUCHDOWN" in result.output
    assert "car1 s1" in result.output
    events = pd.read_csv(out / "events.csv")
    assert list(events.columns) == ["time_s", "position_m", "car", "suspension", "event", "gap_m"]
    assert len(events) == 1
    ev = events.iloc[0]
    assert ev["event"] == "touchdown"
    # the 4 mm step at the first pier (x = 25 m) leaves 6 mm: the gap closes dynamically
    # after the pier (the controller saturates), not at the step itself
    assert 25.5 < ev["position_m"] < 28.0
    assert ev["gap_m"] == pytest.approx(0.0, abs=1e-6)
    assert "gap 0.000 mm" in result.output  # no "-0.000"
    assert summary_peak_acc_g(out) > 0.1
    summary = pd.read_csv(out / "magnet_summary.csv")
    assert bool(summary["touchdown"].iloc[0])
    assert summary["end_time_s"].iloc[0] < 0.4  # stopped, never continued
    assert (out / "magnet_history.csv").exists()


def test_eds_speed_sweep_gap_follows_eq_2_1_with_speed(tmp_path):
    out = tmp_path / "eds"
    result = CliRunner().invoke(
        main, ["run", str(EXAMPLES / "eds_car_speed_sweep.toml"), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "no touchdown" in result.output
    summary = pd.read_csv(out / "magnet_summary.csv")
    assert list(summary["speed_m_per_s"]) == [25.0, 50.0, 100.0]
    h_inf = GRAVITY_M_S2 / (2 * math.pi * 3.5) ** 2
    for v, h0 in zip(summary["speed_m_per_s"], summary["nominal_gap_m"], strict=True):
        assert h0 == pytest.approx(h_inf * v**2 / (v**2 + 10.0**2), rel=1e-9)
    # the drag falls as w/v: F_drag = W w / v at the nominal gap
    assert list(summary["mean_drag_n"]) == sorted(summary["mean_drag_n"], reverse=True)
    assert {"rms_deviation_m", "p_exceed_0.0005_m", "max_deviation_m"} <= set(summary.columns)
    events = pd.read_csv(out / "events.csv")
    assert events.empty
    assert "speed_m_per_s" in events.columns


def test_ems_car_on_flexible_spans_runs_without_touchdown(tmp_path):
    sc = parse_scenario(_load("ems_car_on_spans.toml"))
    res = run_magnets(sc)
    assert not res.touchdown
    run = res.runs[125.0]
    assert run.result.attrs["flexible_guideway"] == 1
    # flexible-guideway magnet runs go through the coupled solver's nonlinear step
    assert run.result.attrs["solver"] == "coupled"
    # the beams deflect under the magnets (about y* = 5 mm for the car's weight)
    assert 0.003 < float(run.result["deflection_m"].max()) < 0.01
    assert len(res.summary) == 2  # two magnets


BAD = [
    (("magnets", "type"), "emx", "magnets.type", "ems"),
    (("magnets", "voltage_limit_v"), 40.0, "magnets.voltage_limit_v", "50.0"),
    (("magnets", "nominal_gap_m"), -0.01, "magnets.nominal_gap_m", "(0, 1]"),
    (("magnets", "nominal_gap_m"), 0.0, "magnets.nominal_gap_m", "(0, 1]"),
    (("magnets", "characteristic_speed_m_per_s"), 10.0, "magnets.characteristic_speed_m_per_s",
     "not a key of type = 'ems'"),
    (("magnets", "current_bandwidth_hz"), 3.0, "magnets.current_bandwidth_hz", "eigenvalues"),
    (("magnets", "integral_gain_a_per_m_s"), -2e4, "magnets.integral_gain_a_per_m_s",
     "eigenvalues"),
    (("magnets", "duration_s"), None, "magnets.duration_s", "required on a rigid guideway"),
    (("magnets", "resistance_ohm"), None, "magnets.resistance_ohm", "required for type = 'ems'"),
    (("magnets", "speeds_m_per_s"), [50.0], "magnets.speeds_m_per_s", "operation.speed_m_per_s"),
    (("limits", "max_time_steps"), 100, "limits.max_time_steps", "too large"),
    (("roughness",), {"coefficient_m": 6.1e-8}, "roughness", "not used by the magnet runs"),
    (("vehicle", "pad_length_m"), 3.0, "vehicle.pad_length_m", "point magnets"),
]  # fmt: skip


@pytest.mark.parametrize(("path", "value", "key", "fragment"), BAD)
def test_bad_magnet_input_is_named(path, value, key, fragment):
    data = copy.deepcopy(_load("ems_touchdown.toml"))
    data.setdefault("limits", {})
    node = data
    for part in path[:-1]:
        node = node[part]
    if value is None:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    with pytest.raises(GuidewayValueError) as info:
        parse_scenario(data)
    assert info.value.field == key, str(info.value)
    assert fragment in str(info.value)
    assert len(str(info.value).splitlines()) <= 5


def test_eds_speed_that_does_not_lift_off_or_is_unstable_is_named():
    data = copy.deepcopy(_load("eds_car_speed_sweep.toml"))
    data["magnets"]["touchdown_clearance_m"] = 0.018  # h_0(25 m/s) = 17.5 mm
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert info.value.field == "magnets.speeds_m_per_s[0]"
    assert "does not lift off" in str(info.value)
    data = copy.deepcopy(_load("eds_car_speed_sweep.toml"))
    data["magnets"]["field_wavelength_m"] = 0.5  # the lag's negative damping, no damper
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert "negative" in str(info.value)
    assert "added_damping" in str(info.value)
    data = copy.deepcopy(_load("eds_car_speed_sweep.toml"))
    data["suspension"]["model"] = "IV"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert info.value.field == "suspension.model"
    assert "'II' or 'III'" in str(info.value)
    data = copy.deepcopy(_load("eds_car_speed_sweep.toml"))
    data["magnets"]["nominal_gap_m"] = 0.01
    with pytest.raises(ScenarioError, match="not a key of type = 'eds'"):
        parse_scenario(data)


def test_tolerance_on_a_magnet_scenario_is_refused_not_solved_linearly(tmp_path):
    result = CliRunner().invoke(
        main, ["tolerance", str(EXAMPLES / "ems_touchdown.toml"), "--out", str(tmp_path / "t")]
    )
    assert result.exit_code == 2, result.output
    assert "magnets" in result.output
