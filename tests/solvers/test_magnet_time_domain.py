"""Nonlinear EMS runs (guideway.solvers.magnet_time_domain) against their linearisation."""

from __future__ import annotations

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.models.magnets import EmsMagnet, EmsSuspension
from guideway.models.parameter_sets import nmi92_flex_design
from guideway.models.span_profiles import HarmonicProfile, StepProfile
from guideway.solvers.magnet_time_domain import (
    EVENT_COLUMNS,
    MagnetCar,
    simulate_ems_car,
)
from guideway.studies.magnets import amplitude_of_linear_error

DESIGN = nmi92_flex_design("IV", 3.5)
M_S = 53_840.0 * 0.75
MAGNET = EmsMagnet(force_constant_n_m2_per_a2=0.0211, resistance_ohm=1.0)
SPEED = 125.0


def ems(sprung: float = M_S) -> EmsSuspension:
    return EmsSuspension.from_design(
        DESIGN, sprung_mass_kg=sprung, magnet=MAGNET, nominal_gap_m=0.01, voltage_limit_v=400.0
    )


def relative_difference(amplitude_m: float, duration_s: float = 3.0) -> float:
    """RMS difference of the body acceleration, nonlinear vs linearised, over the second
    half of a run over a 25 m harmonic (5 Hz at 125 m/s), relative to the linear RMS."""
    p = HarmonicProfile(wavelength_m=25.0, amplitude_m=amplitude_m)
    runs = [
        simulate_ems_car([ems()], p, speed_m_per_s=SPEED, duration_s=duration_s, model=m)
        for m in ("nonlinear", "linearised")
    ]
    assert not any(r.touchdown for r in runs)
    a = [
        r.result["body_acceleration_m_s2"].sel(time=slice(duration_s / 2, None)).values[:, 0]
        for r in runs
    ]
    return float(np.sqrt(np.mean((a[0] - a[1]) ** 2) / np.mean(a[1] ** 2)))


def test_small_amplitude_nonlinear_equals_linearised_within_1_percent() -> None:
    assert relative_difference(1e-4) < 0.01


def test_small_amplitude_steady_state_matches_the_linearisation_transfer() -> None:
    s = ems()
    a, f = 1e-4, SPEED / 25.0
    run = simulate_ems_car(
        [s], HarmonicProfile(wavelength_m=25.0, amplitude_m=a), speed_m_per_s=SPEED, duration_s=6.0
    )
    peak = float(abs(run.result["body_acceleration_m_s2"].sel(time=slice(4.0, None))).max())
    expected = abs(s.linearise().body_transfer(f)[0]) * (2 * np.pi * f) ** 2 * a
    assert peak == pytest.approx(expected, rel=0.01)


def test_amplitude_where_the_linear_model_is_off_by_10_percent() -> None:
    # the worked example: the study's Model IV car on an EMS magnet, 10 mm nominal gap;
    # doubling from 1 mm, then geometric bisection to a bracket within 10 %
    search = amplitude_of_linear_error(
        [MagnetCar(suspensions=(ems(),))], threshold=0.10, rel_tol=0.10, duration_s=2.0
    )
    ev = search.evaluations
    assert search.above_m / search.below_m <= 1.10
    # the bracket is made of evaluations: at or under 10 % below, over it above
    at = dict(zip(ev["amplitude_m"], ev["difference"], strict=True))
    assert at[search.below_m] <= 0.10 < at[search.above_m]
    # every amplitude tried below the bracket is within 10 %, every one above it is not
    assert np.all(ev[ev["amplitude_m"] <= search.below_m]["difference"] <= 0.10)
    assert np.all(ev[ev["amplitude_m"] >= search.above_m]["difference"] > 0.10)
    # small amplitudes: the difference grows linearly (the quadratic force law's first
    # correction), ~1.5 % per mm; it is not monotonic near the voltage limit
    assert at[2e-3] / at[1e-3] == pytest.approx(2.0, rel=0.05)
    print(f"10 % exceeded between {search.below_m * 1e3:.3g} and {search.above_m * 1e3:.3g} mm")
    # the voltage limit (400 V) is reached between 4 and 8 mm: the bracket lies there
    assert 4e-3 < search.below_m < search.above_m < 8e-3


def test_step_touches_down_and_the_run_stops_with_the_event() -> None:
    # a 2 mm pier step: the 400 V limit cannot slew the 4.2 H coil's current fast enough
    run = simulate_ems_car(
        [ems()], StepProfile(step_height_m=0.002), speed_m_per_s=SPEED, duration_s=1.0
    )
    assert run.touchdown
    assert list(run.events.columns) == list(EVENT_COLUMNS)
    assert len(run.events) == 1
    ev = run.events.iloc[0]
    assert ev["event"] == "touchdown"
    assert ev["suspension"] == "s1"
    assert ev["car"] == "car1"
    assert abs(ev["gap_m"]) < 1e-6  # at the clearance (0)
    assert ev["position_m"] == pytest.approx(SPEED * ev["time_s"])
    assert ev["position_m"] > 25.0  # after the first pier's step
    assert run.result.attrs["touchdown"] == 1
    assert run.result.attrs["end_time_s"] == pytest.approx(ev["time_s"])
    assert float(run.result["gap_m"].min()) == pytest.approx(0.0, abs=1e-6)
    assert run.result.attrs["end_time_s"] < 1.0  # stopped, not continued


def test_large_step_past_the_gap_touches_down_at_the_pier() -> None:
    # a 30 mm step puts the rail 20 mm past the magnet at the pier (x = 25 m)
    run = simulate_ems_car(
        [ems()], StepProfile(step_height_m=0.03), speed_m_per_s=SPEED, duration_s=1.0
    )
    assert run.touchdown
    ev = run.events.iloc[0]
    assert ev["event"] == "touchdown"
    assert 25.0 - 1e-6 <= ev["position_m"] < 25.5


def test_small_step_does_not_touch_down_and_reports_gap_statistics() -> None:
    run = simulate_ems_car(
        [ems()], StepProfile(step_height_m=0.0005), speed_m_per_s=SPEED, duration_s=0.5
    )
    assert not run.touchdown
    assert run.events.empty
    mg = run.minimum_gap()
    assert 0.0 < mg["min_gap_m"].iloc[0] < 0.01
    ex = run.gap_exceedance([1e-4, 0.05])
    assert ex["p_exceed_0.05_m"].iloc[0] == 0.0
    assert 0.0 < ex["p_exceed_0.0001_m"].iloc[0] <= 1.0
    assert set(run.result.data_vars) >= {
        "gap_m",
        "current_a",
        "voltage_demand_v",
        "body_acceleration_m_s2",
    }
    assert run.result["current_a"].attrs["units"] == "A"


def test_pitch_heave_two_suspensions_small_amplitude_matches_linearised() -> None:
    half = [ems(M_S / 2), ems(M_S / 2)]
    p = HarmonicProfile(wavelength_m=25.0, amplitude_m=1e-4)
    kw = dict(
        speed_m_per_s=SPEED,
        duration_s=3.0,
        positions_m=(10.0, -10.0),
        pitch_inertia_kg_m2=36.0 * M_S,
    )
    runs = [simulate_ems_car(half, p, model=m, **kw) for m in ("nonlinear", "linearised")]  # type: ignore[arg-type]
    g = [r.result["gap_m"].sel(time=slice(1.5, None)).values - 0.01 for r in runs]
    assert np.sqrt(np.mean((g[0] - g[1]) ** 2) / np.mean(g[1] ** 2)) < 0.01
    assert list(runs[0].result["suspension"].values) == ["s1", "s2"]


def test_bad_inputs_are_named() -> None:
    p = HarmonicProfile(wavelength_m=25.0, amplitude_m=1e-4)
    with pytest.raises(GuidewayValueError, match="model"):
        simulate_ems_car([ems()], p, speed_m_per_s=SPEED, duration_s=1.0, model="linear")
    with pytest.raises(GuidewayValueError, match="positions_m"):
        simulate_ems_car(
            [ems(), ems()],
            p,
            speed_m_per_s=SPEED,
            duration_s=1.0,
            positions_m=(10.0, 0.0),
            pitch_inertia_kg_m2=1e6,
        )
