"""Benchmark: sweep throughput, per case and batched, with 1 and 2 local workers.

* a 2,000-case frequency-domain sweep (random roughness, two-suspension Model IV car with
  3.75 m pads: damping x speed) -- the issue's case;
* the same 2,000 cases on the one-dimensional (heave) Model IV car, where the batched
  solver is the exact closed-form one;
* a 200-case coupled time-domain sweep (the car on four flexible spans: damping x speed),
  which does not batch (each case is one coupled run).

Each frequency-domain sweep runs case by case in one process (the slow path: one
``evaluate_case`` per case, one transaction per case) and batched
(``guideway.io.sweep_cases.BATCHING``: cases that differ only in ``[suspension]`` are one
batched solve, committed in one transaction) on a pool of two processes, into fresh stores;
the two stores' metrics must agree to 1e-12 relative (checked here). Prints cases per second
(wall) and, for the batched runs, the CPU time per case of all processes (the sweep's own
process and its workers, ``os.times``), with the rate two otherwise idle cores would give
(2 / CPU per case): on a shared machine the wall rate measures the load as much as the
code. BLAS threads are pinned to one per process. The goal (>= 5,000 cases/s batched on 2
workers, wall) is printed as met or NOT met for the issue's case. A batched 2,000-case
sweep lasts about 0.3 s, so a single timing is at the mercy of the scheduler: each batched
sweep runs ``--repeat`` times (default 3; every rate is printed) and the fastest is kept,
as ``timeit`` does (the check of the metrics uses that run's store).

Run: ``python benchmarks/bench_sweeps.py [--small] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import tomllib
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import pandas as pd

from guideway.io.sweep_cases import BATCHING, evaluate_case
from guideway.studies.sweeps import Axis, Batching, ResultStore, SweepSpec, run_sweep

SUSPENSION = """
[suspension]
model = "IV"
f_s_hz = 1.0
zeta_s = 0.25
f_u_hz = 5.0
zeta_u = 0.25
zeta_a = 0.25
mass_ratio = 0.25
"""
OPERATION = """
[operation]
speed_m_per_s = 125.0
"""
# the pitch car: two suspensions with pads
BASE = (
    'name = "bench"\n'
    + SUSPENSION
    + """[vehicle]
sprung_mass_kg = 40380.0
suspension_positions_m = [10.0, -10.0]
pitch_inertia_kg_m2 = 1453680.0
pad_length_m = 3.75
"""
    + OPERATION
)
# a one-suspension (heave) car on random roughness: the closed-form batch path
HEAVE = (
    'name = "bench-heave"\n'
    + SUSPENSION
    + """[vehicle]
sprung_mass_kg = 40380.0
suspension_positions_m = [0.0]
"""
    + OPERATION
    + """[roughness]
coefficient_m = 6.1e-8
"""
)


def cpu_seconds() -> float:
    """CPU time of this process and of its finished child processes (the pool's workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(
    spec: SweepSpec, base: dict, executor: str, workers: int, batching: Batching | None
) -> tuple[float, pd.DataFrame, float]:
    """Wall time, the store's frame and the CPU time (all processes) of one sweep."""
    with tempfile.TemporaryDirectory() as tmp, ResultStore(Path(tmp) / "s.sqlite") as store:
        start, cpu = time.perf_counter(), cpu_seconds()
        summary = run_sweep(
            spec.cases(base), evaluate_case, store, executor=executor, workers=workers,
            batching=batching,
        )  # fmt: skip
        elapsed, cpu = time.perf_counter() - start, cpu_seconds() - cpu
        assert summary.done == spec.n_cases, summary
        frame = store.frame()
    return elapsed, frame, cpu


def same_metrics(a: pd.DataFrame, b: pd.DataFrame) -> float:
    """Largest relative difference of the metric columns (the frames in case order)."""
    cols = [c for c in a.columns if "." in c and c.split(".")[0] in ("random", "coupled")]
    assert list(a["key"]) == list(b["key"])
    assert cols
    x, y = a[cols].to_numpy(float), b[cols].to_numpy(float)
    return float(np.max(np.abs(y - x) / np.maximum(np.abs(x), 1e-300)))


def spec_of(n: int) -> SweepSpec:
    return SweepSpec(axes=(
        Axis("suspension.zeta_s", tuple(0.1 + 0.8 * i / (n // 10 - 1) for i in range(n // 10))),
        Axis("operation.speed_m_per_s", tuple(60.0 + 10.0 * i for i in range(10))),
    ))  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="200 and 20 cases (smoke test)")
    parser.add_argument("--repeat", type=int, default=3, help="batched runs; the fastest is kept")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error(f"--repeat must be a whole number >= 1, got {args.repeat}")
    n_freq, n_time = (200, 20) if args.small else (2000, 200)
    freq_base = tomllib.loads(BASE + "[roughness]\ncoefficient_m = 6.1e-8\n")
    heave_base = tomllib.loads(HEAVE)
    time_base = tomllib.loads(
        BASE + "[guideway]\ny_star_m = 0.01\nf_star_hz = 6.7\nn_beams = 4\nn_modes = 4\n"
    )
    goal_rate = goal_cpu_rate = None
    for label, base in (("pitch car, pads", freq_base), ("heave car", heave_base)):
        spec = spec_of(n_freq)
        slow, ref, _ = timed(spec, base, "serial", 1, None)
        timed(spec_of(200), base, "processes", 2, BATCHING)  # workers' compiled code cached
        runs = [timed(spec, base, "processes", 2, BATCHING) for _ in range(args.repeat)]
        fast, got, cpu = min(runs, key=lambda run: run[0])
        diff = same_metrics(ref, got)
        n = spec.n_cases
        goal_rate = n / fast if goal_rate is None else goal_rate
        goal_cpu_rate = 2 * n / cpu if goal_cpu_rate is None else goal_cpu_rate
        print(
            f"frequency-domain, {label:15s} {n:5d} cases: per case 1 worker {n / slow:8.1f} "
            f"cases/s; batched 2 workers {n / fast:8.1f} cases/s ({slow / fast:5.1f}x); "
            f"metrics differ by {diff:.1e}\n"
            f"    batched runs (best of {args.repeat} kept): "
            + ", ".join(f"{n / run[0]:.0f}" for run in runs)
            + " cases/s\n"
            f"    batched: {1e6 * cpu / n:6.1f} us CPU per case (all processes), "
            f"{2 * n / cpu:8.0f} cases/s on two idle cores"
        )
        if diff > 1e-12:
            raise SystemExit(f"results changed by batching ({label}): {diff:.2e} > 1e-12")
    spec = spec_of(n_time)
    one, ref, _ = timed(spec, time_base, "serial", 1, BATCHING)
    two, got, _ = timed(spec, time_base, "processes", 2, BATCHING)
    rates = f"1 worker {spec.n_cases / one:8.1f} cases/s, 2 workers {spec.n_cases / two:8.1f}"
    print(
        f"coupled time-domain        {spec.n_cases:5d} cases: {rates} cases/s, speed-up "
        f"{one / two:4.2f}x (not batched); metrics differ by {same_metrics(ref, got):.1e}"
    )
    met = "met" if goal_rate is not None and goal_rate >= 5000 else "NOT met"
    idle = "met" if goal_cpu_rate is not None and goal_cpu_rate >= 5000 else "NOT met"
    print(
        f"goal >= 5000 cases/s on 2 workers (issue's case, pitch car with pads): {met} in wall "
        f"time on this machine now; {idle} for two idle cores (from the CPU time per case)"
    )


if __name__ == "__main__":
    main()
