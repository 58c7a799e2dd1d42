"""Benchmark: the reference study's rigid-guideway tables against a research-grade reference
implementation, timed in the same run.

Times guideway's computation of the response tables 3.1-3.4 (random roughness), 4.1, 4.2,
4.4, 4.5, 4.7, 4.8 (span-periodic steps, ramps, camber) and the tolerance tables 4.3, 4.6,
4.9 -- what ``guideway reference --no-plots --only <table>`` computes for them, without
reading the published values or writing files -- and the same tables by
``reference_study.py`` (beside this file: vectorised numpy, dense-grid quadrature for the
random tables, exact periodic sums over 8,192 harmonics), checks that every value agrees
(1e-6 relative) and prints the time ratio per table and overall, and whether the issue's
goal (>= 5x) is met on these rigid-guideway tables.

Not covered: the flexible-guideway Section 5 (Figs. 5.1/5.2, Section 5.3, Table 5.3):
``--flex`` only times guideway's Section 5 (minutes) and says so, as no batched-RK4
reference of the coupled runs is written here.

Run: ``python benchmarks/bench_reference.py [--tables 3.1,4.1] [--flex]``
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from guideway.studies.reference import (
    PERIODIC_TABLES,
    RANDOM_TABLES,
    TOLERANCE_TABLES,
    response_table,
    run_reference_study,
    tolerance_table,
)
from reference_study import reference_table, reference_tolerance_table

GOAL = 5.0
TOLERANCE = 1e-6


def timed(fun):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fun()
    return out, time.process_time() - c0, time.perf_counter() - w0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    rigid = (*RANDOM_TABLES, *PERIODIC_TABLES, *TOLERANCE_TABLES)
    parser.add_argument("--tables", default=",".join(rigid))
    parser.add_argument("--flex", action="store_true", help="also time Section 5 (slow)")
    args = parser.parse_args()
    tables = [t.strip() for t in args.tables.split(",") if t.strip()]
    response_table(tables[0])  # warm-up: imports, the compiled kernel from its cache
    totals = np.zeros(4)  # guideway cpu, wall; reference cpu, wall
    worst = 0.0
    print(f"{'table':6s} {'rows':>5s} {'guideway s':>11s} {'reference s':>12s} {'ratio':>7s} "
          f"{'max rel diff':>13s}")  # fmt: skip
    for table in tables:
        ours_f, ref_f = (
            (tolerance_table, reference_tolerance_table)
            if table in TOLERANCE_TABLES
            else (response_table, reference_table)
        )
        ours, c1, w1 = timed(lambda t=table, f=ours_f: f(t))
        ref, c2, w2 = timed(lambda t=table, f=ref_f: f(t))
        a, b = ours["value"].to_numpy(float), ref["value"].to_numpy(float)
        diff = float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))
        worst = max(worst, diff)
        totals += (c1, w1, c2, w2)
        print(f"{table:6s} {len(a):5d} {c1:11.2f} {c2:12.2f} {c2 / c1:6.1f}x {diff:13.1e}")
    ratio = totals[2] / totals[0]
    print(
        f"total  CPU time: guideway {totals[0]:.2f} s, reference {totals[2]:.2f} s: "
        f"{ratio:.1f}x (wall {totals[1]:.2f} s vs {totals[3]:.2f} s: "
        f"{totals[3] / totals[1]:.1f}x)"
    )
    print(f"goal >= {GOAL:g}x on these tables: {'met' if ratio >= GOAL else 'NOT met'}")
    if args.flex:
        _, c, w = timed(lambda: run_reference_study(only=["5.1", "5.2", "5.3"]))
        print(f"Section 5 (Figs 5.1/5.2, 5.3, Table 5.3), guideway only: {c:.1f} s CPU, "
              f"{w:.1f} s wall (no reference implementation of the coupled runs here)")  # fmt: skip
    if worst > TOLERANCE:
        raise SystemExit(f"agreement check failed: {worst:.2e} > {TOLERANCE:g}")


if __name__ == "__main__":
    main()
