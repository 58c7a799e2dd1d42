"""A coupled run that stops when its windows say so (``CoupledSolver.solve(stop_when=...)``,
issue 13 item 2: a train run period by period until its RMS has settled)."""

from __future__ import annotations

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.parameter_sets import nmi92_flex_car, nmi92_flex_design
from guideway.solvers.coupled import CoupledSolver
from guideway.studies.flexible import span_for

V = 125.0
DT = 25.0 / V / 500  # 500 steps per span: windows of one span end on samples


def _run(engine: str = "compiled", **kwargs):
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=6), n_beams=8)
    windows = [(k * 0.2, (k + 1) * 0.2) for k in range(1, 7)]
    solver = CoupledSolver(time_step_s=DT, store_history=True, engine=engine)
    return solver.solve(car, guideway, speed_m_per_s=V, windows_s=windows,
                        duration_s=1.6, **kwargs)  # fmt: skip


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
def test_a_run_stopped_at_a_window_end_equals_the_same_part_of_the_whole_run(engine):
    seen = []

    def stop(windows):
        seen.append(len(windows))
        return len(windows) == 3

    whole, part = _run(engine), _run(engine, stop_when=stop)
    assert seen == [1, 2, 3]  # called once per completed window, in order
    assert part.duration_s == pytest.approx(0.8, abs=1e-12)  # the third window's end
    assert part.history.time.values[-1] == pytest.approx(0.8, abs=1e-12)
    assert len(part.windows) == 3
    for a, b in zip(whole.windows[:3], part.windows, strict=True):
        assert a.window_s == b.window_s
        for name in ("acceleration", "gap"):
            np.testing.assert_allclose(b.rms[name].values, a.rms[name].values, rtol=1e-12)
        np.testing.assert_allclose(b.max_deflection_m, a.max_deflection_m, rtol=1e-12)
    n = part.history.time.size
    want_acc = whole.history.acceleration.values[:n]
    # chunks end at the window ends: the same steps, rounding of another chunking
    scale = float(np.abs(want_acc).max())
    np.testing.assert_allclose(part.history.acceleration.values, want_acc, atol=1e-10 * scale)
    # the run's own RMS: over what it ran (0 to 0.8 s), from the whole run's history
    acc = whole.history.acceleration.values[:n]
    t = whole.history.time.values[:n]
    want = np.sqrt(np.trapezoid(acc**2, t, axis=0) / t[-1])
    np.testing.assert_allclose(part.rms.acceleration.values, want, rtol=1e-10)


def test_never_stopping_is_the_whole_run():
    whole, never = _run(), _run(stop_when=lambda windows: False)
    assert never.duration_s == whole.duration_s == 1.6
    assert len(never.windows) == 6
    want = whole.history.acceleration.values
    np.testing.assert_allclose(never.history.acceleration.values, want,
                               atol=1e-10 * float(np.abs(want).max()))  # fmt: skip


def test_stop_when_needs_windows_in_order_of_their_ends():
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_modes=2), n_beams=2)
    with pytest.raises(GuidewayValueError, match=r"windows_s.*order of their ends"):
        CoupledSolver(time_step_s=1e-3).solve(
            car, guideway, speed_m_per_s=V, windows_s=[(0.2, 0.4), (0.0, 0.2)],
            stop_when=lambda windows: True,
        )  # fmt: skip


def test_a_case_of_a_batch_leaves_it_when_its_stop_when_says_so():
    """solve_batch: each case stops on its own ``stop_when``; the others run on, and every
    case equals its own solve."""
    from guideway.solvers.coupled import CoupledCase

    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    windows = tuple((k * 0.2, (k + 1) * 0.2) for k in range(1, 7))
    stops = {0.01: lambda w: len(w) == 2, 0.015: None, 0.02: lambda w: len(w) == 4}

    def case(y, stop):
        beam = ContinuousBeam(span=span_for(y), n_modes=6)
        return CoupledCase(
            vehicle=car,
            guideway=Guideway(beam=beam, n_beams=8),
            speed_m_per_s=V,
            duration_s=1.6,
            windows_s=windows,
            stop_when=stop,
        )

    cases = [case(y, stop) for y, stop in stops.items()]
    solver = CoupledSolver(time_step_s=DT, store_history=False)
    batch = solver.solve_batch(cases).responses
    assert [r.duration_s for r in batch] == pytest.approx([0.6, 1.6, 1.0], abs=1e-12)
    assert [len(r.windows) for r in batch] == [2, 6, 4]
    for case, got in zip(cases, batch, strict=True):
        alone = solver.solve(case.vehicle, case.guideway, speed_m_per_s=V, duration_s=1.6,
                             windows_s=windows, stop_when=case.stop_when)  # fmt: skip
        for a, b in zip(alone.windows, got.windows, strict=True):
            np.testing.assert_allclose(b.rms.acceleration.values, a.rms.acceleration.values,
                                       rtol=1e-10)  # fmt: skip


def test_window_rms_at_is_the_labelled_rms_of_those_outputs():
    """``CoupledWindow.rms_at`` (what a settling watch reads, unlabelled) equals the
    window's labelled ``rms`` selected by quantity and location, exactly."""
    window = _run().windows[2]
    acc = window.rms["acceleration"]
    for location in ("center", "s1", "s6"):
        want = acc.values[acc.point_location.values == location]
        assert want.size
        np.testing.assert_array_equal(window.rms_at("acceleration", location), want)
    np.testing.assert_array_equal(window.rms_at("gap"), window.rms["gap"].values)
    assert window.rms_at("acceleration", "nowhere").size == 0
