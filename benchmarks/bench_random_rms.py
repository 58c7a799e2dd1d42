"""Benchmark: batched RMS of 10^4 random Model IV one-dimensional designs.

Prints, in one run, the time per design of

* ``guideway``: ``RandomResponseSolver.solve_batch`` on a ``CarBatch`` built from the arrays
  of design variables (array assembly, closed-form poles and the exact partial-fraction
  band integral in a compiled loop, see ``guideway.solvers.small_kernels``), from the
  arrays to labelled RMS values; and, for comparison, ``solve`` on a list of ``Car``
  objects (the objects built beforehand, not timed);
* the baseline: ``scipy.integrate.quad`` per design and per output (acceleration, gap)
  over 0.1-80 Hz, with the modes' damped frequencies as break points, ``epsrel=1e-9``, on a
  lean closed-form integrand (a 2x2 complex solve per call),

checks that the batched values agree with the baseline to 1e-6 relative on the designs the
baseline ran and with the ``Car`` path to 1e-12, and prints the speed ratio. The baseline
runs on a random subset (it is slow); its per-design time is what is compared. Both are
timed with garbage collection off (as ``timeit`` does); the batched times are the best of
``--repeat`` runs (the baseline, 200 x 2 quad calls, is long enough to be steady).
``--million`` also times 10^6 designs through ``solve_batch`` (in chunks).

Run: ``python benchmarks/bench_random_rms.py [--designs 10000] [--baseline 200] [--million]``
"""

from __future__ import annotations

import argparse
import gc
import math
import time

import numpy as np
import xarray as xr
from scipy.integrate import quad

import guideway as gw
from guideway.models.equations import assemble


def random_arrays(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {
        "f_s_hz": rng.uniform(0.5, 1.5, n),
        "f_u_hz": rng.uniform(2.0, 8.0, n),
        "zeta_s": rng.uniform(0.05, 0.8, n),
        "zeta_u": rng.uniform(0.05, 0.8, n),
        "zeta_a": rng.uniform(0.05, 0.8, n),
        "mass_ratio": rng.uniform(0.1, 0.3, n),
    }


def random_designs(n: int, rng: np.random.Generator) -> list[gw.SuspensionDesign]:
    values = random_arrays(n, rng)
    return [
        gw.SuspensionDesign(
            model=gw.SuspensionModel.IV, **{k: float(a[i]) for k, a in values.items()}
        )
        for i in range(n)
    ]


def timed(fun, repeat: int):
    """Best CPU time and best wall time of ``repeat`` calls with garbage collection off, and
    the last result. Both sides run on one thread; CPU time (``time.process_time``, all
    threads of this process) is what the ratio uses, as on a shared machine wall time also
    counts the time spent waiting for a core; the wall ratio is printed beside it."""
    gc.collect()
    gc.disable()
    try:
        cpu, wall = [], []
        for _ in range(repeat):
            c0, w0 = time.process_time(), time.perf_counter()
            result = fun()
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - w0)
    finally:
        gc.enable()
    return (min(cpu), min(wall)), result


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
    parser.add_argument("--repeat", type=int, default=5, help="batched runs; the best is kept")
    parser.add_argument("--million", action="store_true", help="also time 10^6 designs")
    args = parser.parse_args()
    rng = np.random.default_rng(2026)
    values = random_arrays(args.designs, rng)
    roughness, speed = gw.NMI92_ROUGHNESS, 125.0
    solver = gw.RandomResponseSolver(band_hz=(0.1, 80.0))
    template = gw.Car.heave_model(
        design=gw.SuspensionDesign(model="IV", f_s_hz=1.0, f_u_hz=5.0, mass_ratio=0.2),
        sprung_mass=40_000.0,
    )
    cars = [
        gw.Car.heave_model(
            design=gw.SuspensionDesign(model="IV", **{k: float(a[i]) for k, a in values.items()}),
            sprung_mass=40_000.0,
        )
        for i in range(args.designs)
    ]

    def batched() -> xr.Dataset:
        designs = gw.CarBatch.from_designs(template, **values)
        return solver.solve_batch(designs, speed_m_per_s=speed, roughness=roughness)

    batched()  # warm-up (lazy imports, the compiled kernel loaded from its cache)
    solver.solve(cars[:8], speed_m_per_s=speed, roughness=roughness)
    quad_rms(cars[0], roughness, speed)
    t_batch, rms = timed(batched, args.repeat)
    t_cars, result = timed(
        lambda: solver.solve(cars, speed_m_per_s=speed, roughness=roughness), args.repeat
    )
    acc = rms.acceleration.isel(point=0).values
    gap = rms.gap.isel(suspension=0).values
    same = max(
        np.max(np.abs(acc / result.rms.acceleration.isel(point=0).values - 1)),
        np.max(np.abs(gap / result.rms.gap.isel(suspension=0).values - 1)),
    )
    methods = set(rms.method.values)

    subset = rng.choice(args.designs, size=min(args.baseline, args.designs), replace=False)
    t_quad, ref = timed(lambda: np.array([quad_rms(cars[i], roughness, speed) for i in subset]), 1)

    err_acc = np.max(np.abs(acc[subset] / ref[:, 0] - 1))
    err_gap = np.max(np.abs(gap[subset] / ref[:, 1] - 1))
    n_ref = len(subset)
    print(
        f"designs: {args.designs} random Model IV one-dimensional "
        f"(methods used: {sorted(str(m) for m in methods)})"
    )
    rows = [
        (f"guideway solve_batch (CarBatch), best of {args.repeat}", t_batch, args.designs),
        (f"guideway solve (list of Car), best of {args.repeat}", t_cars, args.designs),
        (f"scipy quad per design, {n_ref} designs", t_quad, n_ref),
    ]
    print(f"{'':50s} {'CPU us/design':>14s} {'wall us/design':>15s}")
    for label, (cpu, wall), n in rows:
        print(f"{label:50s} {cpu / n * 1e6:14.2f} {wall / n * 1e6:15.2f}")
    print(
        f"max relative difference on the {n_ref} shared designs: "
        + f"acceleration {err_acc:.2e}, gap {err_gap:.2e}; CarBatch vs Car path {same:.1e}"
    )
    for what, (cpu, wall) in (("solve_batch", t_batch), ("solve on Cars", t_cars)):
        ratio = (t_quad[0] / n_ref) / (cpu / args.designs)
        ratio_wall = (t_quad[1] / n_ref) / (wall / args.designs)
        print(
            f"speed-up (time per design, quad / {what}): {ratio:,.0f}x CPU time "
            f"({ratio_wall:,.0f}x wall time)"
        )
    goal = (t_quad[0] / n_ref) / (t_batch[0] / args.designs)
    print(f"goal >= 3000x (solve_batch, CPU time): {'met' if goal >= 3000 else 'NOT met'}")
    if args.million:
        big = random_arrays(1_000_000, rng)
        (cpu, wall), rms_big = timed(
            lambda: solver.solve_batch(
                gw.CarBatch.from_designs(template, **big), speed_m_per_s=speed, roughness=roughness
            ),
            1,
        )
        print(
            f"10^6 designs through solve_batch (chunks of 2,500): {cpu:.2f} s CPU, {wall:.2f} s "
            f"wall, methods {sorted(str(m) for m in set(rms_big.method.values))}"
        )
    if max(err_acc, err_gap) > 1e-6 or same > 1e-12:
        raise SystemExit("accuracy check failed: schemes differ by more than 1e-6 (1e-12)")


if __name__ == "__main__":
    main()
