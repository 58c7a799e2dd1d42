"""The flexible-guideway study [NMI92 §5]: pressure loads (Figs. 5.1, 5.2), vehicles and
trains on chains of spans (§5.3, Table 5.2) and span design (Table 5.3).

Conventions (docs/models.md §5): 25 m spans, modal damping 0.02, pads 3.75 m, the Table 5.2
car with six suspensions, trains of 25 m cars; RMS over one period of the guideway (the
repeating beam unit: one span for single spans, two spans for two-span continuous beams)
once the train is in the middle of a chain of spans, the settling checked against the
period before; the largest midspan deflection over those periods (the steady state). Runs
are independent, so they are spread over ``workers`` processes.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from guideway.errors import GuidewayValueError, check_positive
from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.parameter_sets import (
    NMI92_FLEX_BEAM_MASS_KG_M,
    NMI92_FLEX_SPAN_M,
    NMI92_FLEX_SPANS,
    NMI92_FLEX_VEHICLE_MASS_KG,
    nmi92_flex_car,
    nmi92_flex_design,
)
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.moving_load import pressure_load_max_deflection

__all__ = [
    "FLEX_CASES",
    "SECTION_5_3_COLUMNS",
    "TrainRun",
    "pressure_figure",
    "run_train",
    "section_5_3",
    "span_design",
    "table_5_3",
    "train_speed_sweep",
]

G = 9.81
SPEED = 125.0
LP_OVER_LS = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0)
VC_GRID = tuple(float(v) for v in np.round(np.arange(0.1, 2.0001, 0.05), 4))
#: (model, f_u_hz) of [NMI92 Table 5.2]
FLEX_CASES = (("II", 3.5), ("II", 1.75), ("IV", 3.5))
SECTION_5_3_COLUMNS = [
    "model", "f_u_hz", "span_type", "train_cars", "y_star_cm", "f_star_hz",
    "crossing_frequency_ratio", "max_midspan_deflection_over_ystar", "acc_rms_g_center",
    "acc_rms_g_front", "acc_rms_g_rear", "gap_rms_m",
]  # fmt: skip

ProgressCallback = Callable[[str, int, int], None]


def _map(
    func: Callable[[Any], Any],
    items: Sequence[Any],
    workers: int,
    on_done: Callable[[int], None] | None = None,
) -> list[Any]:
    """``[func(i) for i in items]``, over ``workers`` processes; ``on_done(n)`` after each
    finished item (``n`` finished so far, in any order)."""
    if workers <= 1 or len(items) <= 1:
        out = []
        for item in items:
            out.append(func(item))
            if on_done:
                on_done(len(out))
        return out
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(func, item) for item in items]
        for n, _ in enumerate(as_completed(futures), start=1):
            if on_done:
                on_done(n)
        return [f.result() for f in futures]


def _reporter(
    progress: ProgressCallback | None, label: str, total: int
) -> Callable[[int], None] | None:
    """``on_done`` for :func:`_map` reporting to ``progress`` (which first hears ``0``)."""
    if progress is None:
        return None
    progress(label, 0, total)
    return lambda n: progress(label, n, total)


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def _pressure_case(args: tuple[str, float, float]) -> float:
    span_type, lp, vc = args
    span = Span.from_scales(
        span_length_m=NMI92_FLEX_SPAN_M, y_star_m=0.01, f_star_hz=5.0, vehicle_weight_n=1.0
    )
    n_spans, n_modes = (1, 8) if span_type == "single" else (2, 12)
    guideway = Guideway(beam=ContinuousBeam(span=span, n_spans=n_spans, n_modes=n_modes), n_beams=1)
    return pressure_load_max_deflection(
        guideway, load_length_over_span=lp, crossing_frequency_ratio=vc, vehicle_weight_n=1.0
    )


def pressure_figure(
    span_type: str,
    *,
    lp_over_ls: Iterable[float] = LP_OVER_LS,
    crossing_frequency_ratios: Iterable[float] = VC_GRID,
    workers: int | None = None,
    progress: ProgressCallback | None = None,
) -> pd.DataFrame:
    """[NMI92 Fig. 5.1] (``single``) / [Fig. 5.2] (``double``): largest deflection at the
    middle of the first span over ``y*`` for a uniform load ``W/L_s`` of length ``L_p``."""
    if span_type not in ("single", "double"):
        raise GuidewayValueError("span_type", span_type, "must be 'single' or 'double'")
    cases = [(span_type, lp, vc) for lp in lp_over_ls for vc in crossing_frequency_ratios]
    label = "Fig. 5.1" if span_type == "single" else "Fig. 5.2"
    values = _map(
        _pressure_case, cases, workers or default_workers(), _reporter(progress, label, len(cases))
    )
    return pd.DataFrame(
        {
            "lp_over_ls": [c[1] for c in cases],
            "crossing_frequency_ratio": [c[2] for c in cases],
            "max_midspan_deflection_over_ystar": values,
        }
    )


@dataclasses.dataclass(frozen=True)
class TrainRun:
    """Metrics of one train crossing a chain of spans (worst car for each column).

    RMS values are over one period of the guideway (the repeating beam unit: one span for
    single spans, two for two-span continuous beams) once the train has settled, and
    ``settling_change`` is the largest relative change of the RMS accelerations and gap
    from the period before (it shows the transients are gone). The maximum midspan
    deflection is the steady-state one: the largest at any midspan over those two periods;
    ``max_midspan_deflection_run_over_ystar`` is the largest over the whole run (it adds
    the entry transient).
    """

    max_midspan_deflection_over_ystar: float
    acc_rms_g_center: float
    acc_rms_g_front: float
    acc_rms_g_rear: float
    gap_rms_m: float
    settling_change: float = 0.0
    max_midspan_deflection_run_over_ystar: float = float("nan")

    @property
    def worst_acc_rms_g(self) -> float:
        return max(self.acc_rms_g_center, self.acc_rms_g_front, self.acc_rms_g_rear)


#: spans the train's rear is onto the chain when the settling check starts: enough for
#: the RMS of every Section 5.3 case to change by < 1 % from one period to the next
SETTLING_SPANS = 15


def span_for(y_star_m: float, f_star_hz: float | None = None) -> Span:
    """A 25 m study span with scale ``y*`` (and ``f*``; default from the study's beam mass
    of 2400 kg/m, docs/models.md §5.3)."""
    weight = NMI92_FLEX_VEHICLE_MASS_KG * G
    if f_star_hz is None:
        ei = 2.0 * weight * NMI92_FLEX_SPAN_M**3 / (math.pi**4 * y_star_m)
        f_star_hz = (math.pi / (2 * NMI92_FLEX_SPAN_M**2)) * math.sqrt(
            ei / NMI92_FLEX_BEAM_MASS_KG_M
        )
    return Span.from_scales(
        span_length_m=NMI92_FLEX_SPAN_M,
        y_star_m=y_star_m,
        f_star_hz=f_star_hz,
        vehicle_weight_n=weight,
    )


def run_train(
    model: str, f_u_hz: float, span_type: str, train_cars: int, y_star_m: float,
    f_star_hz: float | None = None, speed_m_per_s: float = SPEED, irregularity: Any = None,
) -> TrainRun:  # fmt: skip
    """One [NMI92 §5.3] run: a train of ``train_cars`` six-suspension cars (125 m/s by default)
    over a chain of single spans or two-span continuous beams, optionally with an
    ``irregularity`` profile (span-periodic, measured or a sampled random one)."""
    speed = check_positive("speed_m_per_s", speed_m_per_s)
    span = span_for(check_positive("y_star_m", y_star_m), f_star_hz)
    car = nmi92_flex_car(nmi92_flex_design(model, f_u_hz))
    train = Train.of_identical_cars(car, train_cars, NMI92_FLEX_SPAN_M)
    n_spans, n_modes = (1, 6) if span_type == "single" else (2, 12)
    period_m = n_spans * NMI92_FLEX_SPAN_M  # the repeating beam unit
    train_length = NMI92_FLEX_SPAN_M * train_cars
    # windows: two guideway periods from when the rear of the train is SETTLING_SPANS in
    # (the first checks the settling, the second gives the RMS); the run ends there, with
    # the train's front a span short of the chain's end
    total_spans = SETTLING_SPANS + 2 * n_spans + train_cars + 1
    guideway = Guideway(
        beam=ContinuousBeam(span=span, n_spans=n_spans, n_modes=n_modes),
        n_beams=math.ceil(total_spans / n_spans),
    )
    t0 = (SETTLING_SPANS * NMI92_FLEX_SPAN_M + train_length) / speed
    period_s = period_m / speed
    res = CoupledSolver(standard_gravity=G, store_history=False).solve(
        train, guideway, speed_m_per_s=speed, duration_s=t0 + 2 * period_s,
        irregularity=irregularity,
        windows_s=[(t0, t0 + period_s), (t0 + period_s, t0 + 2 * period_s)],
    )  # fmt: skip
    # RMS over the samples of each period (as the histories' trapezoidal RMS)
    first, second = (w.rms_over_samples for w in res.windows)
    acc = second["acceleration"]
    loc = acc.point_location.values
    per_loc = {k: float(acc.values[loc == k].max()) / G for k in ("center", "s1", "s6")}
    change = max(
        float(np.max(np.abs(second[k].values / first[k].values - 1.0)))
        for k in ("acceleration", "gap")
    )
    y_star = span.y_star_m(NMI92_FLEX_VEHICLE_MASS_KG * G)
    steady = max(float(w.max_deflection_m.max()) for w in res.windows)
    return TrainRun(
        max_midspan_deflection_over_ystar=steady / y_star,
        acc_rms_g_center=per_loc["center"],
        acc_rms_g_front=per_loc["s1"],
        acc_rms_g_rear=per_loc["s6"],
        gap_rms_m=float(second["gap"].values.max()),
        settling_change=change,
        max_midspan_deflection_run_over_ystar=float(res.max_deflection_m.max()) / y_star,
    )


def _window_rms(hist: Any, start_s: float, end_s: float) -> dict[str, npt.NDArray[np.float64]]:
    """RMS of the acceleration and gap histories over ``[start_s, end_s]`` (trapezoidal,
    as the solver's own RMS)."""
    t = hist.time.values
    inside = (t >= start_s - 1e-12) & (t <= end_s + 1e-12)
    tw = t[inside]
    out = {}
    for name in ("acceleration", "gap"):
        y2 = hist[name].values[inside] ** 2
        integral = (0.5 * (y2[1:] + y2[:-1]) * np.diff(tw)[:, None]).sum(axis=0)
        out[name] = np.sqrt(integral / (tw[-1] - tw[0]))
    return out


def _section_case(args: tuple[str, float, str, int, float, float]) -> TrainRun:
    return run_train(*args)


def section_5_3(
    *,
    cases: Sequence[tuple[str, float, str, int, float, float]] | None = None,
    workers: int | None = None,
    progress: ProgressCallback | None = None,
) -> pd.DataFrame:
    """[NMI92 §5.3]: every (model, f_u), span type, train length and Table 5.2 span (or the
    given ``(model, f_u_hz, span_type, train_cars, y_star_m, f_star_hz)`` cases)."""
    if cases is None:
        cases = [
            (model, f_u, span_type, cars, y_star, f_star)
            for model, f_u in FLEX_CASES
            for span_type in ("single", "double")
            for cars in (1, 3)
            for y_star, f_star in NMI92_FLEX_SPANS
        ]
    runs = _map(
        _section_case,
        list(cases),
        workers or default_workers(),
        _reporter(progress, "Section 5.3", len(cases)),
    )
    rows = []
    for (model, f_u, span_type, cars, y_star, f_star), run in zip(cases, runs, strict=True):
        rows.append(
            {
                "model": model, "f_u_hz": f_u, "span_type": span_type, "train_cars": cars,
                "y_star_cm": y_star * 100, "f_star_hz": f_star,
                "crossing_frequency_ratio": SPEED / NMI92_FLEX_SPAN_M / f_star,
                **dataclasses.asdict(run),
            }
        )  # fmt: skip
    return pd.DataFrame(rows, columns=SECTION_5_3_COLUMNS)


def _speed_case(args: tuple[str, float, str, int, float, float]) -> TrainRun:
    model, f_u, span_type, cars, y_star, speed = args
    return run_train(model, f_u, span_type, cars, y_star, speed_m_per_s=speed)


def train_speed_sweep(
    model: str,
    f_u_hz: float,
    span_type: str,
    train_cars: int,
    y_star_m: float,
    speeds_m_per_s: Sequence[float],
    *,
    workers: int | None = None,
) -> pd.DataFrame:
    """Train metrics versus speed (crossing-frequency ratio) on one span design."""
    cases = [(model, f_u_hz, span_type, train_cars, y_star_m, v) for v in speeds_m_per_s]
    runs = _map(_speed_case, cases, workers or default_workers())
    span = span_for(y_star_m)
    return pd.DataFrame(
        [
            {
                "speed_m_per_s": v,
                "crossing_frequency_ratio": span.crossing_frequency_ratio(v),
                **dataclasses.asdict(run),
            }
            for v, run in zip(speeds_m_per_s, runs, strict=True)
        ]
    )


def _worst(args: tuple[str, float, str, float]) -> tuple[float, float]:
    model, f_u, span_type, y_star = args
    run = run_train(model, f_u, span_type, 3, y_star)
    return run.worst_acc_rms_g, run.gap_rms_m


def span_design(
    model: str,
    f_u_hz: float,
    span_type: str,
    limits_g: Sequence[float] = (0.04, 0.06, 0.08),
    *,
    y_star_grid_m: Sequence[float] = (0.0025, 0.005, 0.0075, 0.01, 0.0125, 0.015, 0.02, 0.025),
    refinements: int = 3,
    workers: int | None = None,
    worst: Callable[[tuple[str, float, str, float]], tuple[float, float]] | None = None,
) -> pd.DataFrame:
    """Largest ``y*`` (least stiffness) at which the worst RMS acceleration over front,
    centre and rear of every car of a three-car train stays within each limit
    [NMI92 Table 5.3], searched up to 2.5 cm: a grid, then bisection between the last
    passing and the first failing grid point (``refinements`` steps). ``y_star_cm`` is NaN
    when the limit holds up to 2.5 cm (the report's ">2.5"). ``worst`` maps
    ``(model, f_u, span_type, y*)`` to (worst RMS acceleration [g], RMS gap [m]); by default
    a three-car coupled run."""
    evaluate = worst or _worst
    grid = sorted(y_star_grid_m)
    jobs = [(model, f_u_hz, span_type, y) for y in grid]
    values = (
        _map(evaluate, jobs, workers or default_workers())
        if worst is None
        else [evaluate(j) for j in jobs]
    )
    evals = dict(zip(grid, values, strict=True))
    rows = []
    for limit in limits_g:
        ok = [y for y in grid if evals[y][0] <= limit]
        if len(ok) == len(grid):
            rows.append({"rms_limit_g": limit, "y_star_cm": np.nan, "gap_rms_over_ystar": np.nan})
            continue
        if not ok:
            lo, hi = 0.0, grid[0]
        else:
            lo = max(ok)
            hi = (
                min(y for y in grid if y > lo and evals[y][0] > limit)
                if any(y > lo and evals[y][0] > limit for y in grid)
                else grid[-1]
            )
        for _ in range(refinements):
            mid = 0.5 * (lo + hi)
            evals[mid] = evaluate((model, f_u_hz, span_type, mid))
            lo, hi = (mid, hi) if evals[mid][0] <= limit else (lo, mid)
        # linear interpolation of the worst RMS between lo and hi for the crossing
        a_lo = evals[lo][0] if lo in evals else 0.0
        a_hi = evals[hi][0]
        y = lo + (hi - lo) * (limit - a_lo) / (a_hi - a_lo) if a_hi > a_lo else lo
        gap_lo = evals[lo][1] if lo in evals else 0.0
        gap = gap_lo + (evals[hi][1] - gap_lo) * (y - lo) / (hi - lo)
        rows.append({"rms_limit_g": limit, "y_star_cm": y * 100, "gap_rms_over_ystar": gap / y})
    out = pd.DataFrame(rows)
    out.insert(0, "span_type", span_type)
    out.insert(0, "f_u_hz", f_u_hz)
    out.insert(0, "model", model)
    return out


def _design_case(args: tuple[str, float, str]) -> pd.DataFrame:
    return span_design(*args, workers=1)


def table_5_3(
    *, workers: int | None = None, progress: ProgressCallback | None = None
) -> pd.DataFrame:
    """[NMI92 Table 5.3]: the six (model, f_u, span type) rows and three limits."""
    cases = [(m, f, s) for m, f in FLEX_CASES for s in ("single", "double")]
    frames = _map(
        _design_case,
        cases,
        workers or default_workers(),
        _reporter(progress, "Table 5.3", len(cases)),
    )
    return pd.concat(frames, ignore_index=True)[
        ["model", "f_u_hz", "span_type", "rms_limit_g", "y_star_cm", "gap_rms_over_ystar"]
    ]
