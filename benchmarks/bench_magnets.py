"""Benchmark: a nonlinear magnet run on flexible spans by the coupled solver's nonlinear
step (``solver="coupled"``) against the scipy Radau reference (``solver="radau"``).

Case: the two-magnet Model IV car of ``examples/ems_car_on_spans.toml`` (EMS, 10 mm gap,
400 V, 1 kHz current loop) over ``--spans`` cambered 25 m spans (y* = 0.5 cm, f* = 9.4 Hz,
``--modes`` modes each) at 125 m/s. Printed: both times, the ratio, and the relative
differences of the peaks (gap deviation, current deviation, body acceleration, midspan
deflection), which must agree within 1e-3. Both are timed after a short warm-up run of each.

Run: ``python benchmarks/bench_magnets.py [--spans 4] [--modes 2]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.magnets import GRAVITY_M_S2, EmsMagnet, EmsSuspension
from guideway.models.parameter_sets import nmi92_flex_design
from guideway.models.span_profiles import CamberProfile
from guideway.solvers.magnet_time_domain import MagnetCar, simulate_magnet_train

MASS = 53_840.0
SPEED = 125.0


def case(n_spans: int, n_modes: int) -> tuple[MagnetCar, Guideway]:
    s = EmsSuspension.from_design(
        nmi92_flex_design("IV", 3.5), sprung_mass_kg=0.375 * MASS,
        magnet=EmsMagnet(force_constant_n_m2_per_a2=0.0211, resistance_ohm=1.0),
        nominal_gap_m=0.01, voltage_limit_v=400.0,
    )  # fmt: skip
    car = MagnetCar(suspensions=(s, s), positions_m=(5.0, -5.0),
                    pitch_inertia_kg_m2=0.75 * 1_453_680.0)  # fmt: skip
    span = Span.from_scales(span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4,
                            vehicle_weight_n=car.sprung_mass_kg * 4 / 3 * GRAVITY_M_S2)  # fmt: skip
    return car, Guideway(beam=ContinuousBeam(span=span, n_modes=n_modes), n_beams=n_spans)


def peaks(ds) -> dict[str, float]:  # type: ignore[no-untyped-def]
    return {
        "gap deviation": float(abs(ds["gap_m"] - ds["nominal_gap_m"]).max()),
        "current deviation": float(abs(ds["current_a"] - ds["current_a"].isel(time=0)).max()),
        "body acceleration": float(abs(ds["body_acceleration_m_s2"]).max()),
        "midspan deflection": float(ds["deflection_m"].max()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spans", type=int, default=4)
    parser.add_argument("--modes", type=int, default=2)
    args = parser.parse_args()
    car, guideway = case(args.spans, args.modes)
    camber = CamberProfile(span_length_m=25.0, camber_m=0.002)
    runs, times = {}, {}
    for solver in ("radau", "coupled"):
        simulate_magnet_train([car], camber, speed_m_per_s=SPEED, guideway=guideway,
                              duration_s=0.02, solver=solver)  # fmt: skip
        t0 = time.perf_counter()
        runs[solver] = simulate_magnet_train(
            [car], camber, speed_m_per_s=SPEED, guideway=guideway, solver=solver
        ).result
        times[solver] = time.perf_counter() - t0
    step = runs["coupled"].attrs["time_step_s"]
    print(f"{args.spans} spans x {args.modes} modes, {runs['coupled'].attrs['end_time_s']:.3f} s "
          f"simulated; coupled step {step * 1e3:.4f} ms")  # fmt: skip
    print(f"radau   {times['radau']:8.2f} s")
    ratio = times["radau"] / times["coupled"]
    print(f"coupled {times['coupled']:8.2f} s   ratio radau/coupled {ratio:.2f}")
    worst = 0.0
    ref, new = peaks(runs["radau"]), peaks(runs["coupled"])
    for key, value in ref.items():
        rel = abs(new[key] - value) / value
        worst = max(worst, rel)
        print(f"  {key:20s} radau {value:.6g}  coupled {new[key]:.6g}  rel diff {rel:.2e}")
    if not (np.isfinite(worst) and worst <= 1e-3):
        raise SystemExit(f"peaks differ by {worst:.2e} (> 1e-3)")


if __name__ == "__main__":
    main()
