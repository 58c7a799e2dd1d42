"""The flexible-guideway study functions (fast subsets; the full study runs in
``guideway reference``)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from guideway.cli import main
from guideway.errors import GuidewayValueError, SolverError
from guideway.studies.flexible import (
    SECTION_5_3_COLUMNS,
    pressure_figure,
    run_train,
    section_5_3,
    span_design,
)


def test_pressure_figure_columns_and_quasi_static_values():
    df = pressure_figure(
        "single", lp_over_ls=(1.0, 3.0), crossing_frequency_ratios=(0.2, 1.8), workers=1
    )
    assert list(df.columns) == [
        "lp_over_ls",
        "crossing_frequency_ratio",
        "max_midspan_deflection_over_ystar",
    ]
    low = df[df.crossing_frequency_ratio == 0.2]["max_midspan_deflection_over_ystar"]
    np.testing.assert_allclose(low, 0.64, rtol=0.03)
    with pytest.raises(ValueError, match="span_type"):
        pressure_figure("triple")


def test_run_train_reproduces_the_published_six_suspension_case():
    run = run_train("II", 3.5, "single", 1, 0.005, 9.4)
    assert run.max_midspan_deflection_over_ystar == pytest.approx(0.67, rel=0.03)
    assert run.acc_rms_g_center == pytest.approx(0.007, rel=0.03)
    assert run.acc_rms_g_front == pytest.approx(0.030, rel=0.03)
    assert run.acc_rms_g_rear == pytest.approx(0.031, rel=0.03)


def test_section_5_3_rows_have_the_output_columns():
    df = section_5_3(
        cases=[("IV", 3.5, "double", 1, 0.01, 6.7), ("II", 1.75, "single", 3, 0.005, 9.4)],
        workers=2,
    )
    assert list(df.columns) == SECTION_5_3_COLUMNS
    assert len(df) == 2
    assert df["crossing_frequency_ratio"].iloc[0] == pytest.approx(125 / 25 / 6.7)
    assert np.all(df[["acc_rms_g_center", "acc_rms_g_front", "acc_rms_g_rear"]].to_numpy() > 0)


def test_span_design_search_logic_on_a_known_curve():
    """With a worst RMS of 0.04 g x (y*/1 cm)^1.5 the limits are crossed at known y*."""

    def worst(args):
        y = args[3]
        return 0.04 * (y / 0.01) ** 1.5, 0.2 * y

    df = span_design("II", 3.5, "single", (0.04, 0.06, 0.2), worst=worst)
    expected = [1.0, (1.5) ** (2 / 3), math.nan]  # 0.2 g is not reached by 2.5 cm
    np.testing.assert_allclose(df["y_star_cm"].to_numpy()[:2], expected[:2], rtol=1e-4)
    assert math.isnan(df["y_star_cm"].iloc[2])
    np.testing.assert_allclose(df["gap_rms_over_ystar"].to_numpy()[:2], 0.2, rtol=1e-6)


@pytest.mark.parametrize(
    "curve",
    [
        lambda y: 0.01 * (math.exp(y / 0.008) - 0.6),  # convex, not a power law
        lambda y: 0.11 * math.tanh(y / 0.012) + 0.5 * y,  # concave, then nearly straight
    ],
)
def test_span_design_meets_its_tolerance_with_few_runs(curve):
    """Issue 13 item 2: the y* of each limit within the stated tolerance of the exact
    crossing (found here by bisection to 1e-12), the three limits sharing runs: fewer than
    the grid-and-bisection search's 8 + 3 x 3."""
    from scipy.optimize import brentq

    from guideway.studies.flexible import SPAN_DESIGN_TOLERANCE

    calls = []

    def worst(args):
        calls.append(args[3])
        return curve(args[3]), 0.2 * args[3]

    limits = (0.04, 0.06, 0.08)
    df = span_design("II", 3.5, "single", limits, worst=worst)
    exact = [brentq(lambda y, a=a: curve(y) - a, 1e-5, 0.025, xtol=1e-14) for a in limits]
    # the RMS is within the tolerance at y*: y* within it over the curve's log-log slope
    np.testing.assert_allclose(df["y_star_cm"] / 100, exact, rtol=SPAN_DESIGN_TOLERANCE)
    assert len(calls) == len(set(calls)) == df.attrs["runs"]
    assert df.attrs["runs"] <= 10, calls


def test_reference_writes_fig_5_1(tmp_path):
    out = tmp_path / "ref5"
    result = CliRunner().invoke(main, ["reference", "--out", str(out), "--only", "5.1", "-q"])
    assert result.exit_code == 0, result.output
    df = pd.read_csv(out / "fig_5_1.csv")
    assert list(df.columns) == [
        "lp_over_ls",
        "crossing_frequency_ratio",
        "max_midspan_deflection_over_ystar",
    ]
    assert sorted(df["lp_over_ls"].unique()) == [0.25, 0.5, 1.0, 1.5, 2.0, 3.0]
    vc = np.sort(df["crossing_frequency_ratio"].unique())
    assert vc[0] == pytest.approx(0.1)
    assert vc[-1] == pytest.approx(2.0)
    assert np.max(np.diff(vc)) <= 0.05 + 1e-9
    assert (out / "fig_5_1.png").exists()


def test_train_speed_sweep_columns_and_trend():
    from guideway.studies.flexible import train_speed_sweep

    df = train_speed_sweep("II", 3.5, "single", 1, 0.01, [60.0, 125.0], workers=2)
    assert list(df.columns[:2]) == ["speed_m_per_s", "crossing_frequency_ratio"]
    assert df["crossing_frequency_ratio"].iloc[1] == pytest.approx(
        2 * df["crossing_frequency_ratio"].iloc[0] * 125 / 120
    )
    assert df["acc_rms_g_front"].iloc[1] > df["acc_rms_g_front"].iloc[0]


def test_a_sampled_random_profile_on_flexible_spans():
    from guideway.models.profiles import RandomRoughness

    rough = RandomRoughness(roughness_coefficient=6.1e-8)
    profile = rough.sample(
        600.0, spacing_m=0.1, wavelength_band_m=(1.0, 100.0), seed=3, start_m=-100.0
    )
    smooth = run_train("II", 3.5, "single", 1, 0.005, 9.4)
    rough_run = run_train("II", 3.5, "single", 1, 0.005, 9.4, irregularity=profile)
    assert rough_run.acc_rms_g_front > smooth.acc_rms_g_front


def test_two_span_chains_take_rms_over_the_repeating_unit_and_are_settled():
    """Issue 9 item 6: a chain of two-span beams repeats every two spans. Over one span the
    RMS depends on which span of the unit the window covers; over the two-span period it
    does not, and the run is settled (the period before gives the same RMS)."""
    from guideway.models.beams import ContinuousBeam, Guideway
    from guideway.models.parameter_sets import nmi92_flex_car, nmi92_flex_design
    from guideway.solvers.coupled import CoupledSolver
    from guideway.studies.flexible import SETTLING_TOLERANCE, _window_rms, span_for

    run = run_train("II", 3.5, "double", 1, 0.01, 6.7)
    assert run.settled
    assert run.settling_change <= SETTLING_TOLERANCE
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    n_beams = int(run.settled_spans) // 2 + 4
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01, 6.7), n_spans=2, n_modes=12),
                        n_beams=n_beams)  # fmt: skip
    t0 = (run.settled_spans * 25.0 + 25.0) / 125.0
    span_s = 25.0 / 125.0
    hist = (
        CoupledSolver()
        .solve(car, guideway, speed_m_per_s=125.0, duration_s=t0 + 4 * span_s)
        .history
    )
    one_a = _window_rms(hist, t0, t0 + span_s)["acceleration"]
    one_b = _window_rms(hist, t0 + span_s, t0 + 2 * span_s)["acceleration"]
    two_a = _window_rms(hist, t0, t0 + 2 * span_s)["acceleration"]
    two_b = _window_rms(hist, t0 + span_s, t0 + 3 * span_s)["acceleration"]
    assert np.max(np.abs(one_a / one_b - 1)) > 0.03  # one span: depends on the span
    np.testing.assert_allclose(two_a, two_b, rtol=0.01)  # the period: does not


def test_section_5_3_maximum_is_the_steady_state_one():
    """Issue 9 item 7: the reported maximum midspan deflection is the steady-state one (over
    the settled periods); the whole-run maximum (entry transient) is kept beside it."""
    run = run_train("II", 3.5, "single", 1, 0.025, 4.2)
    assert run.max_midspan_deflection_over_ystar <= run.max_midspan_deflection_run_over_ystar
    assert run.max_midspan_deflection_run_over_ystar > 1.02 * run.max_midspan_deflection_over_ystar


def test_train_runs_settle_by_convergence_over_successive_periods():
    """Issue 13 item 2: the run goes on period by period until the reported RMS values
    change by less than the tolerance over SETTLING_CHECKS periods; the reported period is
    then within that tolerance of the steady state (here: of the period 20 spans later,
    measured 1.3e-3 at most)."""
    from guideway.studies.flexible import SETTLING_TOLERANCE

    case = ("II", 1.75, "single", 1, 0.005, 9.4)  # a slowly settling case (25 spans)
    run = run_train(*case)
    assert run.settled
    assert run.settling_change <= SETTLING_TOLERANCE
    later = run_train(*case, settling_spans=int(run.settled_spans) + 20)
    for name in ("acc_rms_g_center", "acc_rms_g_front", "acc_rms_g_rear", "gap_rms_m"):
        assert getattr(run, name) == pytest.approx(getattr(later, name), rel=SETTLING_TOLERANCE)
    # a shorter chain is not enough: refused with the numbers, or flagged on request
    with pytest.raises(SolverError, match=r"not settled within max_settling_spans=8"):
        run_train(*case, max_settling_spans=8)
    flagged = run_train(*case, max_settling_spans=8, on_unsettled="flag")
    assert not flagged.settled
    assert flagged.settling_change > SETTLING_TOLERANCE
    assert flagged.settled_spans == 8
    with pytest.raises(GuidewayValueError, match="on_unsettled"):
        run_train(*case, on_unsettled="ignore")


def test_run_trains_steps_cases_together_with_the_results_of_run_train():
    """Issue 13: cases sharing a structure in one batch (each its own step and settling
    stop) give the results of run_train one by one."""
    from guideway.studies.flexible import run_trains

    cases = [("II", 3.5, "single", 1, 0.005, 9.4), ("II", 3.5, "single", 1, 0.015, 5.4),
             ("IV", 3.5, "single", 1, 0.01, 6.7)]  # fmt: skip
    batch = run_trains(cases)
    for case, got in zip(cases, batch, strict=True):
        want = run_train(*case)
        assert got.settled_spans == want.settled_spans
        for name in ("acc_rms_g_center", "acc_rms_g_front", "acc_rms_g_rear", "gap_rms_m",
                     "max_midspan_deflection_over_ystar"):  # fmt: skip
            assert getattr(got, name) == pytest.approx(getattr(want, name), rel=1e-9)
