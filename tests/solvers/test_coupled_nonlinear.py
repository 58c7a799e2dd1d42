"""Magnet forces as nonlinear force terms of the coupled solver
(:mod:`guideway.solvers.coupled_nonlinear`): the linear limit against the linear coupled
solver, nonlinear EMS cars on spans against the independent scipy-Radau path, the stiff
current loop at the coupled step, touchdown detected in the run's record."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from guideway.errors import GuidewayValueError
from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.magnets import GRAVITY_M_S2, EdsSuspension, EmsMagnet, EmsSuspension
from guideway.models.parameter_sets import nmi92_flex_design
from guideway.models.span_profiles import CamberProfile, HarmonicProfile, StepProfile
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.models.vehicle import Car, SuspensionMount
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.coupled_nonlinear import NonlinearForce
from guideway.solvers.coupled_record import TouchdownWatch
from guideway.solvers.magnet_time_domain import MagnetCar, MagnetForce, simulate_magnet_train

MASS = 53_840.0
MAGNET = EmsMagnet(force_constant_n_m2_per_a2=0.0211, resistance_ohm=1.0)
SPEED = 125.0


def spans(weight_n: float, n_modes: int) -> Guideway:
    span = Span.from_scales(span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4,
                            vehicle_weight_n=weight_n)  # fmt: skip
    return Guideway(beam=ContinuousBeam(span=span, n_modes=n_modes), n_beams=2)


def test_linear_limit_equals_the_linear_coupled_solver() -> None:
    """The magnets replaced by their linearisation (the 'equivalent' Model IV elements,
    ideal current loop): the nonlinear coupled path and the linear coupled solver give the
    same histories at every step (1e-9 of each peak). Without absolute damping, which the
    linear solver's Model IV applies as a skyhook without reaction on the beams."""
    design = SuspensionDesign(model=SuspensionModel.IV, f_s_hz=1.0, zeta_s=0.25, f_u_hz=3.5,
                              zeta_u=0.25, zeta_a=0.0, mass_ratio=0.25)  # fmt: skip
    s = EmsSuspension.from_design(design, sprung_mass_kg=0.75 * MASS, magnet=MAGNET,
                                  nominal_gap_m=0.01, voltage_limit_v=400.0)  # fmt: skip
    guideway, dt, duration = spans(s.weight_n, 3), 2e-4, 0.4
    run = simulate_magnet_train(
        [MagnetCar(suspensions=(s,))], CamberProfile(span_length_m=25.0, camber_m=0.002),
        speed_m_per_s=SPEED, guideway=guideway, model="equivalent", solver="coupled",
        time_step_s=dt, output_step_s=dt, duration_s=duration,
    )  # fmt: skip
    car = Car(
        sprung_mass=0.75 * MASS,
        mounts=(SuspensionMount(position_m=0.0, suspension=s.equivalent_suspension()),),
    )
    linear = CoupledSolver(standard_gravity=GRAVITY_M_S2, time_step_s=dt).solve(
        car, guideway, speed_m_per_s=SPEED, run_in_m=1.0, duration_s=duration,
        irregularity=CamberProfile(span_length_m=25.0, camber_m=0.002),
    )  # fmt: skip
    h = linear.history
    assert h is not None
    t_lin, t_nl = h["time"].values, run.result["time"].values
    at = np.searchsorted(t_lin, t_nl - 1e-9 * dt)  # the linear history also has kink samples
    np.testing.assert_allclose(t_lin[at], t_nl, atol=1e-6 * dt)
    pairs = [
        (run.result["deflection_m"].values, h["deflection"].values[at]),
        (run.result["body_acceleration_m_s2"].values[:, 0], h["acceleration"].values[at, 0]),
        (run.result["body_displacement_m"].values[:, 0], np.ravel(h["heave"].values[at])),
    ]
    for mine, ref in pairs:
        assert np.max(np.abs(ref)) > 0.0
        assert np.max(np.abs(mine - ref)) <= 1e-9 * np.max(np.abs(ref))
    assert float(run.result["deflection_m"].max()) > 0.005  # a real crossing (above y*)


def ems_car(**kw: float) -> MagnetCar:
    s = EmsSuspension.from_design(nmi92_flex_design("IV", 3.5), sprung_mass_kg=0.375 * MASS,
                                  magnet=MAGNET, nominal_gap_m=0.01, voltage_limit_v=400.0,
                                  **kw)  # fmt: skip
    return MagnetCar(suspensions=(s, s), positions_m=(5.0, -5.0),
                     pitch_inertia_kg_m2=0.75 * 1_453_680.0)  # fmt: skip


def _peaks(ds: xr.Dataset, flexible: bool = True) -> dict[str, float]:
    gap = ds["gap_m"] - ds["nominal_gap_m"]
    current = ds["current_a"] - ds["current_a"].isel(time=0)
    peaks = {
        "gap": float(abs(gap).max()), "current": float(abs(current).max()),
        "acceleration": float(abs(ds["body_acceleration_m_s2"]).max()),
    }  # fmt: skip
    if flexible:
        peaks["deflection"] = float(ds["deflection_m"].max())
    return peaks


def test_nonlinear_ems_car_on_spans_agrees_with_the_radau_reference() -> None:
    """Two-magnet Model IV car (400 V amplifier, 1 kHz current loop, zeta_a 0.25) over two
    cambered spans: the coupled nonlinear path (default step) and the independent scipy
    Radau path (rtol 1e-7) agree within 1e-3 of each peak (gap, current, body acceleration,
    midspan deflection), and their gap, acceleration and deflection histories within 1e-3
    of the peak at every output sample."""
    guideway = spans(ems_car().sprung_mass_kg * 4 / 3 * GRAVITY_M_S2, 2)
    kw = {"speed_m_per_s": SPEED, "guideway": guideway, "duration_s": 0.45,
          "output_step_s": 5e-4}  # fmt: skip
    camber = CamberProfile(span_length_m=25.0, camber_m=0.002)
    radau = simulate_magnet_train([ems_car()], camber, solver="radau", **kw).result
    coupled = simulate_magnet_train([ems_car()], camber, **kw).result  # auto: coupled
    assert coupled.attrs["solver"] == "coupled"
    assert radau.attrs["solver"] == "radau"
    assert coupled.attrs["time_step_s"] <= 1.0 / (2 * np.pi * 1000.0)
    p_ref, p_new = _peaks(radau), _peaks(coupled)
    for key, ref in p_ref.items():
        assert ref > 0.0
        assert abs(p_new[key] - ref) <= 1e-3 * ref, key
    np.testing.assert_allclose(coupled["time"], radau["time"], atol=1e-9)
    for var in ("gap_m", "body_acceleration_m_s2", "deflection_m"):
        diff = np.max(np.abs(coupled[var].values - radau[var].values))
        scale = np.max(np.abs(radau[var].values - (0.01 if var == "gap_m" else 0.0)))
        assert diff <= 1e-3 * scale, var


def test_the_stiff_current_loop_is_stable_at_large_coupled_steps() -> None:
    """The 1 kHz current loop (pole at -6.3e3 1/s) stepped at 1 ms (h |lambda| = 6.3) and at
    2 ms: the implicit step stays stable and the peaks stay within 5 % of the reference."""
    guideway = spans(ems_car().sprung_mass_kg * 4 / 3 * GRAVITY_M_S2, 2)
    camber = CamberProfile(span_length_m=25.0, camber_m=0.002)
    kw = {"speed_m_per_s": SPEED, "guideway": guideway, "duration_s": 0.45}
    ref = _peaks(simulate_magnet_train([ems_car()], camber, solver="radau", **kw).result)
    for dt in (1e-3, 2e-3):
        run = simulate_magnet_train([ems_car()], camber, solver="coupled", time_step_s=dt,
                                    output_step_s=dt, **kw)  # fmt: skip
        assert not run.touchdown
        peaks = _peaks(run.result)
        for key in ("gap", "acceleration", "deflection"):
            assert abs(peaks[key] - ref[key]) <= 0.05 * ref[key], (dt, key)


def test_touchdown_on_spans_is_detected_and_stops_the_run() -> None:
    """A 4 mm step down at the first pier (the ems_touchdown example's car) on two flexible
    spans: the coupled path detects the touchdown in its record, stops there, and reports
    time, position, car and suspension; Radau's root-found event agrees within two steps
    (found: 0.0213054 vs 0.0213052 s, 1.663 m past the pier)."""
    s = EmsSuspension.from_design(
        nmi92_flex_design("IV", 3.5),
        sprung_mass_kg=0.75 * MASS,
        magnet=MAGNET,
        nominal_gap_m=0.01,
        voltage_limit_v=400.0,
    )
    guideway = spans(s.weight_n, 2)
    step = StepProfile(span_length_m=25.0, step_height_m=0.004, pattern=(-0.5, 0.5))
    cars = [MagnetCar(suspensions=(s,), name="lead")]
    kw = {"speed_m_per_s": SPEED, "guideway": guideway}
    coupled = simulate_magnet_train(cars, step, solver="coupled", **kw)
    radau = simulate_magnet_train(cars, step, solver="radau", **kw)
    assert coupled.touchdown
    assert radau.touchdown
    ev, ref = coupled.events.iloc[0], radau.events.iloc[0]
    assert len(coupled.events) == 1
    assert (ev["car"], ev["suspension"], ev["event"]) == ("lead", "s1", "touchdown")
    dt = coupled.result.attrs["time_step_s"]
    assert abs(ev["time_s"] - ref["time_s"]) <= 2 * dt
    assert abs(ev["position_m"] - ref["position_m"]) <= 2 * dt * SPEED
    assert ev["gap_m"] <= s.touchdown_clearance_m + 1e-12
    # the run stops there: its last sample is the touchdown, not the requested duration
    assert coupled.result.attrs["touchdown"] == 1
    assert float(coupled.result["time"][-1]) < coupled.result.attrs["requested_duration_s"]
    assert float(coupled.result["time"][-1]) >= ev["time_s"]
    assert float(coupled.result["gap_m"].isel(time=-1).min()) <= 0.0


def test_touchdown_watch_interpolates_a_crossing_and_takes_a_jump_as_it_is() -> None:
    watch = TouchdownWatch(np.array([0.0, 0.001]))
    assert watch.check(0.0, np.array([0.01, 0.01])) is None
    assert watch.check(1.0, np.array([0.004, 0.003])) is None
    event = watch.check(2.0, np.array([-0.004, 0.0025]))  # crosses 0 half way
    assert event is not None
    assert (event.contact, event.sample) == (0, 2)
    assert event.time_s == pytest.approx(1.5)
    assert event.gap_m == 0.0
    assert watch.check(3.0, np.array([0.01, 0.01])) is event  # the first one is kept
    jump = TouchdownWatch(np.array([0.0]))
    jump.check(1.0, np.array([0.004]))
    hit = jump.check(1.0, np.array([-0.002]))  # a kink's right limit at the same time
    assert hit is not None
    assert hit.time_s == 1.0
    assert hit.gap_m == -0.002


def test_magnet_force_is_a_nonlinear_force_and_bad_solver_input_is_refused() -> None:
    s = ems_car().suspensions[0]
    assert isinstance(s, EmsSuspension)
    guideway = spans(s.weight_n, 2)
    assert isinstance(MagnetForce(lambda *a: (0.0,) * 6, 1.0, 0.0, np.ones(2)), NonlinearForce)
    with pytest.raises(GuidewayValueError, match="solver"):
        simulate_magnet_train([ems_car()], None, speed_m_per_s=SPEED, guideway=guideway,
                              solver="euler")  # fmt: skip
    with pytest.raises(GuidewayValueError, match="time_step_s"):
        simulate_magnet_train([ems_car()], None, speed_m_per_s=SPEED, guideway=guideway,
                              time_step_s=-1e-4)  # fmt: skip


def test_rigid_guideway_runs_through_the_coupled_path_too() -> None:
    """No beam modes: the coupled path on a rigid guideway (solver="coupled") matches Radau
    on a harmonic (peaks within 1e-3) and finds the touchdown of the ems_touchdown example
    (a 4 mm pier step, 400 V) within two steps of Radau's."""
    s = EmsSuspension.from_design(nmi92_flex_design("IV", 3.5), sprung_mass_kg=0.75 * MASS,
                                  magnet=MAGNET, nominal_gap_m=0.01, voltage_limit_v=400.0)  # fmt: skip
    cars = [MagnetCar(suspensions=(s,))]
    wave = HarmonicProfile(amplitude_m=0.001, wavelength_m=25.0)
    kw = {"speed_m_per_s": SPEED, "duration_s": 0.5}
    runs = [simulate_magnet_train(cars, wave, solver=x, **kw).result for x in ("radau", "coupled")]
    for key, ref in _peaks(runs[0], flexible=False).items():
        assert abs(_peaks(runs[1], flexible=False)[key] - ref) <= 1e-3 * ref, key
    step = StepProfile(span_length_m=25.0, step_height_m=0.004)
    kw = {"speed_m_per_s": SPEED, "duration_s": 0.4}
    radau = simulate_magnet_train(cars, step, **kw)  # auto on a rigid guideway: Radau
    coupled = simulate_magnet_train(cars, step, solver="coupled", **kw)
    assert radau.result.attrs["solver"] == "radau"
    assert radau.touchdown
    assert coupled.touchdown
    dt = coupled.result.attrs["time_step_s"]
    assert abs(coupled.events["time_s"].iloc[0] - radau.events["time_s"].iloc[0]) <= 2 * dt


def test_eds_train_with_lag_on_spans_agrees_with_the_radau_reference() -> None:
    """Two cars, one on EDS with the eddy-current lag (Model III at 3.5 Hz, lambda 0.2 m)
    and one on EMS with integral action, 30 m apart on two cambered spans: every magnet
    state goes through the coupled path; peaks of gap deviation, body acceleration and
    midspan deflection, per car, within 1e-3 of Radau's."""
    design = SuspensionDesign(model=SuspensionModel.III, f_s_hz=1.0, zeta_s=0.25, f_u_hz=3.5,
                              zeta_u=0.1, mass_ratio=0.25)  # fmt: skip
    eds = EdsSuspension.from_design(design, sprung_mass_kg=0.75 * MASS,
                                    characteristic_speed_m_per_s=10.0, field_wavelength_m=0.2)  # fmt: skip
    ems = EmsSuspension.from_design(nmi92_flex_design("IV", 3.5), sprung_mass_kg=0.75 * MASS,
                                    magnet=MAGNET, nominal_gap_m=0.01, voltage_limit_v=400.0,
                                    integral_gain_a_per_m_s=2e3)  # fmt: skip
    cars = [MagnetCar(suspensions=(eds,), name="eds"),
            MagnetCar(suspensions=(ems,), offset_m=-30.0, name="ems")]  # fmt: skip
    kw = {"speed_m_per_s": SPEED, "guideway": spans(eds.weight_n, 2), "output_step_s": 5e-4}
    camber = CamberProfile(span_length_m=25.0, camber_m=0.002)
    radau = simulate_magnet_train(cars, camber, solver="radau", **kw).result
    coupled = simulate_magnet_train(cars, camber, **kw).result
    assert coupled.attrs["solver"] == "coupled"
    for var in ("gap_m", "body_acceleration_m_s2"):
        dim = "suspension" if var == "gap_m" else "car"
        ref = radau[var] - (radau["nominal_gap_m"] if var == "gap_m" else 0.0)
        new = coupled[var] - (coupled["nominal_gap_m"] if var == "gap_m" else 0.0)
        for label in ref[dim].values:
            peak = float(abs(ref.sel({dim: label})).max())
            assert peak > 0.0
            assert abs(float(abs(new.sel({dim: label})).max()) - peak) <= 1e-3 * peak, (var, label)
    peaks = radau["deflection_m"].max("time").values
    np.testing.assert_allclose(coupled["deflection_m"].max("time").values, peaks, rtol=1e-3)
    assert float(abs(coupled["drag_n"].sel(suspension="eds.s1")).min()) > 0.0  # EDS drag


def test_magnet_benchmark_runs_and_checks_agreement() -> None:
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_magnets.py"
    proc = subprocess.run([sys.executable, str(script), "--spans", "1"], capture_output=True,
                          text=True, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "ratio radau/coupled" in proc.stdout
