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
import functools
import itertools
import math
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from guideway.errors import GuidewayValueError, SolverError, check_positive
from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.equations import assemble
from guideway.models.linear_system import vehicle_poles
from guideway.models.parameter_sets import (
    NMI92_FLEX_BEAM_MASS_KG_M,
    NMI92_FLEX_SPAN_M,
    NMI92_FLEX_SPANS,
    NMI92_FLEX_VEHICLE_MASS_KG,
    nmi92_flex_car,
    nmi92_flex_design,
)
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledCase, CoupledSolver
from guideway.solvers.moving_load import pressure_load_max_deflection
from guideway.studies.workers import init_worker

__all__ = [
    "FLEX_CASES",
    "MAX_SETTLING_SPANS",
    "SECTION_5_3_COLUMNS",
    "SETTLING_CHECKS",
    "SETTLING_TOLERANCE",
    "SPAN_DESIGN_GRID_M",
    "SPAN_DESIGN_TOLERANCE",
    "TRAIN_STEPS_PER_PERIOD_BEAM2",
    "TRAIN_STEPS_PER_PERIOD_VEHICLE",
    "TRAIN_STEPS_PER_SPAN",
    "TRAIN_TIME_STEPS",
    "TrainRun",
    "pressure_figure",
    "run_train",
    "run_trains",
    "section_5_3",
    "section_5_3_cases",
    "settling_spans_for",
    "span_design",
    "table_5_3",
    "train_run_length_m",
    "train_speed_sweep",
    "train_time_step",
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
    "acc_rms_g_front", "acc_rms_g_rear", "gap_rms_m", "settled_spans", "settling_change",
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
    with ProcessPoolExecutor(max_workers=workers, initializer=init_worker) as pool:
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
    single spans, two for two-span continuous beams) once the train has settled: the run
    goes on period by period until the reported RMS values (acceleration at centre, front
    and rear, gap) change by less than the settling tolerance over
    :data:`SETTLING_CHECKS` successive periods (:func:`run_train`). ``settling_change`` is
    the largest relative change over those periods, ``settled_spans`` how far the train's
    front is onto the chain [spans] where the reported period starts and ``settled``
    whether the tolerance was met (False only when asked not to raise). The maximum midspan
    deflection is the steady-state one: the largest at any midspan over the last two
    periods; ``max_midspan_deflection_run_over_ystar`` is the largest over the whole run
    (it adds the entry transient).
    """

    max_midspan_deflection_over_ystar: float
    acc_rms_g_center: float
    acc_rms_g_front: float
    acc_rms_g_rear: float
    gap_rms_m: float
    settling_change: float = 0.0
    max_midspan_deflection_run_over_ystar: float = float("nan")
    settled_spans: float = float("nan")
    settled: bool = True

    @property
    def worst_acc_rms_g(self) -> float:
        return max(self.acc_rms_g_center, self.acc_rms_g_front, self.acc_rms_g_rear)


#: largest relative change of the reported RMS values (acceleration at centre, front and
#: rear, gap) from one guideway period to the next for a train run to count as settled
SETTLING_TOLERANCE = 5e-3
#: successive period-to-period changes that must all be within the tolerance (the
#: transients beat, so one small change can be a coincidence)
SETTLING_CHECKS = 3
#: the most spans the train's front runs onto the chain looking for the steady state
MAX_SETTLING_SPANS = 80

#: the study step of the train runs (:func:`train_time_step`): steps per period of the
#: vehicle's fastest pole, per period of the second beam mode, and per span crossing
TRAIN_STEPS_PER_PERIOD_VEHICLE = 40.0
TRAIN_STEPS_PER_PERIOD_BEAM2 = 100.0
TRAIN_STEPS_PER_SPAN = 200.0
#: the named ``time_step`` choices of :func:`run_train` (else a step [s])
TRAIN_TIME_STEPS = ("auto", "study", "contract")


def train_time_step(train: Train, guideway: Guideway, *, speed_m_per_s: float) -> float:
    """The study step [s] of a train run: the span crossing ``L_s / v`` divided into the
    fewest whole steps (every period's window starts and ends on a sample) with each step
    at most 1/40 of the period of the vehicle's fastest pole, 1/100 of the second beam
    mode's period and 1/200 of the crossing.

    The coupled solver's default step (its accuracy contract for response histories,
    :func:`guideway.solvers.coupled.default_time_step`) adds 1/60 of the highest retained
    beam mode's period when a damper acts between a suspension and the guideway (Model IV):
    5-15x more steps. What the study reports -- period RMS values and the steady largest
    midspan deflection -- converges at the coarser step: within 2e-4 (relative) of the
    contract step on every Section 5.3 case and at both ends of the Table 5.3 range
    (``benchmarks/convergence_train_step.py``, docs/validation.md); the rule is the
    solver's without that clause, so Model II runs take the same step as before."""
    speed = check_positive("speed_m_per_s", speed_m_per_s)
    poles = vehicle_poles(assemble(train), finite_run=True)
    modes = guideway.beam.modes()
    span_s = guideway.beam.span.span_length_m / speed
    f_vehicle_hz = float(np.abs(poles).max()) / (2 * np.pi)
    f_beam2_hz = float(modes.omega[min(1, modes.n_modes - 1)]) / (2 * np.pi)
    dt = min(
        1.0 / (TRAIN_STEPS_PER_PERIOD_VEHICLE * f_vehicle_hz),
        1.0 / (TRAIN_STEPS_PER_PERIOD_BEAM2 * f_beam2_hz),
        span_s / TRAIN_STEPS_PER_SPAN,
    )
    return span_s / math.ceil(span_s / dt)


def _step_per_span(time_step: str | float, train: Train, guideway: Guideway, speed: float) -> float:
    """The step [s] of a run for :func:`run_train`'s ``time_step``: a whole number of steps
    per span crossing, none longer than the rule's (or the given) step."""
    if isinstance(time_step, str):
        if time_step not in TRAIN_TIME_STEPS:
            raise GuidewayValueError(
                "time_step", time_step, f"must be one of {TRAIN_TIME_STEPS} or a step [s] > 0"
            )
        if time_step == "study":
            return train_time_step(train, guideway, speed_m_per_s=speed)
        solver = CoupledSolver(standard_gravity=G, store_history=False)
        dt = solver.time_step(train, guideway, speed_m_per_s=speed)
    else:
        dt = check_positive("time_step", time_step)
    span_s = guideway.beam.span.span_length_m / speed
    return span_s / math.ceil(span_s / dt)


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


def _reported(window: Any) -> npt.NDArray[np.float64]:
    """(centre, front, rear) RMS acceleration [g], worst car, and the largest RMS gap [m]
    of a :class:`~guideway.solvers.coupled.CoupledWindow`."""
    values = [float(window.rms_at("acceleration", k).max()) / G for k in ("center", "s1", "s6")]
    return np.array([*values, float(window.rms_at("gap").max())])


def _changes(values: Sequence[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """Largest relative change of the reported values from each period to the next."""
    v = np.asarray(values)
    return np.max(np.abs(v[1:] / v[:-1] - 1.0), axis=1)


class _Settling:
    """``stop_when`` of a train run: settled once the last :data:`SETTLING_CHECKS`
    period-to-period changes are all within ``tolerance`` (``None``: never stop)."""

    def __init__(self, tolerance: float | None) -> None:
        self.tolerance = tolerance
        self.values: list[npt.NDArray[np.float64]] = []

    def __call__(self, windows: tuple[Any, ...]) -> bool:
        self.values += [_reported(w) for w in windows[len(self.values) :]]
        return self.tolerance is not None and self.change() <= self.tolerance

    def change(self) -> float:
        if len(self.values) <= SETTLING_CHECKS:
            return math.inf
        return float(_changes(self.values)[-SETTLING_CHECKS:].max())


def run_train(
    model: str, f_u_hz: float, span_type: str, train_cars: int, y_star_m: float,
    f_star_hz: float | None = None, speed_m_per_s: float = SPEED, irregularity: Any = None,
    *, settling_tolerance: float = SETTLING_TOLERANCE, settling_spans: int | None = None,
    max_settling_spans: int = MAX_SETTLING_SPANS, on_unsettled: str = "raise",
    time_step: str | float = "auto",
) -> TrainRun:  # fmt: skip
    """One [NMI92 §5.3] run: a train of ``train_cars`` six-suspension cars (125 m/s by default)
    over a chain of single spans or two-span continuous beams, optionally with an
    ``irregularity`` profile (span-periodic, measured or a sampled random one).

    The steady state is found by convergence: one guideway period after another until the
    reported RMS values change by at most ``settling_tolerance`` (relative) over
    :data:`SETTLING_CHECKS` successive periods, with the train's front at most
    ``max_settling_spans`` onto the chain; not settled by then: a SolverError, or with
    ``on_unsettled="flag"`` the last period's values with ``settled=False``. An irregular
    (not span-periodic) profile never repeats, so its runs are not searched: they use
    ``settling_spans`` (default: where the same train on the smooth chain settles,
    :func:`settling_spans_for`) and report the period starting there.

    ``time_step``: ``"study"`` the study step (:func:`train_time_step`), ``"contract"`` the
    coupled solver's default step (its accuracy contract for histories: 5-15x more steps
    for Model IV), a step [s], or ``"auto"`` (default): the study step on the smooth chain,
    the contract step with an ``irregularity`` (the study step's convergence is shown for
    the smooth chains); each made a whole number of steps per span.
    """
    case = (model, f_u_hz, span_type, train_cars, y_star_m, f_star_hz, speed_m_per_s)
    return run_trains(
        [case], irregularity=irregularity, settling_tolerance=settling_tolerance,
        settling_spans=settling_spans, max_settling_spans=max_settling_spans,
        on_unsettled=on_unsettled, time_step=time_step,
    )[0]  # fmt: skip


def run_trains(
    cases: Sequence[tuple[Any, ...]], *, irregularity: Any = None,
    settling_tolerance: float = SETTLING_TOLERANCE, settling_spans: int | None = None,
    max_settling_spans: int = MAX_SETTLING_SPANS, on_unsettled: str = "raise",
    time_step: str | float = "auto",
) -> list[TrainRun]:  # fmt: skip
    """:func:`run_train` of every case (its positional arguments ``(model, f_u_hz,
    span_type, train_cars, y_star_m[, f_star_hz[, speed_m_per_s]])``, the options shared):
    the cases sharing a structure (model, span type, cars) are stepped together
    (:meth:`~guideway.solvers.coupled.CoupledSolver.solve_batch`), each with its own step,
    settling and stop; the results equal those of :func:`run_train` one by one."""
    check_positive("settling_tolerance", settling_tolerance)
    if on_unsettled not in ("raise", "flag"):
        raise GuidewayValueError("on_unsettled", on_unsettled, "must be 'raise' or 'flag'")
    jobs = [
        _TrainJob.of(tuple(c), irregularity, settling_tolerance, settling_spans,
                     max_settling_spans, time_step)
        for c in cases
    ]  # fmt: skip
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, job in enumerate(jobs):
        groups.setdefault(job.structure, []).append(i)
    out: list[TrainRun | None] = [None] * len(jobs)
    solver = CoupledSolver(standard_gravity=G, store_history=False)
    for idx in groups.values():
        responses = solver.solve_batch([jobs[i].case for i in idx]).responses
        for i, res in zip(idx, responses, strict=True):
            out[i] = jobs[i].result(res, on_unsettled)
    return [r for r in out if r is not None]


@dataclasses.dataclass(frozen=True)
class _TrainJob:
    """One train run prepared: its case for the coupled solver and its settling watch."""

    args: tuple[Any, ...]
    span: Span
    chain: _Chain
    settling: _Settling
    case: CoupledCase
    tolerance: float
    fixed: bool
    max_settling_spans: int

    @classmethod
    def of(
        cls, args: tuple[Any, ...], irregularity: Any, tolerance: float,
        settling_spans: int | None, max_settling_spans: int, time_step: str | float = "auto",
    ) -> _TrainJob:  # fmt: skip
        model, f_u_hz, span_type, train_cars, y_star_m = args[:5]
        f_star_hz = args[5] if len(args) > 5 else None
        speed = check_positive("speed_m_per_s", args[6] if len(args) > 6 else SPEED)
        span = span_for(check_positive("y_star_m", y_star_m), f_star_hz)
        if time_step == "auto":
            time_step = "study" if irregularity is None else "contract"
        if irregularity is not None and settling_spans is None:
            settling_spans = settling_spans_for(
                model, f_u_hz, span_type, train_cars, y_star_m, f_star_hz, speed,
                settling_tolerance=tolerance, max_settling_spans=max_settling_spans,
                time_step=time_step,
            )  # fmt: skip
        chain = _Chain.of(span, span_type, train_cars, max_settling_spans, settling_spans)
        car = nmi92_flex_car(nmi92_flex_design(model, f_u_hz))
        train = Train.of_identical_cars(car, train_cars, NMI92_FLEX_SPAN_M)
        dt = _step_per_span(time_step, train, chain.guideway, speed)
        settling = _Settling(None if settling_spans is not None else tolerance)
        windows = tuple(chain.windows_s(speed))
        case = CoupledCase(
            vehicle=train, guideway=chain.guideway, speed_m_per_s=speed,
            irregularity=irregularity, duration_s=windows[-1][1], windows_s=windows,
            stop_when=settling, time_step_s=dt,
        )  # fmt: skip
        return cls((model, f_u_hz, span_type, train_cars, y_star_m), span, chain, settling,
                   case, tolerance, settling_spans is not None, max_settling_spans)  # fmt: skip

    @property
    def structure(self) -> tuple[Any, ...]:
        """What the runs stepped together share."""
        return (*self.args[:4], self.chain.guideway.n_beams)

    def result(self, res: Any, on_unsettled: str) -> TrainRun:
        """The :class:`TrainRun` of the finished run ``res``."""
        values = self.settling.values
        change = float(_changes(values)[-1]) if self.fixed else self.settling.change()
        settled = self.fixed or change <= self.tolerance
        if not settled and on_unsettled == "raise":
            model, f_u_hz, span_type, train_cars, y_star_m = self.args
            raise SolverError(
                f"run_train({model!r}, {f_u_hz:g}, {span_type!r}, {train_cars}, y_star_m="
                f"{y_star_m:g}): not settled within max_settling_spans="
                f"{self.max_settling_spans} (the RMS still changes by {change:.2g} per "
                f"period, settling_tolerance={self.tolerance:g}); raise max_settling_spans "
                "or pass on_unsettled='flag'"
            )
        last = values[-1]
        y_star = self.span.y_star_m(NMI92_FLEX_VEHICLE_MASS_KG * G)
        steady = max(float(w.max_deflection_m.max()) for w in res.windows[-2:])
        return TrainRun(
            max_midspan_deflection_over_ystar=steady / y_star,
            acc_rms_g_center=float(last[0]), acc_rms_g_front=float(last[1]),
            acc_rms_g_rear=float(last[2]), gap_rms_m=float(last[3]), settling_change=change,
            max_midspan_deflection_run_over_ystar=float(res.max_deflection_m.max()) / y_star,
            settled_spans=self.chain.front_spans(len(res.windows) - 1), settled=settled,
        )  # fmt: skip


@dataclasses.dataclass(frozen=True)
class _Chain:
    """The chain of spans of a train run and its period windows: window ``k`` is the
    guideway period that starts when the train's front is ``first + k`` periods onto it."""

    guideway: Guideway
    train_cars: int
    n_spans: int
    first: int
    n_windows: int

    @classmethod
    def of(
        cls, span: Span, span_type: str, train_cars: int, max_settling_spans: int,
        settling_spans: int | None,
    ) -> _Chain:  # fmt: skip
        if span_type not in ("single", "double"):
            raise GuidewayValueError("span_type", span_type, "must be 'single' or 'double'")
        n_spans, n_modes = (1, 6) if span_type == "single" else (2, 12)
        if settling_spans is None:  # search: from one period in to the cap
            check_positive("max_settling_spans", max_settling_spans)
            first, n_windows = 1, max(SETTLING_CHECKS + 1, max_settling_spans // n_spans)
        else:  # the period before the reported one, and the reported one
            first = max(
                1, math.ceil(check_positive("settling_spans", settling_spans) / n_spans) - 1
            )
            n_windows = 2
        # the run ends with the front one period past the last window's start and a span short
        # of the chain's end
        spans = (first + n_windows + 1) * n_spans + 1
        guideway = Guideway(
            beam=ContinuousBeam(span=span, n_spans=n_spans, n_modes=n_modes),
            n_beams=math.ceil(spans / n_spans),
        )
        return cls(guideway, train_cars, n_spans, first, n_windows)

    def front_spans(self, k: int) -> float:
        """Spans the front is onto the chain where window ``k`` starts."""
        return float((self.first + k) * self.n_spans)

    def windows_s(self, speed: float) -> list[tuple[float, float]]:
        """The period windows [s] (the front reaches the chain at ``cars x span / speed``)."""
        t = [
            (self.train_cars + self.front_spans(k)) * NMI92_FLEX_SPAN_M / speed
            for k in range(self.n_windows + 1)
        ]
        return list(itertools.pairwise(t))


@functools.lru_cache(maxsize=256)
def settling_spans_for(
    model: str, f_u_hz: float, span_type: str, train_cars: int, y_star_m: float,
    f_star_hz: float | None = None, speed_m_per_s: float = SPEED, *,
    settling_tolerance: float = SETTLING_TOLERANCE, max_settling_spans: int = MAX_SETTLING_SPANS,
    time_step: str | float = "auto",
) -> int:  # fmt: skip
    """Spans the train's front is onto the smooth chain when its period RMS has settled
    (:func:`run_train` without irregularity at ``time_step``; the start of the reported
    period)."""
    run = run_train(
        model, f_u_hz, span_type, train_cars, y_star_m, f_star_hz, speed_m_per_s,
        settling_tolerance=settling_tolerance, max_settling_spans=max_settling_spans,
        time_step=time_step,
    )  # fmt: skip
    return int(run.settled_spans)


def train_run_length_m(span_type: str, train_cars: int, settling_spans: int) -> float:
    """Length [m] from the chain's start that a :func:`run_train` run with ``settling_spans``
    covers (front to the chain's end): what an irregularity profile must cover."""
    span = span_for(0.01)
    chain = _Chain.of(span, span_type, train_cars, MAX_SETTLING_SPANS, settling_spans)
    return chain.guideway.end_m - chain.guideway.start_m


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


def _batch(cases: Sequence[tuple[Any, ...]], time_step: str | float = "auto") -> list[TrainRun]:
    return run_trains(cases, time_step=time_step)


def _run_batches(
    cases: Sequence[tuple[Any, ...]], workers: int, progress: ProgressCallback | None = None,
    label: str = "", time_step: str | float = "auto",
) -> list[TrainRun]:  # fmt: skip
    """:func:`run_trains` of ``cases`` (at ``time_step``): one batch per structure (model,
    f_u, span type, cars), halved until there are ``workers`` batches, the batches over
    ``workers`` processes; ``progress`` hears the cases of the finished batches."""
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, case in enumerate(cases):
        groups.setdefault(tuple(case[:4]), []).append(i)
    batches = list(groups.values())
    while len(batches) < workers and max(len(b) for b in batches) > 1:
        big = max(batches, key=len)
        batches.remove(big)
        batches += [big[: len(big) // 2], big[len(big) // 2 :]]
    sizes = np.cumsum(sorted(len(b) for b in batches))
    on_done = None
    if progress is not None:
        progress(label, 0, len(cases))
        on_done = lambda n: progress(label, int(sizes[n - 1]), len(cases))  # noqa: E731
    func = functools.partial(_batch, time_step=time_step)
    runs = _map(func, [[cases[i] for i in b] for b in batches], workers, on_done)
    out: list[TrainRun | None] = [None] * len(cases)
    for batch, got in zip(batches, runs, strict=True):
        for i, run in zip(batch, got, strict=True):
            out[i] = run
    return [r for r in out if r is not None]


def section_5_3_cases() -> list[tuple[str, float, str, int, float, float]]:
    """The 48 [NMI92 §5.3] runs ``(model, f_u_hz, span_type, train_cars, y_star_m,
    f_star_hz)``: every (model, f_u), span type, train of 1 or 3 cars and Table 5.2 span."""
    return [
        (model, f_u, span_type, cars, y_star, f_star)
        for model, f_u in FLEX_CASES
        for span_type in ("single", "double")
        for cars in (1, 3)
        for y_star, f_star in NMI92_FLEX_SPANS
    ]


def section_5_3(
    *,
    cases: Sequence[tuple[str, float, str, int, float, float]] | None = None,
    workers: int | None = None,
    progress: ProgressCallback | None = None,
    time_step: str | float = "auto",
) -> pd.DataFrame:
    """[NMI92 §5.3]: every (model, f_u), span type, train length and Table 5.2 span (or the
    given ``(model, f_u_hz, span_type, train_cars, y_star_m, f_star_hz)`` cases); the runs
    at the study step (``time_step``: see :func:`run_train`)."""
    if cases is None:
        cases = section_5_3_cases()
    runs = _run_batches(
        list(cases), workers or default_workers(), progress, "Section 5.3", time_step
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


def train_speed_sweep(
    model: str,
    f_u_hz: float,
    span_type: str,
    train_cars: int,
    y_star_m: float,
    speeds_m_per_s: Sequence[float],
    *,
    workers: int | None = None,
    time_step: str | float = "auto",
) -> pd.DataFrame:
    """Train metrics versus speed (crossing-frequency ratio) on one span design (the runs
    at ``time_step``: see :func:`run_train`)."""
    cases = [(model, f_u_hz, span_type, train_cars, y_star_m, None, v) for v in speeds_m_per_s]
    runs = _run_batches(cases, workers or default_workers(), time_step=time_step)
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


#: the first y* values [m] of the span design: the searched range's ends and one inside
SPAN_DESIGN_GRID_M = (0.0025, 0.01, 0.025)
#: relative tolerance of the span design: a limit's y* is accepted once a run within this
#: of the limit (worst RMS / limit - 1) brackets it
SPAN_DESIGN_TOLERANCE = 2e-3


def _bracket(evals: dict[float, tuple[float, float]], limit: float) -> tuple[float, float] | None:
    """``(lo, hi)``: the largest evaluated y* within ``limit`` (0 if none) and the smallest
    evaluated y* above it that exceeds it (None if the limit holds at every y*)."""
    ok = [y for y in evals if evals[y][0] <= limit]
    lo = max(ok, default=0.0)
    above = [y for y in evals if y > lo and evals[y][0] > limit]
    return (lo, min(above)) if above else None


def _log_interpolate(
    evals: dict[float, tuple[float, float]], pts: Sequence[float], limit: float
) -> tuple[float, float]:
    """``(y*, gap)`` at RMS ``limit``: ``log y*`` and ``log gap`` as Lagrange polynomials in
    ``log RMS`` through the runs at ``pts``."""
    x = [math.log(evals[p][0]) for p in pts]
    at = math.log(limit)
    w = [
        math.prod((at - x[m]) / (x[k] - x[m]) for m in range(len(x)) if m != k)
        for k in range(len(x))
    ]
    y = math.exp(sum(wk * math.log(p) for wk, p in zip(w, pts, strict=True)))
    gaps = [evals[p][1] for p in pts]
    if min(gaps) <= 0.0:
        return y, gaps[0]
    return y, math.exp(sum(wk * math.log(g) for wk, g in zip(w, gaps, strict=True)))


def _crossing(
    evals: dict[float, tuple[float, float]], lo: float, hi: float, limit: float
) -> tuple[float, float]:
    """y* where the worst RMS reaches ``limit`` between ``lo`` and ``hi``, and the RMS gap
    there: interpolated in log-log through the bracket and the run next to it (quadratic;
    exact for a power law), else through the bracket alone (linear from 0 when ``lo`` is
    0)."""
    a_hi, gap_hi = evals[hi]
    if lo == 0.0:
        return hi * limit / a_hi, gap_hi * limit / a_hi
    ys = sorted(evals)
    i, j = ys.index(lo), ys.index(hi)
    near = [ys[k] for k in (i - 1, j + 1) if 0 <= k < len(ys) and evals[ys[k]][0] > 0.0]
    near.sort(key=lambda y: abs(math.log(y / (lo if y < lo else hi))))
    pts = [lo, hi, *near[:1]]
    rms = sorted(evals[p][0] for p in pts)
    if len(pts) == 3 and rms[0] < rms[1] < rms[2]:
        y, gap = _log_interpolate(evals, pts, limit)
        if lo < y < hi:
            return y, gap
    return _log_interpolate(evals, [lo, hi], limit)


def span_design(
    model: str,
    f_u_hz: float,
    span_type: str,
    limits_g: Sequence[float] = (0.04, 0.06, 0.08),
    *,
    y_star_grid_m: Sequence[float] = SPAN_DESIGN_GRID_M,
    tolerance: float = SPAN_DESIGN_TOLERANCE,
    max_iterations: int = 10,
    workers: int | None = None,
    worst: Callable[[tuple[str, float, str, float]], tuple[float, float]] | None = None,
    time_step: str | float = "auto",
) -> pd.DataFrame:
    """Largest ``y*`` (least stiffness) at which the worst RMS acceleration over front,
    centre and rear of every car of a three-car train stays within each limit
    [NMI92 Table 5.3], searched up to the grid's largest ``y*`` (2.5 cm).

    The runs serve all limits: from the grid, each limit is bracketed by the largest
    passing and the next failing ``y*`` run so far and a run is made where ``log RMS``
    interpolated in ``log y*`` reaches it (regula falsi; the limits' runs of one round
    together); a limit is done when a run within ``tolerance`` of it (relative) ends its
    bracket, and its ``y*`` and RMS gap are interpolated there. ``y_star_cm`` is NaN when
    the limit holds up to the largest ``y*`` (the report's ">2.5"). ``worst`` maps
    ``(model, f_u, span_type, y*)`` to (worst RMS acceleration [g], RMS gap [m]); by default
    a three-car coupled run (:func:`run_trains` at ``time_step``: a round's runs stepped
    together, over ``workers`` processes). The RMS is taken to grow with ``y*`` between
    runs.
    """
    check_positive("tolerance", tolerance)

    def run(ys: Sequence[float]) -> None:
        if worst is not None:
            values = [worst((model, f_u_hz, span_type, y)) for y in ys]
        else:  # the runs of a round stepped together
            trains = [(model, f_u_hz, span_type, 3, y) for y in ys]
            runs = _run_batches(trains, workers or default_workers(), time_step=time_step)
            values = [(r.worst_acc_rms_g, r.gap_rms_m) for r in runs]
        evals.update(zip(ys, values, strict=True))

    evals: dict[float, tuple[float, float]] = {}
    run(sorted({float(check_positive("y_star_grid_m", y)) for y in y_star_grid_m}))
    done: dict[float, tuple[float, float]] = {}
    for _ in range(max_iterations):
        todo = []
        for limit in (lim for lim in limits_g if lim not in done):
            bracket = _bracket(evals, limit)
            if bracket is None:
                done[limit] = (math.nan, math.nan)
            elif min(abs(evals[y][0] / limit - 1.0) for y in bracket if y > 0) <= tolerance:
                done[limit] = _crossing(evals, *bracket, limit)
            else:
                todo.append(_crossing(evals, *bracket, limit)[0])
        if not todo:
            break
        run(sorted(set(todo) - set(evals)))
    else:
        raise SolverError(
            f"span_design({model!r}, {f_u_hz:g}, {span_type!r}): limits "
            f"{[lim for lim in limits_g if lim not in done]} not found within "
            f"max_iterations={max_iterations} (tolerance={tolerance:g})"
        )
    rows = [
        {"rms_limit_g": lim, "y_star_cm": done[lim][0] * 100,
         "gap_rms_over_ystar": done[lim][1] / done[lim][0]}
        for lim in limits_g
    ]  # fmt: skip
    out = pd.DataFrame(rows)
    out.insert(0, "span_type", span_type)
    out.insert(0, "f_u_hz", f_u_hz)
    out.insert(0, "model", model)
    out.attrs["runs"] = len(evals)
    return out


def _design_case(args: tuple[str, float, str], time_step: str | float = "auto") -> pd.DataFrame:
    return span_design(*args, workers=1, time_step=time_step)


def table_5_3(
    *,
    workers: int | None = None,
    progress: ProgressCallback | None = None,
    time_step: str | float = "auto",
) -> pd.DataFrame:
    """[NMI92 Table 5.3]: the six (model, f_u, span type) rows and three limits (the runs
    at ``time_step``: see :func:`run_train`)."""
    cases = [(m, f, s) for m, f in FLEX_CASES for s in ("single", "double")]
    frames = _map(
        functools.partial(_design_case, time_step=time_step),
        cases,
        workers or default_workers(),
        _reporter(progress, "Table 5.3", len(cases)),
    )
    out = pd.concat(frames, ignore_index=True)[
        ["model", "f_u_hz", "span_type", "rms_limit_g", "y_star_cm", "gap_rms_over_ystar"]
    ]
    out.attrs["runs"] = sum(f.attrs.get("runs", 0) for f in frames)
    return out
