"""Coupled solver: agreement with the moving-load and rigid-guideway solvers, convergence,
linearity, streaming metrics and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import guideway as gw
from guideway.errors import GuidewayValueError, SolverError
from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.equations import assemble
from guideway.models.span_profiles import CamberProfile
from guideway.solvers.coupled import CoupledSolver, static_reactions
from guideway.solvers.moving_load import MovingLoad, MovingLoadSolver
from guideway.solvers.time_domain import TimeDomainSolver
from tests.validation.test_flexible_guideway import W, six_suspension_car, study_span

V = 125.0


def two_suspension_car() -> gw.Car:
    design = gw.SuspensionDesign(
        model=gw.SuspensionModel.IV, f_s_hz=1.0, zeta_s=0.25, f_u_hz=3.5, zeta_u=0.25,
        zeta_a=0.25, mass_ratio=0.25,
    )  # fmt: skip
    sprung = 0.75 * 53_840.0
    return gw.Car.with_equal_shares(
        design=design, sprung_mass=sprung, positions_m=[10.625, -10.625],
        pitch_inertia=0.0576 * sprung * 625.0, pad_length_m=3.75,
    )  # fmt: skip


def test_uncoupled_run_equals_the_moving_load_solver():
    car = two_suspension_car()
    guideway = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=5), n_beams=3)
    dt = 2e-5
    res = CoupledSolver(coupling=False, time_step_s=dt).solve(car, guideway, speed_m_per_s=V)
    model = assemble(car)
    weights = static_reactions(model, 9.81)
    np.testing.assert_allclose(weights.sum(), car.total_mass * 9.81, rtol=1e-12)
    t = res.history.time.values
    x0 = float(res.history.train_position_m[0])
    loads = [MovingLoad(force_n=w, position_m=x0 + x, length_m=3.75)
             for w, x in zip(weights, model.input_positions_m, strict=True)]  # fmt: skip
    ref = MovingLoadSolver(time_step_s=dt).solve(
        loads, guideway, speed_m_per_s=V, duration_s=float(t[-1]) + 1e-12
    )
    # the coupled run's last step is shortened to end at its duration: compare the others
    got = res.history.deflection.values[:-1]
    want = ref.history.deflection.values[: got.shape[0]]
    np.testing.assert_allclose(got, want, atol=1e-4 * np.abs(want).max())


def test_a_very_stiff_guideway_is_the_rigid_one():
    car = two_suspension_car()
    span = Span.from_scales(span_length_m=25.0, y_star_m=1e-6, f_star_hz=40.0, vehicle_weight_n=W)
    guideway = Guideway(beam=ContinuousBeam(span=span, n_modes=3), n_beams=6)
    camber = CamberProfile(camber_m=0.005)
    res = CoupledSolver(time_step_s=1e-4).solve(car, guideway, speed_m_per_s=V, irregularity=camber)
    hist = res.history
    x = hist.train_position_m.values
    window = (x >= 4 * 25.0) & (x < 5 * 25.0)
    rms_flex = np.sqrt((hist.acceleration.values[window] ** 2).mean(axis=0))
    t0 = float(hist.time.values[window][0])
    start = float(x[0])
    rigid = TimeDomainSolver(time_step_s=1e-4).solve(
        car, profile=camber, speed_m_per_s=V, duration_s=float(hist.time[-1]), start_m=start
    )
    rms_rigid = rigid.rms_over(start_s=t0, end_s=t0 + 0.2).acceleration.values
    np.testing.assert_allclose(rms_flex, rms_rigid, rtol=5e-3)


@pytest.fixture(scope="module")
def reference_run():
    guideway = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=6), n_beams=4)
    res = CoupledSolver(time_step_s=1e-4).solve(six_suspension_car(), guideway, speed_m_per_s=V)
    return guideway, res


def test_convergence_in_time_step_and_modes(reference_run):
    guideway, fine = reference_run
    coarse = CoupledSolver(time_step_s=2e-4).solve(six_suspension_car(), guideway, speed_m_per_s=V)
    np.testing.assert_allclose(coarse.max_deflection_m, fine.max_deflection_m, rtol=1e-3)
    np.testing.assert_allclose(coarse.rms.acceleration, fine.rms.acceleration, rtol=2e-3)
    fewer = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=3), n_beams=4)
    res3 = CoupledSolver(time_step_s=1e-4).solve(six_suspension_car(), fewer, speed_m_per_s=V)
    np.testing.assert_allclose(res3.max_deflection_m, fine.max_deflection_m, rtol=1e-2)
    np.testing.assert_allclose(res3.rms.acceleration, fine.rms.acceleration, rtol=2e-2)


def test_metrics_without_history_are_the_same(reference_run):
    guideway, full = reference_run
    lean = CoupledSolver(time_step_s=1e-4, store_history=False).solve(
        six_suspension_car(), guideway, speed_m_per_s=V
    )
    assert lean.history is None
    np.testing.assert_allclose(lean.rms.acceleration, full.rms.acceleration, rtol=1e-12)
    np.testing.assert_allclose(lean.max_deflection_m, full.max_deflection_m, rtol=1e-12)
    assert np.all(full.max_moment_n_m.values > 0)


def test_linearity_in_irregularity_amplitude_with_weight_separated():
    car = two_suspension_car()
    guideway = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=4), n_beams=3)
    solver = CoupledSolver(time_step_s=2e-4)
    base = solver.solve(car, guideway, speed_m_per_s=V).history
    runs = [solver.solve(car, guideway, speed_m_per_s=V, irregularity=CamberProfile(camber_m=a)).history
            for a in (0.002, 0.006)]  # fmt: skip
    d1 = runs[0].acceleration.values - base.acceleration.values
    d3 = runs[1].acceleration.values - base.acceleration.values
    np.testing.assert_allclose(d3, 3.0 * d1, atol=1e-9 * np.abs(d3).max())
    g1 = runs[0].deflection.values - base.deflection.values
    g3 = runs[1].deflection.values - base.deflection.values
    np.testing.assert_allclose(g3, 3.0 * g1, atol=1e-9 * np.abs(g3).max())


def test_bad_input():
    car = two_suspension_car()
    guideway = Guideway(beam=ContinuousBeam(span=study_span(), n_modes=4), n_beams=2)
    with pytest.raises(GuidewayValueError, match="run_in_m"):
        CoupledSolver().solve(car, guideway, speed_m_per_s=V, run_in_m=5.0)
    with pytest.raises(GuidewayValueError, match="span_length_m"):
        Span(span_length_m=0.0, bending_stiffness_n_m2=1e10, mass_per_length_kg_m=2400.0)
    with pytest.raises(GuidewayValueError, match="damping_ratio"):
        Span(
            span_length_m=25.0,
            bending_stiffness_n_m2=1e10,
            mass_per_length_kg_m=2400.0,
            damping_ratio=-0.01,
        )
    with pytest.raises(GuidewayValueError, match="n_modes"):
        ContinuousBeam(span=study_span(), n_modes=0)
    with pytest.raises(GuidewayValueError, match="n_beams"):
        Guideway(beam=ContinuousBeam(span=study_span()), n_beams=0)
    undamped = gw.SuspensionDesign(
        model=gw.SuspensionModel.II, f_s_hz=1.0, f_u_hz=3.5, mass_ratio=0.25
    )
    undamped_car = gw.Car.with_equal_shares(design=undamped, sprung_mass=4e4, positions_m=[10, -10],
                                   pitch_inertia=1e6, pad_length_m=3.75)  # fmt: skip
    bad = undamped_car
    with pytest.raises(GuidewayValueError, match="spectral_radius"):
        CoupledSolver(spectral_radius=1.5)
    # an undamped vehicle is fine over a finite run (issue 9 item 3) ...
    res = CoupledSolver(time_step_s=1e-3).solve(bad, guideway, speed_m_per_s=V)
    assert np.all(np.isfinite(res.rms.acceleration.values))
    # ... but it has no random steady state, and the message says why
    with pytest.raises(SolverError, match="no steady state"):
        gw.RandomResponseSolver().solve(
            bad, roughness=gw.RandomRoughness(roughness_coefficient=1e-6), speed_m_per_s=V
        )


def test_memory_does_not_grow_with_the_steps_when_only_metrics_are_kept():
    import tracemalloc

    car = two_suspension_car()
    guideway = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=4), n_beams=8)
    solver = CoupledSolver(store_history=False, time_step_s=2e-4)
    solver.solve(car, guideway, speed_m_per_s=V, duration_s=0.1)  # warm caches
    peaks = []
    for duration in (0.4, 1.6):  # 2,000 and 8,000 steps
        tracemalloc.start()
        solver.solve(car, guideway, speed_m_per_s=V, duration_s=duration)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.2 * peaks[0]
    with_history = CoupledSolver(time_step_s=2e-4)
    tracemalloc.start()
    with_history.solve(car, guideway, speed_m_per_s=V, duration_s=1.6)
    grown = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert grown > 1.5 * peaks[1]  # the check can fail: histories do grow


def test_mirror_symmetry_of_a_symmetric_load_pattern_on_a_symmetric_beam():
    """A symmetric train of loads crossing a symmetric two-span beam to the right gives, at
    mirrored points, the deflection of the mirrored pattern crossing to the left."""
    beam = ContinuousBeam(span=study_span(0.01, 6.7), n_spans=2, n_modes=8)
    guideway = Guideway(beam=beam, n_beams=1)
    length = beam.length_m
    pattern = [(W / 4, -3.75), (W / 4, -21.25)]  # two bogies, trailing the first
    solver = MovingLoadSolver(time_step_s=2e-4)
    right = solver.solve([MovingLoad(force_n=f, position_m=x, length_m=3.75) for f, x in pattern], guideway,
                         speed_m_per_s=V, duration_s=0.6, points_m=[7.0, 12.5, 31.0])  # fmt: skip
    left = solver.solve([MovingLoad(force_n=f, position_m=length - x, length_m=3.75) for f, x in pattern], guideway,
                        speed_m_per_s=-V, duration_s=0.6, points_m=[length - 7.0, length - 12.5, length - 31.0])  # fmt: skip
    np.testing.assert_allclose(
        right.history.deflection.values,
        left.history.deflection.values,
        atol=1e-9 * np.abs(right.history.deflection.values).max(),
    )


def test_moving_load_solver_takes_loads_then_guideway_and_warns_on_the_old_order():
    """The order of every solver (what moves, then the guideway); the old order still gives
    the same result, with a DeprecationWarning, and a wrong type is a clear error."""
    guideway = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=3), n_beams=1)
    loads = [MovingLoad(force_n=W, position_m=-2.0, length_m=3.75)]
    kwargs = {"speed_m_per_s": V, "duration_s": 0.2}
    new = MovingLoadSolver(time_step_s=1e-3).solve(loads, guideway, **kwargs)
    with pytest.warns(DeprecationWarning, match=r"solve\(loads, guideway"):
        old = MovingLoadSolver(time_step_s=1e-3).solve(guideway, loads, **kwargs)
    np.testing.assert_array_equal(new.history.deflection.values, old.history.deflection.values)
    with pytest.raises(GuidewayValueError, match="guideway"):
        MovingLoadSolver().solve(loads, "not a guideway", **kwargs)
    with pytest.raises(GuidewayValueError, match="loads"):
        MovingLoadSolver().solve([1.0], guideway, **kwargs)
