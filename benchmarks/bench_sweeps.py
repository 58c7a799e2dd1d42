"""Benchmark: sweep throughput with 1 and 2 local workers.

* a 2,000-case frequency-domain sweep (random roughness, two-suspension Model IV car:
  damping x speed),
* a 200-case coupled time-domain sweep (the car on four flexible spans: damping x speed),

each run once with one worker (in-process) and once with a pool of two processes, into
fresh stores. Prints cases per second and the 2-worker speed-up. BLAS threads are pinned to
one per process so that the comparison measures process parallelism.

Run: ``python benchmarks/bench_sweeps.py [--small]``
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

from guideway.io.sweep_cases import evaluate_case
from guideway.studies.sweeps import Axis, ResultStore, SweepSpec, run_sweep

BASE = """
name = "bench"
[suspension]
model = "IV"
f_s_hz = 1.0
zeta_s = 0.25
f_u_hz = 5.0
zeta_u = 0.25
zeta_a = 0.25
mass_ratio = 0.25
[vehicle]
sprung_mass_kg = 40380.0
suspension_positions_m = [10.0, -10.0]
pitch_inertia_kg_m2 = 1453680.0
pad_length_m = 3.75
[operation]
speed_m_per_s = 125.0
"""


def timed(spec: SweepSpec, base: dict, executor: str, workers: int) -> float:
    with tempfile.TemporaryDirectory() as tmp, ResultStore(Path(tmp) / "s.sqlite") as store:
        start = time.perf_counter()
        summary = run_sweep(
            spec.cases(base), evaluate_case, store, executor=executor, workers=workers
        )
        elapsed = time.perf_counter() - start
        assert summary.done == spec.n_cases, summary
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="200 and 20 cases (smoke test)")
    args = parser.parse_args()
    n_freq, n_time = (200, 20) if args.small else (2000, 200)
    freq_base = tomllib.loads(BASE + "[roughness]\ncoefficient_m = 6.1e-8\n")
    time_base = tomllib.loads(
        BASE + "[guideway]\ny_star_m = 0.01\nf_star_hz = 6.7\nn_beams = 4\nn_modes = 4\n"
    )
    for label, base, n in (
        ("frequency-domain", freq_base, n_freq),
        ("coupled time-domain", time_base, n_time),
    ):
        spec = SweepSpec(axes=(
            Axis("suspension.zeta_s", tuple(0.1 + 0.8 * i / (n // 10 - 1) for i in range(n // 10))),
            Axis("operation.speed_m_per_s", tuple(60.0 + 10.0 * i for i in range(10))),
        ))  # fmt: skip
        one = timed(spec, base, "serial", 1)
        two = timed(spec, base, "processes", 2)
        rates = f"1 worker {spec.n_cases / one:8.1f} cases/s, 2 workers {spec.n_cases / two:8.1f}"
        print(f"{label:20s} {spec.n_cases:5d} cases: {rates} cases/s, speed-up {one / two:4.2f}x")


if __name__ == "__main__":
    main()
