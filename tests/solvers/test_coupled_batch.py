"""Batched coupled runs (``CoupledSolver.solve_batch``): cases sharing a structure stepped
together by one compiled call per chunk give the results of running them one by one, with
their own steps, kinks, windows and irregularities; memory without histories does not grow
with the steps, also in a batch; cases of another structure are refused by name."""

from __future__ import annotations

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.measured import MeasuredProfile
from guideway.models.parameter_sets import nmi92_flex_car, nmi92_flex_design
from guideway.models.span_profiles import CamberProfile
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledBatchResponse, CoupledCase, CoupledSolver
from guideway.studies.flexible import span_for
from tests.solvers.test_coupled_accuracy import issue_guideway, sprung_mass

V = 125.0


def _close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-12) -> None:
    """Agreement relative to the largest value of the array."""
    scale = float(np.max(np.abs(a))) or 1.0
    np.testing.assert_allclose(a, b, rtol=0.0, atol=rtol * scale)


def _same_as_one_by_one(solver: CoupledSolver, cases: list[CoupledCase], rtol: float = 1e-12):
    batch = solver.solve_batch(cases)
    assert isinstance(batch, CoupledBatchResponse)
    assert len(batch) == len(cases)
    assert batch.rms["acceleration"].dims[0] == "case"
    for i, case in enumerate(cases):
        one = solver.solve(
            case.vehicle, case.guideway, speed_m_per_s=case.speed_m_per_s,
            run_in_m=case.run_in_m, duration_s=case.duration_s, window_s=case.window_s,
            irregularity=case.irregularity, windows_s=case.windows_s, stop_when=case.stop_when,
        )  # fmt: skip
        for name in one.rms.data_vars:
            _close(one.rms[name].values, batch.rms[name].isel(case=i).values, rtol)
            _close(one.peak[name].values, batch.peak[name].isel(case=i).values, rtol)
        _close(one.max_deflection_m.values, batch.max_deflection_m.isel(case=i).values, rtol)
        _close(one.max_moment_n_m.values, batch.max_moment_n_m.isel(case=i).values, rtol)
        got = batch[i]
        assert got.time_step_s == one.time_step_s
        assert got.duration_s == one.duration_s
        for w_one, w_got in zip(one.windows, got.windows, strict=True):
            for name in w_one.rms.data_vars:
                _close(w_one.rms[name].values, w_got.rms[name].values, rtol)
                _close(w_one.rms_over_samples[name].values, w_got.rms_over_samples[name].values,
                       rtol)  # fmt: skip
        if one.history is not None:
            np.testing.assert_array_equal(one.history.time.values, got.history.time.values)
            for name in one.history.data_vars:
                _close(one.history[name].values, got.history[name].values, rtol)
    return batch


def test_speeds_spans_designs_and_windows_in_one_batch_equal_the_single_runs():
    cars = [nmi92_flex_car(nmi92_flex_design("II", f_u)) for f_u in (2.5, 3.5)]
    spans = [span_for(0.005, 9.4), span_for(0.01)]
    cases = [
        CoupledCase(vehicle=cars[0], guideway=Guideway(beam=ContinuousBeam(span=spans[0],
                    n_modes=6), n_beams=3), speed_m_per_s=V, windows_s=((0.2, 0.4),)),
        CoupledCase(vehicle=cars[1], guideway=Guideway(beam=ContinuousBeam(span=spans[1],
                    n_modes=6), n_beams=3), speed_m_per_s=90.0, window_s=(0.1, 0.5),
                    irregularity=CamberProfile(camber_m=0.004)),
        CoupledCase(vehicle=cars[1], guideway=Guideway(beam=ContinuousBeam(span=spans[0],
                    n_modes=6), n_beams=3, precamber_m=0.002), speed_m_per_s=V,
                    duration_s=0.55, windows_s=((0.3, 0.5),)),
    ]  # fmt: skip
    batch = _same_as_one_by_one(CoupledSolver(), cases)
    # the cases differ: the batch is not one result repeated
    acc = batch.rms["acceleration"].values
    assert np.all(np.abs(acc[1] / acc[0] - 1.0) > 1e-3)
    # and a custom label
    labelled = CoupledSolver().solve_batch(cases[:2], labels=["slow", "fast"])
    assert list(labelled.rms.case.values) == ["slow", "fast"]


def test_two_span_beams_trains_and_histories():
    car = nmi92_flex_car(nmi92_flex_design("IV", 3.5))
    train = Train.of_identical_cars(car, 2, 25.0)
    cases = [
        CoupledCase(vehicle=train, guideway=Guideway(beam=ContinuousBeam(span=span_for(y),
                    n_spans=2, n_modes=8), n_beams=2), speed_m_per_s=v)
        for y, v in ((0.005, V), (0.01, 100.0))
    ]  # fmt: skip
    _same_as_one_by_one(CoupledSolver(store_history=True, time_step_s=4e-4), cases)


def test_point_suspensions_restart_at_their_own_kinks_within_a_batch():
    """Different speeds put the kinks (profile breakpoints, beam ends) at different times
    in each case: each case stops and restarts at its own."""
    ramp = MeasuredProfile(np.array([-50.0, 25 / 3, 12.5, 100.0]), np.array([0, 0, 0.01, 0.01]))
    cases = [
        CoupledCase(vehicle=sprung_mass(4e5), guideway=issue_guideway(n_modes=2),
                    speed_m_per_s=v, duration_s=1.0, irregularity=ramp)
        for v in (25.0, 31.0, 20.0)
    ]  # fmt: skip
    solver = CoupledSolver(time_step_s=4e-4, spectral_radius=0.6)
    _same_as_one_by_one(solver, cases)
    # the numpy steps (the reference implementation) agree to rounding
    ref = CoupledSolver(time_step_s=4e-4, spectral_radius=0.6, engine="numpy").solve_batch(cases)
    got = solver.solve_batch(cases)
    for name in ref.rms.data_vars:
        _close(ref.rms[name].values, got.rms[name].values, 1e-9)
        _close(ref.peak[name].values, got.peak[name].values, 1e-9)


def test_memory_of_a_batch_does_not_grow_with_the_steps_when_only_metrics_are_kept():
    import tracemalloc

    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    guideways = [
        Guideway(beam=ContinuousBeam(span=span_for(y), n_modes=4), n_beams=8)
        for y in (0.005, 0.01, 0.02)
    ]
    solver = CoupledSolver(store_history=False, time_step_s=2e-4)

    def cases(duration: float) -> list[CoupledCase]:
        return [CoupledCase(vehicle=car, guideway=g, speed_m_per_s=V, duration_s=duration)
                for g in guideways]  # fmt: skip

    solver.solve_batch(cases(0.1))  # warm caches
    peaks = []
    for duration in (0.4, 1.6):  # 2,000 and 8,000 steps per case
        tracemalloc.start()
        solver.solve_batch(cases(duration))
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.2 * peaks[0]
    tracemalloc.start()
    CoupledSolver(time_step_s=2e-4).solve_batch(cases(1.6))
    grown = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert grown > 1.5 * peaks[1]  # the check can fail: histories do grow


def test_cases_of_another_structure_and_bad_arguments_are_refused_by_name():
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    single = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=6), n_beams=3)
    other = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=4), n_beams=3)
    solver = CoupledSolver()
    with pytest.raises(GuidewayValueError, match=r"cases\[1\].*modes per beam"):
        solver.solve_batch([CoupledCase(vehicle=car, guideway=single, speed_m_per_s=V),
                            CoupledCase(vehicle=car, guideway=other, speed_m_per_s=V)])  # fmt: skip
    train = Train.of_identical_cars(car, 2, 25.0)
    with pytest.raises(GuidewayValueError, match=r"cases\[1\].*degrees of freedom"):
        solver.solve_batch([CoupledCase(vehicle=car, guideway=single, speed_m_per_s=V),
                            CoupledCase(vehicle=train, guideway=single, speed_m_per_s=V)])  # fmt: skip
    with pytest.raises(GuidewayValueError, match="cases"):
        solver.solve_batch([])
    with pytest.raises(GuidewayValueError, match=r"cases\[0\].*CoupledCase"):
        solver.solve_batch([(car, single, V)])  # type: ignore[list-item]
    with pytest.raises(GuidewayValueError, match="labels"):
        solver.solve_batch([CoupledCase(vehicle=car, guideway=single, speed_m_per_s=V)],
                           labels=["a", "b"])  # fmt: skip
    with pytest.raises(GuidewayValueError, match="speed_m_per_s"):
        solver.solve_batch([CoupledCase(vehicle=car, guideway=single, speed_m_per_s=-1.0)])


def test_each_case_of_a_batch_stops_on_its_own_rule():
    """``stop_when`` per case: a case stops at the end of the window its rule names, the
    others run on; each equals its single run with the same rule."""
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    windows = tuple((k * 0.2, (k + 1) * 0.2) for k in range(1, 5))

    def after(n: int):
        return lambda done: len(done) == n

    cases = [
        CoupledCase(vehicle=car, guideway=Guideway(beam=ContinuousBeam(span=span_for(y),
                    n_modes=6), n_beams=6), speed_m_per_s=V, duration_s=1.1,
                    windows_s=windows, stop_when=rule)
        for y, rule in ((0.01, after(2)), (0.005, None), (0.02, after(1)),
                        (0.01, lambda done: False))
    ]  # fmt: skip
    solver = CoupledSolver(store_history=True)
    batch = _same_as_one_by_one(solver, cases)
    # a stopped run ends on the first sample at or after its window's end
    for response, end in zip(batch.responses, (0.6, 1.1, 0.4, 1.1), strict=True):
        assert end - 1e-12 <= response.duration_s < end + response.time_step_s
        assert response.history.time.values[-1] == response.duration_s
    assert [len(r.windows) for r in batch.responses] == [2, 4, 1, 4]
    # the numpy steps stop at the same places with the same metrics (to rounding)
    ref = CoupledSolver(store_history=True, engine="numpy").solve_batch(cases)
    for got, want in zip(batch.responses, ref.responses, strict=True):
        assert got.duration_s == want.duration_s
        for name in ("acceleration", "gap"):
            _close(want.rms[name].values, got.rms[name].values, 1e-9)
