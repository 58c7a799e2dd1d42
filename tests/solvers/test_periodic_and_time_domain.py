"""Periodic steady state and rigid-guideway time integration: closed forms and agreement.

Tolerances: the two solvers are independent discretisations of the same linear model
(harmonic sum vs exact first-order-hold integration), so they must agree far better than
the 0.5 % the issue asks; closed forms (step response of the 1-D Model I, a sinusoid's
steady amplitude ``|H(j w)|``) are checked to 1e-4 / 1e-3.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import guideway as gw
from guideway.errors import SolverError
from guideway.models.parameter_sets import NMI92_GEOMETRIES
from guideway.models.span_profiles import (
    CamberProfile,
    HarmonicProfile,
    RampProfile,
    StepProfile,
    superpose,
)
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.time_domain import TimeDomainSolver
from tests.conftest import model_iv

V = 125.0
MODEL_I = gw.SuspensionDesign(model=gw.SuspensionModel.I, f_s_hz=1.0, zeta_s=0.125, zeta_a=0.3)
MODEL_II = gw.SuspensionDesign(
    model=gw.SuspensionModel.II, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25
)
PROFILES = [StepProfile(), RampProfile(), CamberProfile(), CamberProfile(shape="sine")]


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: f"{type(p).__name__}")
@pytest.mark.parametrize(
    ("design", "n"), [(MODEL_I, 2), (model_iv(), 2), (MODEL_II, 6)], ids=["I-2", "IV-2", "II-6"]
)
def test_periodic_and_time_domain_reach_the_same_steady_state(profile, design, n):
    car = NMI92_GEOMETRIES[n].car(design)
    periodic = PeriodicSteadyStateSolver().solve(car, profile=profile, speed_m_per_s=V)
    period = profile.period_m / V
    run = TimeDomainSolver(time_step_s=period / 1000).solve(
        car, profile=profile, speed_m_per_s=V, duration_s=30 * period
    )
    rms = run.rms_over(start_s=29 * period, end_s=30 * period)
    for name in ("acceleration", "gap", "stroke", "module_acceleration"):
        np.testing.assert_allclose(rms[name].values, periodic.rms[name].values, rtol=5e-3)
        np.testing.assert_allclose(rms[name].values, periodic.rms[name].values, rtol=2e-4)


def test_harmonic_sum_converges_and_refuses_to_stop_early():
    car = NMI92_GEOMETRIES[2].car(MODEL_I)
    harmonic = functools.partial(PeriodicSteadyStateSolver, method="harmonic")
    loose = harmonic(rtol=1e-3).solve(car, profile=StepProfile(), speed_m_per_s=V)
    tight = harmonic(rtol=1e-9).solve(car, profile=StepProfile(), speed_m_per_s=V)
    assert tight.n_harmonics > loose.n_harmonics
    np.testing.assert_allclose(loose.rms.acceleration, tight.rms.acceleration, rtol=2e-3)
    with pytest.raises(SolverError, match="not converged"):
        harmonic(rtol=1e-12, max_harmonics=512).solve(car, profile=StepProfile(), speed_m_per_s=V)


def test_impulse_is_excluded_from_acceleration_only():
    car = NMI92_GEOMETRIES[2].car(MODEL_I)
    for method in ("harmonic", "exact"):
        kept = PeriodicSteadyStateSolver(
            exclude_impulse=False, max_harmonics=4096, rtol=1e-2, method=method
        )
        with pytest.raises(SolverError):  # with the Dirac the acceleration RMS does not exist
            kept.solve(car, profile=StepProfile(), speed_m_per_s=V)
    excl = PeriodicSteadyStateSolver().solve(car, profile=StepProfile(), speed_m_per_s=V)
    raw = PeriodicSteadyStateSolver(exclude_impulse=False).solve(
        car, profile=RampProfile(), speed_m_per_s=V
    )
    ramp = PeriodicSteadyStateSolver().solve(car, profile=RampProfile(), speed_m_per_s=V)
    np.testing.assert_allclose(raw.rms.acceleration, ramp.rms.acceleration)  # no jumps: no-op
    assert np.all(np.isfinite(excl.rms.acceleration.values))


def test_step_response_of_the_one_dimensional_model_i():
    """1-D Model I (zeta_a = 0): after a step h the body moves
    z = h (1 - exp(-a t) (cos wd t - (a/wd) sin wd t)), a = zeta w, wd = w sqrt(1 - zeta^2)."""
    zeta, f = 0.2, 1.0
    design = gw.SuspensionDesign(model=gw.SuspensionModel.I, f_s_hz=f, zeta_s=zeta)
    car = gw.Car.heave_model(design=design, sprung_mass=3e4)
    h, span = 0.01, 1000.0
    profile = StepProfile(span_length_m=span, step_height_m=h, pattern=(0.0, 1.0))
    dt = 1e-3
    start = span - 0.5 * V  # the step is met at t = 0.5 s
    run = TimeDomainSolver(time_step_s=dt).solve(
        car, profile=profile, speed_m_per_s=V, duration_s=3.0, start_m=start
    )
    t = run.history.time.values - 0.5
    after = t > 1e-9
    w = 2 * math.pi * f
    a, wd = zeta * w, w * math.sqrt(1 - zeta**2)
    z = h * (1 - np.exp(-a * t) * (np.cos(wd * t) - (a / wd) * np.sin(wd * t)))
    # z'' = -h g'' with g = exp(-a t)(cos wd t - (a/wd) sin wd t)
    zdd = (
        -h
        * np.exp(-a * t)
        * ((3 * a**2 - wd**2) * np.cos(wd * t) + (3 * a * wd - a**3 / wd) * np.sin(wd * t))
    )
    gap = run.history.gap.isel(suspension=0).values
    acc = run.history.acceleration.isel(point=0).values
    np.testing.assert_allclose(gap[after], z[after] - h, atol=1e-4 * h)
    np.testing.assert_allclose(acc[after], zdd[after], atol=1e-4 * np.abs(zdd[after]).max())
    np.testing.assert_allclose(gap[t < -1e-9], 0.0, atol=1e-12)  # at rest before the step


@pytest.mark.parametrize("wavelength", [5.0, 20.0, 80.0])
def test_sinusoidal_profile_steady_amplitude_equals_frequency_response(wavelength):
    car = NMI92_GEOMETRIES[2].car(model_iv())
    profile = HarmonicProfile(wavelength_m=wavelength, amplitude_m=0.01)
    f = V / wavelength
    h = gw.FrequencyResponseSolver().solve(car, frequency_hz=[f], speed_m_per_s=V)
    period = 1.0 / f
    run = TimeDomainSolver(time_step_s=period / 400).solve(
        car, profile=profile, speed_m_per_s=V, duration_s=max(15.0, 30 * period)
    )
    end = float(run.history.time[-1])
    peak = run.peak_over(start_s=end - period)
    for name in ("acceleration", "gap"):
        np.testing.assert_allclose(peak[name].values, 0.01 * np.abs(h[name].values[0]), rtol=1e-3)
    periodic = PeriodicSteadyStateSolver().solve(car, profile=profile, speed_m_per_s=V)
    np.testing.assert_allclose(
        periodic.rms.acceleration.values,
        0.01 * np.abs(h.acceleration.values[0]) / math.sqrt(2),
        rtol=1e-9,
    )


@pytest.mark.parametrize("profile", [CamberProfile(), StepProfile()], ids=["camber", "step"])
def test_time_history_of_the_periodic_solver_matches_a_long_run(profile):
    car = NMI92_GEOMETRIES[2].car(MODEL_I)
    periodic = PeriodicSteadyStateSolver().solve(car, profile=profile, speed_m_per_s=V)
    period = profile.period_m / V
    hist = periodic.time_history(1000)
    # the one-period history has the RMS of the harmonic sum
    for name in ("acceleration", "gap"):
        np.testing.assert_allclose(hist.rms[name].values, periodic.rms[name].values, rtol=1e-4)
    run = TimeDomainSolver(time_step_s=period / 1000).solve(
        car, profile=profile, speed_m_per_s=V, duration_s=40 * period
    )
    last = run.window(39 * period, 40 * period)
    for name in ("acceleration", "gap"):
        np.testing.assert_allclose(
            run.peak_over(39 * period)[name].values,
            periodic.peak_sampled(1000)[name].values,
            rtol=1e-6,
        )
        np.testing.assert_allclose(
            last[name].values, hist.history[name].values, atol=1e-6 * float(abs(last[name]).max())
        )


def test_superposition_of_profiles():
    car = NMI92_GEOMETRIES[2].car(model_iv())
    solver = PeriodicSteadyStateSolver(rtol=1e-9, method="harmonic")
    parts = [StepProfile(), CamberProfile(camber_m=0.02)]
    both = solver.solve(car, profile=superpose(*parts), speed_m_per_s=V)
    sep = [solver.solve(car, profile=p, speed_m_per_s=V) for p in parts]
    # coefficients add: step harmonic k of period 50 m, camber k/2 of period 25 m
    k = np.arange(both.coefficients.shape[1])
    np.testing.assert_allclose(
        both.coefficients[:, k % 2 == 1],
        sep[0].coefficients[:, : k[k % 2 == 1].size * 2 : 1][:, 1::2],
        rtol=1e-10,
        atol=1e-15,
    )
    period = 50.0 / V
    td = TimeDomainSolver(time_step_s=period / 500)
    runs = [
        td.solve(car, profile=p, speed_m_per_s=V, duration_s=3 * period)
        for p in (superpose(*parts), *parts)
    ]
    np.testing.assert_allclose(
        runs[0].history.acceleration.values,
        runs[1].history.acceleration.values + runs[2].history.acceleration.values,
        atol=1e-12,
    )


def test_shifting_the_profile_by_one_period_changes_nothing():
    car = NMI92_GEOMETRIES[2].car(MODEL_I)
    profile = StepProfile(pattern=(0.5, -0.2, 0.1))
    td = TimeDomainSolver(time_step_s=1e-3)
    a = td.solve(car, profile=profile, speed_m_per_s=V, duration_s=2.0, start_m=3.0)
    b = td.solve(
        car, profile=profile, speed_m_per_s=V, duration_s=2.0, start_m=3.0 + profile.period_m
    )
    np.testing.assert_allclose(
        a.history.acceleration.values, b.history.acceleration.values, atol=1e-12
    )
    np.testing.assert_allclose(profile.elevation(np.arange(0, 75, 0.7)),
                               profile.elevation(np.arange(0, 75, 0.7) + profile.period_m))  # fmt: skip
