"""Benchmark: batched RMS of 10^4 random Model IV one-dimensional designs.

Prints, in one run, the time per design of

* ``guideway``: one batched ``RandomResponseSolver.solve`` over all designs (assembly,
  eigen-decomposition and the exact partial-fraction band integral, see
  ``guideway.solvers.quadrature``), from ``Car`` objects to labelled RMS values;
* the baseline: ``scipy.integrate.quad`` per design and per output (acceleration, gap)
  over 0.1-80 Hz, with the modes' damped frequencies as break points, ``epsrel=1e-9``, on a
  lean closed-form integrand (a 2x2 complex solve per call),

checks that both agree to 1e-6 relative on the designs the baseline ran, and prints the
speed ratio. The baseline runs on a random subset (it is slow); its per-design time is
what is compared. Both are timed with garbage collection off (as ``timeit`` does); the
batched time is the best of ``--repeat`` runs (the baseline, 200 x 2 quad calls, is long
enough to be steady).

Run: ``python benchmarks/bench_random_rms.py [--designs 10000] [--baseline 200]``
"""

from __future__ import annotations

import argparse
import gc
import math
import time

import numpy as np
from scipy.integrate import quad

import guideway as gw
from guideway.models.equations import assemble


def random_designs(n: int, rng: np.random.Generator) -> list[gw.SuspensionDesign]:
    return [
        gw.SuspensionDesign(
            model=gw.SuspensionModel.IV,
            f_s_hz=float(rng.uniform(0.5, 1.5)),
            f_u_hz=float(rng.uniform(2.0, 8.0)),
            zeta_s=float(rng.uniform(0.05, 0.8)),
            zeta_u=float(rng.uniform(0.05, 0.8)),
            zeta_a=float(rng.uniform(0.05, 0.8)),
            mass_ratio=float(rng.uniform(0.1, 0.3)),
        )
        for _ in range(n)
    ]


def quad_rms(car: gw.Car, roughness: gw.RandomRoughness, speed: float) -> tuple[float, float]:
    model = assemble(car)
    m, c, k = model.mass[0], model.damping[0], model.stiffness[0]
    kg, cg = model.input_stiffness[0][:, 0], model.input_damping[0][:, 0]
    poles = np.linalg.eigvals(model.state_matrix()[0])
    points = sorted(
        {abs(p.imag) / (2 * np.pi) for p in poles if 0.1 < abs(p.imag) / (2 * np.pi) < 80}
    )

    def response(f: float) -> np.ndarray:
        w = 2 * math.pi * f
        return np.linalg.solve(k - w * w * m + 1j * w * c, kg + 1j * w * cg)

    def acc(f: float) -> float:
        w = 2 * math.pi * f
        return abs(w * w * response(f)[0]) ** 2 * roughness.roughness_coefficient * speed / f**2

    def gap(f: float) -> float:
        return abs(response(f)[1] - 1.0) ** 2 * roughness.roughness_coefficient * speed / f**2

    kw = dict(points=points, limit=500, epsrel=1e-9, epsabs=0.0)
    return math.sqrt(quad(acc, 0.1, 80.0, **kw)[0]), math.sqrt(quad(gap, 0.1, 80.0, **kw)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=10_000)
    parser.add_argument("--baseline", type=int, default=200, help="designs run through quad")
    parser.add_argument("--repeat", type=int, default=3, help="batched runs; the best is kept")
    args = parser.parse_args()
    rng = np.random.default_rng(2026)
    designs = random_designs(args.designs, rng)
    roughness, speed = gw.NMI92_ROUGHNESS, 125.0
    solver = gw.RandomResponseSolver(band_hz=(0.1, 80.0))

    cars = [gw.Car.heave_model(design=d, sprung_mass=40_000.0) for d in designs]
    solver.solve(cars[:8], speed_m_per_s=speed, roughness=roughness)  # warm-up (lazy imports)
    quad_rms(cars[0], roughness, speed)
    # like timeit: garbage collection off while timing, the best of --repeat runs
    gc.collect()
    gc.disable()
    try:
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            result = solver.solve(cars, speed_m_per_s=speed, roughness=roughness)
            times.append(time.perf_counter() - t0)
    finally:
        gc.enable()
    t_batch = min(times)
    acc = result.rms.acceleration.isel(point=0).values
    gap = result.rms.gap.isel(suspension=0).values
    methods = set(result.method)

    subset = rng.choice(args.designs, size=min(args.baseline, args.designs), replace=False)
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        ref = np.array([quad_rms(cars[i], roughness, speed) for i in subset])
        t_quad = time.perf_counter() - t0
    finally:
        gc.enable()

    err_acc = np.max(np.abs(acc[subset] / ref[:, 0] - 1))
    err_gap = np.max(np.abs(gap[subset] / ref[:, 1] - 1))
    per_batch = t_batch / args.designs
    per_quad = t_quad / len(subset)
    print(
        f"designs: {args.designs} random Model IV one-dimensional (methods used: {sorted(methods)})"
    )
    print(
        f"guideway batched  : {t_batch:8.3f} s total, {per_batch * 1e6:9.2f} us/design "
        f"(best of {args.repeat})"
    )
    print(f"scipy quad/design : {t_quad:8.3f} s for {len(subset)}, {per_quad * 1e6:9.2f} us/design")
    print(
        f"max relative difference on the {len(subset)} shared designs: "
        + f"acceleration {err_acc:.2e}, gap {err_gap:.2e}"
    )
    print(f"speed-up (time per design, quad / batched): {per_quad / per_batch:,.0f}x")
    if max(err_acc, err_gap) > 1e-6:
        raise SystemExit("accuracy check failed: schemes differ by more than 1e-6")


if __name__ == "__main__":
    main()
