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

Section 5 (flexible guideway; skipped with ``--rigid-only``): Figs. 5.1/5.2 (pressure
loads), Section 5.3 (48 train runs) and Table 5.3 (the span design) by guideway
(``studies.flexible``, one process) and by ``reference_coupled.py`` (batched RK4 in numpy
at guideway's study step, the same settling criterion and span-design search, one
process; the time of its RK4 stability checks left out), every value compared
(figures 1e-4, train runs 1e-3, Table 5.3 ``y*`` 3e-3: the search's own tolerance is 2e-3),
time ratios per part, for Section 5 and for the whole study, and whether the issue's goal
(>= 5x for the whole study) is met. ``--quick``: a subset of Section 5 (figures on 2 x 6
points, 4 train runs, one Table 5.3 row) to check the machinery in a minute or two.

Run: ``python benchmarks/bench_reference.py [--tables 3.1,4.1] [--rigid-only] [--quick]``
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from guideway.studies.flexible import (
    FLEX_CASES,
    LP_OVER_LS,
    VC_GRID,
    pressure_figure,
    run_train,
    section_5_3,
    section_5_3_cases,
    span_design,
)
from guideway.studies.reference import (
    PERIODIC_TABLES,
    RANDOM_TABLES,
    TOLERANCE_TABLES,
    response_table,
    tolerance_table,
)
from reference_coupled import STEPS, TrainCase, run_trains
from reference_coupled import pressure_figure as reference_pressure_figure
from reference_coupled import span_design as reference_span_design
from reference_study import reference_table, reference_tolerance_table

GOAL = 5.0
TOLERANCE = 1e-6
#: agreement checks of Section 5 (relative): figures, train runs, Table 5.3 y*
FLEX_TOLERANCE = {"5.1": 1e-4, "5.2": 1e-4, "5.3": 1e-3, "t5.3": 3e-3}
TRAIN_COLUMNS = ("max_midspan_deflection_over_ystar", "acc_rms_g_center", "acc_rms_g_front",
                 "acc_rms_g_rear", "gap_rms_m")  # fmt: skip


def timed(fun):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fun()
    return out, time.process_time() - c0, time.perf_counter() - w0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    rigid = (*RANDOM_TABLES, *PERIODIC_TABLES, *TOLERANCE_TABLES)
    parser.add_argument("--tables", default=",".join(rigid))
    parser.add_argument("--rigid-only", action="store_true", help="skip Section 5 (minutes)")
    parser.add_argument("--quick", action="store_true", help="a subset of Section 5")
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
    if worst > TOLERANCE:
        raise SystemExit(f"agreement check failed: {worst:.2e} > {TOLERANCE:g}")
    if args.rigid_only:
        return
    # warm-up: numba compiles the coupled and moving-load kernels on the first call of a
    # machine (~30 s, then cached on disk); a steady-state timing leaves that out
    run_train("II", 3.5, "single", 1, 0.01, max_settling_spans=4, on_unsettled="flag")
    pressure_figure("single", lp_over_ls=(1.0,), crossing_frequency_ratios=(1.0,), workers=1)
    flex = np.zeros(4)
    failed = []
    for part, (ours_f, ref_f, compare) in _flex_parts(args.quick).items():
        ours, c1, w1 = timed(ours_f)
        check0 = STEPS["check_cpu_s"]
        ref, c2, w2 = timed(ref_f)
        c2, w2 = c2 - (STEPS["check_cpu_s"] - check0), w2 - (STEPS["check_cpu_s"] - check0)
        diff = compare(ours, ref)
        flex += (c1, w1, c2, w2)
        print(f"{part:6s} {'':5s} {c1:11.2f} {c2:12.2f} {c2 / c1:6.1f}x {diff:13.1e}")
        if not diff <= FLEX_TOLERANCE[part]:
            failed.append(f"{part}: {diff:.2e} > {FLEX_TOLERANCE[part]:g}")
    print(
        f"reference train runs: {STEPS['cases']} (a batch at the finest of its cases' study "
        f"steps), {STEPS['stability_limited']} needed the largest RK4-stable step instead; "
        f"its stability checks ({STEPS['check_cpu_s']:.2f} s CPU) left out of its time"
    )
    print(f"Section 5{' (quick subset)' if args.quick else ''} CPU time: guideway "
          f"{flex[0]:.2f} s, reference {flex[2]:.2f} s: {flex[2] / flex[0]:.1f}x (wall "
          f"{flex[1]:.2f} s vs {flex[3]:.2f} s: {flex[3] / flex[1]:.1f}x)")  # fmt: skip
    whole = totals + flex
    whole_ratio = whole[2] / whole[0]
    print(f"whole study{' (quick subset of Section 5)' if args.quick else ''} CPU time: "
          f"guideway {whole[0]:.2f} s, reference {whole[2]:.2f} s: {whole_ratio:.1f}x (wall "
          f"{whole[1]:.2f} s vs {whole[3]:.2f} s: {whole[3] / whole[1]:.1f}x)")  # fmt: skip
    print(f"goal >= {GOAL:g}x on the whole study: {'met' if whole_ratio >= GOAL else 'NOT met'}")
    if failed:
        raise SystemExit("Section 5 agreement check failed: " + "; ".join(failed))


def _flex_parts(quick: bool) -> dict[str, tuple[Any, Any, Any]]:
    """Section 5's parts: (guideway, reference, max relative difference) each."""
    lps, vcs = ((1.0, 3.0), VC_GRID[::7]) if quick else (LP_OVER_LS, VC_GRID)
    trains = section_5_3_cases()
    rows = [(m, f, s) for m, f in FLEX_CASES for s in ("single", "double")]
    if quick:
        trains, rows = trains[:4], rows[:1]

    def figure(span_type: str) -> tuple[Any, Any, Any]:
        return (
            lambda: pressure_figure(span_type, lp_over_ls=lps, crossing_frequency_ratios=vcs,
                                    workers=1)["max_midspan_deflection_over_ystar"].to_numpy(),
            lambda: reference_pressure_figure(span_type, lps, vcs),
            lambda a, b: float(np.max(np.abs(a / b - 1.0))),
        )  # fmt: skip

    def trains_diff(ours: Any, ref: Any) -> float:
        a = ours[list(TRAIN_COLUMNS)].to_numpy(float)
        b = np.array([[r[c] for c in TRAIN_COLUMNS] for r in ref])
        return float(np.max(np.abs(a / b - 1.0)))

    def design_diff(ours: Any, ref: Any) -> float:
        a = np.concatenate([d[["y_star_cm", "gap_rms_over_ystar"]].to_numpy(float) for d in ours])
        b = np.array([v for r in ref for v in r], dtype=float)
        if not np.array_equal(np.isnan(a), np.isnan(b)):
            return math.inf
        ok = ~np.isnan(a)
        return float(np.max(np.abs(a[ok] / b[ok] - 1.0))) if ok.any() else 0.0

    return {
        "5.1": figure("single"),
        "5.2": figure("double"),
        "5.3": (lambda: section_5_3(cases=trains, workers=1),
                lambda: run_trains([TrainCase(*c) for c in trains]), trains_diff),
        "t5.3": (lambda: [span_design(*r, workers=1) for r in rows],
                 lambda: [reference_span_design(*r) for r in rows], design_diff),
    }  # fmt: skip


if __name__ == "__main__":
    main()
