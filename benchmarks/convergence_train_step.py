"""Convergence of the flexible study's train runs in the time step: the study step
(``guideway.studies.flexible.train_time_step``) against the coupled solver's contract step.

Cases: every Section 5.3 run (the three (model, f_u) of Table 5.2 x single / two-span
beams x 1 / 3 cars x the four Table 5.2 spans) and both ends of the Table 5.3 ``y*`` range
(0.25 and 2.5 cm, three cars, ``f*`` from the study's beam mass). Each case is first run at
the contract step (``time_step="contract"``: the solver's default, its accuracy contract
for histories) with the settling searched; then, at that run's ``settled_spans`` (the SAME
guideway period: the settled values otherwise carry the settling criterion's own noise,
~1e-3), at the contract step again and at the candidate steps:

* ``study``: the study rule (1/40 of the vehicle's fastest pole's period, 1/100 of the
  second beam mode's, at most 1/200 of a span crossing);
* ``study x2``: half the study's steps per span (rounded up; the margin);
* ``span/20``: 1/20 of a span crossing (a much coarser step: shows the comparison can fail).

Printed: steps per span and the largest relative difference from the contract step over
every reported column (``max_midspan_deflection_over_ystar``, ``acc_rms_g_center``,
``acc_rms_g_front``, ``acc_rms_g_rear``, ``gap_rms_m``), per group of cases (model, f_u,
span type, cars) and overall per column; the searched-vs-fixed contract runs' difference
(the same period, a shorter chain: ~1e-15); CPU time per step choice. One process.

Run: ``python benchmarks/convergence_train_step.py [--quick]``  (~5 min CPU; --quick: the
Model IV cases only)
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Sequence
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.parameter_sets import (
    NMI92_FLEX_SPAN_M,
    NMI92_FLEX_SPANS,
    nmi92_flex_car,
    nmi92_flex_design,
)
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledSolver
from guideway.studies.flexible import (
    FLEX_CASES,
    SPAN_DESIGN_GRID_M,
    SPEED,
    G,
    run_train,
    run_trains,
    span_for,
    train_time_step,
)

COLUMNS = ("max_midspan_deflection_over_ystar", "acc_rms_g_center", "acc_rms_g_front",
           "acc_rms_g_rear", "gap_rms_m")  # fmt: skip
SHORT = ("defl", "centre", "front", "rear", "gap")
CANDIDATES = ("study", "study x2", "span/20")


def cases(quick: bool) -> list[tuple[Any, ...]]:
    """Section 5.3's runs, then the Table 5.3 range's ends (three cars)."""
    out: list[tuple[Any, ...]] = [
        (model, f_u, span_type, cars, y_star, f_star)
        for model, f_u in FLEX_CASES
        for span_type in ("single", "double")
        for cars in (1, 3)
        for y_star, f_star in NMI92_FLEX_SPANS
    ]
    ends = (min(SPAN_DESIGN_GRID_M), max(SPAN_DESIGN_GRID_M))
    out += [
        (model, f_u, span_type, 3, y_star, None)
        for model, f_u in FLEX_CASES
        for span_type in ("single", "double")
        for y_star in ends
    ]
    return [c for c in out if c[0] == "IV"] if quick else out


def study_step(case: Sequence[Any], contract: bool = False) -> float:
    """The study step [s] of ``case`` (``contract``: the contract step, before it is made a
    whole number per span)."""
    model, f_u, span_type, cars, y_star, f_star = case
    n_spans, n_modes = (1, 6) if span_type == "single" else (2, 12)
    beam = ContinuousBeam(span=span_for(y_star, f_star), n_spans=n_spans, n_modes=n_modes)
    train = Train.of_identical_cars(nmi92_flex_car(nmi92_flex_design(model, f_u)), cars,
                                    NMI92_FLEX_SPAN_M)  # fmt: skip
    guideway = Guideway(beam=beam, n_beams=4)
    if contract:
        solver = CoupledSolver(standard_gravity=G, store_history=False)
        return solver.time_step(train, guideway, speed_m_per_s=SPEED)
    return train_time_step(train, guideway, speed_m_per_s=SPEED)


def candidate_step(name: str, case: Sequence[Any]) -> str | float:
    """The ``time_step`` of ``run_train`` for a candidate (a float ``span_s / (n - 0.5)``
    is made exactly ``n`` steps per span)."""
    span_s = NMI92_FLEX_SPAN_M / SPEED
    if name == "study x2":
        return span_s / (math.ceil(round(span_s / study_step(case)) / 2) - 0.5)
    return {"study": "study", "span/20": span_s / 19.5, "contract": "contract"}[name]


def values(run: Any) -> np.ndarray:
    return np.array([getattr(run, c) for c in COLUMNS])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the Model IV cases only")
    args = parser.parse_args()
    todo = cases(args.quick)
    span_s = NMI92_FLEX_SPAN_M / SPEED
    c0 = time.process_time()
    searched = run_trains(todo, time_step="contract")
    cpu = {"contract (searched)": time.process_time() - c0}
    print(
        f"{len(todo)} cases; contract runs (settling searched): {cpu['contract (searched)']:.1f} s"
    )
    rel: dict[str, np.ndarray] = {}
    steps: dict[str, list[int]] = {}
    fixed_vs_searched = 0.0
    for name in ("contract", *CANDIDATES):
        c0 = time.process_time()
        got, n = [], []
        for case, ref in zip(todo, searched, strict=True):
            step = candidate_step(name, case)
            run = run_train(*case, settling_spans=int(ref.settled_spans), time_step=step)
            got.append(values(run))
            dt = study_step(case, contract=step == "contract") if isinstance(step, str) else step
            n.append(round(span_s / dt) if step == "study" else math.ceil(span_s / dt))
        cpu[name] = time.process_time() - c0
        if name == "contract":
            fixed = np.array(got)
            fixed_vs_searched = float(
                np.max(np.abs(fixed / np.array([values(r) for r in searched]) - 1))
            )
        rel[name] = np.abs(np.array(got) / fixed - 1.0)
        steps[name] = n
        print(f"{name}: {cpu[name]:.1f} s CPU", flush=True)
    report(todo, rel, steps, searched, fixed_vs_searched, cpu)


def report(
    todo: Sequence[Any], rel: dict[str, np.ndarray], steps: dict[str, list[int]],
    searched: Sequence[Any], fixed_vs_searched: float, cpu: dict[str, float],
) -> None:  # fmt: skip
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, c in enumerate(todo):
        key = (*c[:4], "Table 5.3 ends" if c[5] is None else "Table 5.2 spans")
        groups.setdefault(key, []).append(i)
    head = " | ".join(f"{name}: steps/span, worst rel. diff" for name in CANDIDATES)
    print(f"\n| model | f_u [Hz] | span | cars | spans | settled spans | contract steps/span "
          f"| {head} |")  # fmt: skip
    print("|---|---|---|---|---|---|---|" + "---|" * len(CANDIDATES))
    for key, idx in groups.items():
        settled = sorted({int(searched[i].settled_spans) for i in idx})
        n = [steps["contract"][i] for i in idx]
        cells = [f"{min(n)}-{max(n)}"]
        for name in CANDIDATES:
            n = [steps[name][i] for i in idx]
            cells.append(f"{min(n)}-{max(n)}, {rel[name][idx].max():.1e}")
        print(f"| {key[0]} | {key[1]:g} | {key[2]} | {key[3]} | {key[4]} | "
              f"{','.join(map(str, settled))} | " + " | ".join(cells) + " |")  # fmt: skip
    print("\nworst relative difference from the contract step, per column (all cases):")
    print("| step | " + " | ".join(SHORT) + " | all | CPU [s] |")
    print("|---|" + "---|" * (len(SHORT) + 2))
    for name in ("contract", *CANDIDATES):
        worst = rel[name].max(axis=0)
        print(f"| {name} | " + " | ".join(f"{w:.1e}" for w in worst)
              + f" | {worst.max():.1e} | {cpu[name]:.1f} |")  # fmt: skip
    print(
        f"\ncontract step, settling searched vs fixed at its settled spans: {fixed_vs_searched:.1e}"
    )


if __name__ == "__main__":
    main()
