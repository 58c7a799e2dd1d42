"""Magnet runs beyond one car on a rigid guideway: trains, flexible guideways (against the
coupled solver with the equivalent Model IV), EDS time-domain runs, integral action."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.magnets import GRAVITY_M_S2, EdsSuspension, EmsMagnet, EmsSuspension
from guideway.models.parameter_sets import nmi92_flex_design
from guideway.models.span_profiles import HarmonicProfile
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.models.vehicle import Car, SuspensionMount
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.magnet_time_domain import MagnetCar, simulate_ems_car, simulate_magnet_train

M_S = 53_840.0 * 0.75
MAGNET = EmsMagnet(force_constant_n_m2_per_a2=0.0211, resistance_ohm=1.0)
SPEED = 125.0


def ems(sprung: float = M_S, **kw: float) -> EmsSuspension:
    return EmsSuspension.from_design(
        nmi92_flex_design("IV", 3.5), sprung_mass_kg=sprung, magnet=MAGNET, nominal_gap_m=0.01,
        voltage_limit_v=400.0, **kw,
    )  # fmt: skip


def eds(f_u: float = 3.5) -> EdsSuspension:
    return EdsSuspension.from_design(
        nmi92_flex_design("II", f_u), sprung_mass_kg=M_S, characteristic_speed_m_per_s=10.0
    )


def test_flexible_guideway_equivalent_model_matches_the_coupled_solver() -> None:
    """The magnet solver's 'equivalent' run (Model IV elements, point magnet) and the
    coupled solver with the same Model IV car give the same beam deflections and body
    acceleration: the magnet forces drive the same beam modes. Without absolute damping:
    the coupled solver's Model IV damper ``B_a`` is a skyhook (no reaction on the beam),
    while an EMS magnet produces it as magnet force, whose reaction loads the rail."""
    design = SuspensionDesign(model=SuspensionModel.IV, f_s_hz=1.0, zeta_s=0.25, f_u_hz=3.5,
                              zeta_u=0.25, zeta_a=0.0, mass_ratio=0.25)  # fmt: skip
    s = EmsSuspension.from_design(design, sprung_mass_kg=M_S, magnet=MAGNET, nominal_gap_m=0.01,
                                  voltage_limit_v=400.0)  # fmt: skip
    span = Span.from_scales(span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4,
                            vehicle_weight_n=s.weight_n)  # fmt: skip
    guideway = Guideway(beam=ContinuousBeam(span=span, n_modes=3), n_beams=2)
    run = simulate_magnet_train(
        [MagnetCar(suspensions=(s,))], None, speed_m_per_s=SPEED, guideway=guideway,
        model="equivalent",
    )  # fmt: skip
    car = Car(sprung_mass=M_S, mounts=(SuspensionMount(position_m=0.0,
              suspension=s.equivalent_suspension()),))  # fmt: skip
    coupled = CoupledSolver(standard_gravity=GRAVITY_M_S2, time_step_s=2e-4).solve(
        car, guideway, speed_m_per_s=SPEED, run_in_m=1.0
    )
    mine = run.result["deflection_m"].max("time").values
    assert np.all(mine > 0.005)  # a real crossing: deflections above y*
    np.testing.assert_allclose(mine, coupled.max_deflection_m.values, rtol=1e-3)
    assert coupled.history is not None
    t_c = coupled.history["time"].values
    inside = t_c <= float(run.result["time"][-1])  # the output grid ends 1 ms short
    acc_c = coupled.history["acceleration"].isel(point=0).values[inside]
    acc_m = np.interp(t_c[inside], run.result["time"].values,
                      run.result["body_acceleration_m_s2"].sel(car="car1").values)  # fmt: skip
    assert np.max(np.abs(acc_m - acc_c)) < 0.01 * np.max(np.abs(acc_c))
    # the linearised magnet (finite current loop, 1 kHz) on the same spans: close to it
    linearised = simulate_magnet_train(
        [MagnetCar(suspensions=(s,))], None, speed_m_per_s=SPEED, guideway=guideway,
        model="linearised",
    )  # fmt: skip
    np.testing.assert_allclose(linearised.result["deflection_m"].max("time"), mine, rtol=0.02)


def test_a_train_of_two_cars_gives_each_car_its_own_shifted_response() -> None:
    # cars one wavelength apart on a harmonic: the second car's response is the first's
    # (the cars are independent on a rigid guideway); and labels name car and suspension
    p = HarmonicProfile(wavelength_m=25.0, amplitude_m=5e-4)
    cars = [MagnetCar(suspensions=(ems(),), name="lead"),
            MagnetCar(suspensions=(ems(),), offset_m=-25.0, name="trail")]  # fmt: skip
    run = simulate_magnet_train(cars, p, speed_m_per_s=SPEED, duration_s=1.0)
    acc = run.result["body_acceleration_m_s2"]
    np.testing.assert_allclose(acc.sel(car="trail"), acc.sel(car="lead"), atol=1e-6 * 9.81)
    assert list(run.result["suspension"].values) == ["lead.s1", "trail.s1"]
    single = simulate_ems_car([ems()], p, speed_m_per_s=SPEED, duration_s=1.0)
    np.testing.assert_allclose(
        acc.sel(car="lead"), single.result["body_acceleration_m_s2"].sel(car="car1"),
        atol=1e-6 * 9.81,
    )  # fmt: skip
    ex = run.gap_exceedance([1e-4])
    assert list(ex["car"]) == ["lead", "trail"]
    with pytest.raises(GuidewayValueError, match="own name"):
        simulate_magnet_train([cars[0], cars[0]], p, speed_m_per_s=SPEED, duration_s=0.1)


@pytest.mark.parametrize("f_u", [3.5, 1.75])
def test_eds_small_amplitude_nonlinear_equals_linearised_and_the_gap_follows_speed(
    f_u: float,
) -> None:
    s = eds(f_u)
    p = HarmonicProfile(wavelength_m=25.0, amplitude_m=1e-4)
    runs = [simulate_ems_car([s], p, speed_m_per_s=SPEED, duration_s=2.0, model=m)
            for m in ("nonlinear", "linearised", "equivalent")]  # fmt: skip
    a = [r.result["body_acceleration_m_s2"].sel(time=slice(1.0, None)).values for r in runs]
    assert np.sqrt(np.mean((a[0] - a[1]) ** 2) / np.mean(a[1] ** 2)) < 0.01
    np.testing.assert_allclose(a[2], a[1], rtol=0, atol=1e-9)  # no lag: the same model
    h0 = float(runs[0].result["nominal_gap_m"][0])
    w = 10.0
    assert h0 == pytest.approx(
        GRAVITY_M_S2 / (2 * math.pi * f_u) ** 2 * SPEED**2 / (SPEED**2 + w**2)
    )
    drag = runs[0].result["drag_n"].values[:, 0]
    assert drag.mean() == pytest.approx(s.weight_n * w / SPEED, rel=1e-3)  # F_drag = F w/v


def test_eds_with_eddy_current_lag_and_refusals() -> None:
    # Model III (zeta_u = 0.1): the added damper exceeds the lag's negative damping K tau
    design = SuspensionDesign(model=SuspensionModel.III, f_s_hz=1.0, zeta_s=0.25, f_u_hz=3.5,
                              zeta_u=0.1, mass_ratio=0.25)  # fmt: skip
    lagged = EdsSuspension.from_design(
        design, sprung_mass_kg=M_S, characteristic_speed_m_per_s=10.0, field_wavelength_m=0.2
    )
    p = HarmonicProfile(wavelength_m=25.0, amplitude_m=1e-4)
    runs = [simulate_ems_car([lagged], p, speed_m_per_s=SPEED, duration_s=2.0, model=m)
            for m in ("nonlinear", "linearised", "equivalent")]  # fmt: skip
    a = [r.result["body_acceleration_m_s2"].sel(time=slice(1.0, None)).values for r in runs]
    assert np.sqrt(np.mean((a[0] - a[1]) ** 2) / np.mean(a[1] ** 2)) < 0.01
    # the first-order-lag estimate B = -K tau: close for 2 pi f tau << 1 (0.1 at 5 Hz)
    assert np.sqrt(np.mean((a[2] - a[1]) ** 2) / np.mean(a[1] ** 2)) < 0.05
    # too slow to lift off at the clearance, and negatively damped at low speed
    with pytest.raises(GuidewayValueError, match="speed_m_per_s"):
        EdsSuspension.from_design(
            nmi92_flex_design("II", 3.5), sprung_mass_kg=M_S, characteristic_speed_m_per_s=10.0,
            touchdown_clearance_m=0.015,
        ).linearise(5.0)  # fmt: skip
    with pytest.raises(GuidewayValueError, match="added_damping_n_s_per_m"):
        simulate_ems_car([lagged], p, speed_m_per_s=2.0, duration_s=0.1)


class _Grade:
    """A constant grade ``z = s x``."""

    def __init__(self, slope: float) -> None:
        self.slope = slope

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return self.slope * np.asarray(x, dtype=float)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        return np.full_like(np.asarray(x, dtype=float), self.slope)


def test_integral_action_removes_the_steady_gap_offset_on_a_grade() -> None:
    # PD with absolute-velocity feedback leaves a steady gap offset while climbing
    # (k_v dz_u/dt = k_v v s is constant); the integral action removes it
    grade = _Grade(1e-3)
    runs = {k_i: simulate_ems_car([ems(integral_gain_a_per_m_s=k_i)], grade,
                                  speed_m_per_s=SPEED, duration_s=4.0, output_step_s=5e-3)
            for k_i in (0.0, 2e3)}  # fmt: skip
    offset = {k: float(r.result["gap_m"].isel(time=-1).values[0]) - 0.01 for k, r in runs.items()}
    e = ems().equivalent_suspension()
    # steady state: K_u dg = B_a v s (the absolute damper pushes against the climb)
    assert offset[0.0] == pytest.approx(e.absolute_damping * SPEED * 1e-3 / e.magnetic_stiffness,
                                        rel=0.02)  # fmt: skip
    assert not any(r.touchdown for r in runs.values())
    assert abs(offset[2e3]) < 0.02 * abs(offset[0.0])
    # an integral gain that destabilises the loop is refused with the eigenvalues
    with pytest.raises(GuidewayValueError, match="eigenvalues"):
        ems(integral_gain_a_per_m_s=-2e4)
