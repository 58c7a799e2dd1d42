"""The compiled coupled steps (``CoupledSolver(engine="compiled")``, the default) against the
numpy steps they replace: the same generalised-alpha method, so the same results to rounding,
on single spans and two-span continuous beams, with trains, dashpots to the guideway
(Model IV), irregularities, precamber, point suspensions crossing profile kinks and the
uncoupled (prescribed-load) case; and the extra metric windows of a run."""

from __future__ import annotations

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.measured import MeasuredProfile
from guideway.models.parameter_sets import nmi92_flex_car, nmi92_flex_design
from guideway.models.span_profiles import CamberProfile
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledSolver
from guideway.studies.flexible import _window_rms, span_for
from tests.solvers.test_coupled_accuracy import issue_guideway, sprung_mass

V = 125.0


def _close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-9) -> None:
    """Agreement relative to the largest value of the array (rounding, not accuracy)."""
    scale = float(np.max(np.abs(a))) or 1.0
    np.testing.assert_allclose(a, b, rtol=0.0, atol=rtol * scale)


def _both(vehicle, guideway, solver_kwargs=None, **solve_kwargs):
    runs = [
        CoupledSolver(engine=engine, **(solver_kwargs or {})).solve(
            vehicle, guideway, **solve_kwargs
        )
        for engine in ("numpy", "compiled")
    ]
    ref, got = runs
    for name in ref.rms.data_vars:
        _close(ref.rms[name].values, got.rms[name].values)
        _close(ref.peak[name].values, got.peak[name].values)
    _close(ref.max_deflection_m.values, got.max_deflection_m.values)
    _close(ref.max_moment_n_m.values, got.max_moment_n_m.values)
    if ref.history is not None:
        np.testing.assert_array_equal(ref.history.time.values, got.history.time.values)
        for name in ref.history.data_vars:
            _close(ref.history[name].values, got.history[name].values)
    return ref, got


def test_single_spans_and_a_train_on_a_cambered_chain():
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.005, 9.4), n_modes=6), n_beams=4)
    _both(car, guideway, {"time_step_s": 4e-4}, speed_m_per_s=V)
    train = Train.of_identical_cars(car, 2, 25.0)
    _both(train, guideway, {"time_step_s": 4e-4}, speed_m_per_s=V,
          irregularity=CamberProfile(camber_m=0.004))  # fmt: skip


def test_two_span_beams_with_dashpots_to_the_guideway_and_output_points():
    """Model IV (B_u between the magnet and the guideway) on two-span continuous beams (modes
    from the finite-element shapes), three cars; the tip of a pad entering a beam has a pad
    slope while its (exact) pad average is still near zero: both steppers treat it alike."""
    train = Train.of_identical_cars(nmi92_flex_car(nmi92_flex_design("IV", 3.5)), 3, 25.0)
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_spans=2, n_modes=12), n_beams=3)
    _both(train, guideway, {"time_step_s": 2e-4, "points_m": (3.0,)}, speed_m_per_s=V,
          irregularity=CamberProfile(camber_m=0.003), window_s=(0.3, 0.9))  # fmt: skip


def test_uncoupled_runs_and_precamber():
    car = nmi92_flex_car(nmi92_flex_design("II", 1.75))
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=6), n_beams=3,
                        precamber_m=0.002)  # fmt: skip
    _both(car, guideway, {"time_step_s": 3e-4, "coupling": False}, speed_m_per_s=90.0)
    _both(car, guideway, {"time_step_s": 3e-4}, speed_m_per_s=90.0, run_in_m=40.0,
          duration_s=1.0)  # fmt: skip


def test_point_suspensions_across_profile_kinks_and_beam_ends():
    """Point pads restart from the one-sided limits at every kink; the compiled steps stop
    there too (spectral radius 0.6: other method coefficients)."""
    ramp = MeasuredProfile(np.array([-50.0, 25 / 3, 12.5, 100.0]), np.array([0, 0, 0.01, 0.01]))
    _both(sprung_mass(4e5), issue_guideway(n_modes=2), {"time_step_s": 4e-4,
          "spectral_radius": 0.6}, speed_m_per_s=25.0, duration_s=1.0,
          irregularity=ramp)  # fmt: skip


def test_metric_windows_equal_those_of_the_histories():
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=6), n_beams=4)
    windows = [(0.31, 0.52), (0.52, 0.73)]
    res = CoupledSolver(time_step_s=3e-4).solve(car, guideway, speed_m_per_s=V, windows_s=windows)
    assert len(res.windows) == 2
    hist = res.history
    for window, got in zip(windows, res.windows, strict=True):
        want = _window_rms(hist, *window)
        _close(want["acceleration"], got.rms_over_samples.acceleration.values, 1e-12)
        _close(want["gap"], got.rms_over_samples.gap.values, 1e-12)
        t = hist.time.values
        inside = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
        _close(hist.deflection.values[inside].max(axis=0), got.max_deflection_m.values, 0.0)
        peak = np.abs(hist.acceleration.values[inside]).max(axis=0)
        _close(peak, got.peak.acceleration.values, 0.0)
        assert got.window_s == window
    # a window covering the whole run is the run's own
    whole = CoupledSolver(time_step_s=3e-4, store_history=False).solve(
        car, guideway, speed_m_per_s=V, windows_s=[(0.0, res.duration_s)]
    )
    _close(whole.windows[0].rms.acceleration.values, res.rms.acceleration.values, 1e-12)


def test_bad_engine_and_windows_are_refused():
    with pytest.raises(GuidewayValueError, match="engine"):
        CoupledSolver(engine="fortran")
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=2), n_beams=1)
    solver = CoupledSolver(time_step_s=1e-3, store_history=False)
    with pytest.raises(GuidewayValueError, match=r"windows_s\[1\]"):
        solver.solve(car, guideway, speed_m_per_s=V, windows_s=[(0.0, 0.1), (0.2, 99.0)])
    with pytest.raises(GuidewayValueError, match=r"windows_s\[0\]"):
        solver.solve(car, guideway, speed_m_per_s=V, windows_s=[0.3])
