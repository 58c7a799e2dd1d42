"""Flexible guideway: beams, moving loads and the coupled solver against closed forms and
the published check values of docs/models.md §5.4 (tolerance 3 %, as the issue states; the
report prints two digits)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import guideway as gw
from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.moving_load import MovingLoad, MovingLoadSolver, pressure_load_max_deflection

VEHICLE_MASS = 53_840.0
W = VEHICLE_MASS * 9.81


def study_span(y_star: float = 0.005, f_star: float = 9.4) -> Span:
    return Span.from_scales(
        span_length_m=25.0, y_star_m=y_star, f_star_hz=f_star, vehicle_weight_n=W
    )


def six_suspension_car(f_u: float = 3.5) -> gw.Car:
    design = gw.SuspensionDesign(
        model=gw.SuspensionModel.II, f_s_hz=1.0, zeta_s=0.25, f_u_hz=f_u, mass_ratio=0.25
    )
    sprung = 0.75 * VEHICLE_MASS
    return gw.Car.with_equal_shares(
        design=design, sprung_mass=sprung,
        positions_m=[10.625, 6.375, 2.125, -2.125, -6.375, -10.625],
        pitch_inertia=0.0576 * sprung * 25.0**2, pad_length_m=3.75,
    )  # fmt: skip


def test_span_scales_round_trip():
    span = study_span()
    assert span.f_star_hz == pytest.approx(9.4, rel=1e-12)
    assert span.y_star_m(W) == pytest.approx(0.005, rel=1e-12)
    assert span.crossing_frequency_ratio(125.0) == pytest.approx(125 / 25 / 9.4)
    assert span.mass_per_length_kg_m == pytest.approx(2400, rel=0.02)  # docs/models.md §5.3


def test_two_span_modes_equal_the_closed_forms():
    span = study_span()
    modes = ContinuousBeam(span=span, n_spans=2, n_modes=6, elements_per_span=48).modes()
    w_star = 2 * math.pi * span.f_star_hz
    # symmetric modes: roots of tan(beta) = tanh(beta), one per branch of tan
    betas = [brentq(lambda b: math.tan(b) - math.tanh(b), k * math.pi + 0.1, k * math.pi + 1.5)
             for k in (1, 2, 3)]  # fmt: skip
    beta = betas[0]
    expected = [1.0, (betas[0] / math.pi) ** 2, 4.0, (betas[1] / math.pi) ** 2, 9.0,
                (betas[2] / math.pi) ** 2]  # fmt: skip
    np.testing.assert_allclose(modes.omega / w_star, expected, rtol=2e-6)
    np.testing.assert_allclose(
        expected[1::2], [1.5622, 5.0625, 10.563], atol=1e-3
    )  # docs/models.md §5.1
    # the symmetric mode: pinned-clamped shape in each span, normalised over the beam
    xi = np.linspace(0, 1, 101)
    shape = np.sin(beta * xi) - (math.sin(beta) / math.sinh(beta)) * np.sinh(beta * xi)
    x = xi * 25.0
    norm = math.sqrt(np.trapezoid(shape**2, x) * 2 / 50.0)
    np.testing.assert_allclose(modes.shape(x)[1], shape / norm, atol=2e-4)
    np.testing.assert_allclose(modes.shape(50.0 - x)[1], shape / norm, atol=2e-4)  # symmetric


@pytest.mark.parametrize("n_spans", [1, 2, 3])
def test_modes_are_orthonormal(n_spans):
    beam = ContinuousBeam(span=study_span(), n_spans=n_spans, n_modes=6)
    modes = beam.modes()
    gx, gw_ = np.polynomial.legendre.leggauss(6)
    edges = np.linspace(0, beam.length_m, 64 * n_spans + 1)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    x = (mid[:, None] + half[:, None] * gx[None]).ravel()
    w = (half[:, None] * gw_[None]).ravel()
    phi = modes.shape(x)
    gram = (phi * w) @ phi.T / beam.length_m
    np.testing.assert_allclose(gram, np.eye(modes.n_modes), atol=1e-10)


def _static_deflection(beam: ContinuousBeam, load_at: float, at: float) -> float:
    modes = beam.modes()
    modal_mass = modes.mass_per_length_kg_m * modes.length_m
    eta = W * modes.shape(np.array([load_at]))[:, 0] / (modes.omega**2 * modal_mass)
    return float(eta @ modes.shape(np.array([at]))[:, 0])


def test_static_midspan_deflections_equal_closed_forms():
    span = study_span()
    single = ContinuousBeam(span=span, n_modes=400)
    assert _static_deflection(single, 12.5, 12.5) / span.y_star_m(W) == pytest.approx(
        math.pi**4 / 96, rel=1e-8
    )
    double = ContinuousBeam(span=span, n_spans=2, n_modes=60, elements_per_span=64)
    # P at mid of span 1: 23 P L^3 / (1536 EI) -> 23 pi^4 / 3072 = 0.7293 y*
    assert _static_deflection(double, 12.5, 12.5) / span.y_star_m(W) == pytest.approx(
        23 * math.pi**4 / 3072, rel=1e-5
    )
    assert 23 * math.pi**4 / 3072 == pytest.approx(0.729, abs=5e-4)


def test_constant_force_crossing_a_span_equals_fryba():
    """[Fryba]: a constant force P at speed v on a damped simply supported beam; modal
    forcing (2P/(rho L)) sin(m pi v t/L) / sqrt(2)... solved in closed form per mode."""
    span = study_span()
    beam = ContinuousBeam(span=span, n_modes=5)
    modes = beam.modes()
    guideway = Guideway(beam=beam, n_beams=1)
    v = 0.8 * span.f_star_hz * span.span_length_m
    crossing = span.span_length_m / v
    res = MovingLoadSolver(time_step_s=crossing / 20_000).solve(
        [MovingLoad(force_n=W)], guideway, speed_m_per_s=v, duration_s=crossing, points_m=[12.5]
    )
    t = res.history.time.values
    rho, length = span.mass_per_length_kg_m, span.span_length_m
    defl = np.zeros_like(t)
    for m in range(1, modes.n_modes + 1):
        w, z = modes.omega[m - 1], modes.damping_ratio[m - 1]
        big_w = m * math.pi * v / length
        f0 = math.sqrt(2.0) * W / (rho * length)
        a_mat = np.array(
            [[w**2 - big_w**2, -2 * z * w * big_w], [2 * z * w * big_w, w**2 - big_w**2]]
        )
        a, b = np.linalg.solve(a_mat, [f0, 0.0])
        wd = w * math.sqrt(1 - z**2)
        c1 = -b
        c2 = (z * w * c1 - a * big_w) / wd
        eta = (
            a * np.sin(big_w * t)
            + b * np.cos(big_w * t)
            + np.exp(-z * w * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
        )
        defl += eta * math.sqrt(2.0) * math.sin(m * math.pi / 2)
    got = res.history.deflection.values[:, 0]
    np.testing.assert_allclose(got, defl, atol=1e-6 * np.abs(defl).max())


def test_pressure_load_check_values():
    span = study_span(y_star=0.01, f_star=5.0)
    single = Guideway(beam=ContinuousBeam(span=span, n_modes=8), n_beams=1)
    double = Guideway(beam=ContinuousBeam(span=span, n_spans=2, n_modes=12), n_beams=1)
    low_single = [pressure_load_max_deflection(single, load_length_over_span=lp,
                                               crossing_frequency_ratio=0.2, vehicle_weight_n=W)
                  for lp in (1.0, 1.5, 2.0, 3.0)]  # fmt: skip
    for value in low_single:
        assert value == pytest.approx(0.64, rel=0.03)
    low_double = pressure_load_max_deflection(
        double, load_length_over_span=1.0, crossing_frequency_ratio=0.2, vehicle_weight_n=W
    )
    assert low_double == pytest.approx(0.45, rel=0.03)
    assert low_double / low_single[0] == pytest.approx(0.70, rel=0.03)
    fast = pressure_load_max_deflection(
        single, load_length_over_span=1.0, crossing_frequency_ratio=1.8, vehicle_weight_n=W
    )
    assert fast / low_single[0] == pytest.approx(1.64, rel=0.03)


@pytest.mark.parametrize("vc", [0.1, 0.2])
def test_two_span_pressure_loads_longer_than_a_span_agree_at_low_speed(vc):
    """A load at least one span long loads the first span alike for every length until its
    front passes the middle pier (its tail is still off the beam): near-static, the largest
    midspan deflection is the same for L_p/L_s = 1 to 3. The exact pad averages of the
    finite-element modes give that within 1e-4 (measured <= 7e-8); a composite Gauss rule
    over the load spread the values by 2-3 %."""
    span = study_span(y_star=0.01, f_star=5.0)
    double = Guideway(beam=ContinuousBeam(span=span, n_spans=2, n_modes=12), n_beams=1)
    values = [
        pressure_load_max_deflection(double, load_length_over_span=lp,
                                     crossing_frequency_ratio=vc, vehicle_weight_n=W)
        for lp in (1.0, 1.5, 2.0, 3.0)
    ]  # fmt: skip
    assert max(values) / min(values) - 1.0 < 1e-4


@pytest.fixture(scope="module")
def six_suspension_run():
    span = study_span(0.005, 9.4)
    guideway = Guideway(beam=ContinuousBeam(span=span, n_modes=6), n_beams=10)
    res = CoupledSolver().solve(six_suspension_car(), guideway, speed_m_per_s=125.0)
    return span, res


def test_six_suspension_vehicle_at_y_star_half_a_centimetre(six_suspension_run):
    span, res = six_suspension_run
    ratio = res.max_deflection_m.values / span.y_star_m(W)
    assert ratio[5:].max() == pytest.approx(0.67, rel=0.03)
    hist = res.history
    x = hist.train_position_m.values
    window = (x >= 6 * 25 + 12) & (x < 7 * 25 + 12)  # one span period, transients gone
    acc = np.sqrt((hist.acceleration.values[window] ** 2).mean(axis=0)) / 9.81
    locations = list(hist.point_location.values)
    center, front, rear = (acc[locations.index(k)] for k in ("center", "s1", "s6"))
    assert center == pytest.approx(0.007, rel=0.03)
    assert front == pytest.approx(0.030, rel=0.03)
    assert rear == pytest.approx(0.031, rel=0.03)
    # the static weight is carried: mean suspension force = W / 6
    np.testing.assert_allclose(hist.force.values[window].mean(axis=0), W / 6, rtol=2e-2)


def test_energy_balance_of_the_undamped_beam_under_a_prescribed_load():
    """Work done by the moving load = kinetic + strain energy of the beam (zeta = 0)."""
    span = Span.from_scales(span_length_m=25.0, y_star_m=0.01, f_star_hz=5.0,
                            vehicle_weight_n=W, damping_ratio=0.0)  # fmt: skip
    beam = ContinuousBeam(span=span, n_spans=2, n_modes=6)
    guideway = Guideway(beam=beam, n_beams=1)
    v = 1.2 * span.f_star_hz * 25.0
    res = MovingLoadSolver(time_step_s=1e-4).solve(
        [MovingLoad(force_n=W, position_m=-2.0, length_m=3.75)], guideway, speed_m_per_s=v,
        duration_s=40.0 / v,
    )  # fmt: skip
    modes = beam.modes()
    mass = modes.mass_per_length_kg_m * modes.length_m
    eta = res.history.modal_displacement.values[:, 0, :]
    eta_dot = res.history.modal_velocity.values[:, 0, :]
    q = res.history.generalised_force.values[:, 0, :]
    energy = 0.5 * mass * (eta_dot**2 + (modes.omega * eta) ** 2).sum(axis=1)
    power = (q * eta_dot).sum(axis=1)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * 1e-4)])
    np.testing.assert_allclose(energy, work, atol=1e-4 * energy.max())
    assert energy.max() > 0


def test_precamber_offsets_the_static_deflection():
    car = six_suspension_car()
    span = study_span(0.01, 6.7)
    flat = Guideway(beam=ContinuousBeam(span=span, n_modes=4), n_beams=4)
    cambered = Guideway(beam=ContinuousBeam(span=span, n_modes=4), n_beams=4, precamber_m=0.006)
    rms = [CoupledSolver().solve(car, g, speed_m_per_s=30.0).rms.acceleration.values.max()
           for g in (flat, cambered)]  # fmt: skip
    assert rms[1] < rms[0]  # a precamber near the quasi-static deflection smooths the ride


def test_two_suspension_vehicle_at_low_speed_one_bogie_at_a_time():
    """docs/models.md §5.4: y/y* ~ 0.5 on one span, ~0.4 on the two-span beam (the report gives
    one digit; checked to 10 %)."""
    from guideway.models.parameter_sets import nmi92_flex_car, nmi92_flex_design
    from guideway.studies.flexible import span_for

    car = nmi92_flex_car(nmi92_flex_design("II", 3.5), n_suspensions=2)
    span = span_for(0.005, 9.4)
    v = 0.2 * span.f_star_hz * 25.0
    ratios = []
    for n_spans, n_modes in ((1, 6), (2, 12)):
        guideway = Guideway(
            beam=ContinuousBeam(span=span, n_spans=n_spans, n_modes=n_modes), n_beams=1
        )
        run = CoupledSolver(store_history=False).solve(car, guideway, speed_m_per_s=v)
        ratios.append(float(run.max_deflection_m.max()) / span.y_star_m(W))
    assert ratios[0] == pytest.approx(0.5, rel=0.1)
    assert ratios[1] == pytest.approx(0.4, rel=0.1)
