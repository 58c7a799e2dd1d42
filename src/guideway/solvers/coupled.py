"""Coupled vehicle-guideway simulation: cars (any suspension model) crossing flexible beams.

Unknowns ``r = [q, eta]``: the vehicle degrees of freedom of :mod:`guideway.models.equations`
(measured from static equilibrium on a rigid, level guideway) and the modal coordinates of
every beam of the :class:`~guideway.models.beams.Guideway` chain (docs/models.md §5.2).

* Suspension ``k`` sees the guideway ``u_k = z_irr(X_k) - sum P_k eta`` where
  ``P_k`` is the pad average of each beam mode at its pad (deflection is positive down),
  and ``u_k' = v z_irr'(X_k) - sum P_k eta' - v sum P'_k eta`` (the convective part).
* It loads the beams with ``F_k = W_k + k_k (u_k - e_k q) + b_k (u_k' - e_k q')`` spread
  uniformly over its pad [NMI92 B.7]: ``W_k`` the static reaction (the car's weight share),
  ``k_k, b_k`` the suspension's stiffness and damping to the guideway (``K_u, B_u`` for
  Models II-IV, ``K_s, B_s`` for Model I).

So ::

    [M 0 ] r'' + [C        C_g P^T       ] r' + [K        K_g P^T + v C_g P'^T           ] r
    [0 Mb]       [P C_g^T  Cb + P C_gg P^T]      [P K_g^T  Kb + P K_gg P^T + v P C_gg P'^T]
        = [K_g z + C_g v z' ; P (W + K_gg z + C_gg v z')]

a linear, time-varying system (``P`` moves with the train), integrated with the
generalised-alpha method [Chung & Hulbert 1993, J. Appl. Mech. 60:371] in its averaged-force
form (``M ((1 - a_m) a_{n+1} + a_m a_n) + (1 - a_f) g_{n+1} + a_f g_n = 0``, ``g = C v + K d
- F`` with the operators of each end of the step): for the spectral radius at infinite
frequency ``rho_inf`` (``spectral_radius``, default 0.8) ``a_m = (2 rho - 1)/(rho + 1)``,
``a_f = rho/(rho + 1)``, ``gamma = 1/2 - a_m + a_f``, ``beta = (1 - a_m + a_f)^2 / 4``. It is
unconditionally stable and second order, and damps the spurious response of unresolved
high beam modes (``rho_inf = 1`` is the trapezoidal rule, without numerical damping).
Reported accelerations are those of the equations of motion at the sample
(``M^-1 (F - C v - K d)``), second order like the displacements and velocities (the
method's own accelerations lag by a fraction of a step). With ``coupling=False`` the beams
carry the static weights only and the vehicle rides a rigid guideway: the prescribed
moving-load case.

Accuracy contract (default step, :func:`default_time_step`): body accelerations within 1 %
of the peak of the step-converged history and midspan deflections within 5e-4 of their
peak, for the retained modes; tested on a point sprung mass crossing a 25 m span
(``tests/solvers/test_coupled_accuracy.py``; the convergence table in
``docs/validation.md``, from ``benchmarks/convergence_flexible.py``). The modal truncation
error is separate: it is set by ``ContinuousBeam.n_modes`` (same table). A run ends at
``duration_s`` exactly, the last step shortened when needed.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
import xarray as xr

from guideway.errors import GuidewayValueError, SolverError, check_in_range, check_positive
from guideway.models.beams import Guideway
from guideway.models.equations import LinearModel, assemble
from guideway.models.linear_system import vehicle_poles
from guideway.models.profiles import GuidewayProfile
from guideway.models.vehicle import Car, Train, as_train
from guideway.solvers.coupled_batch import RunEnd, WindowWatch, chunk_ranges, run_compiled
from guideway.solvers.coupled_batch import RunPlan as _RunPlan
from guideway.solvers.coupled_record import CoupledWindow, RunAccumulator
from guideway.solvers.coupled_stepper import (
    AlphaMethod,
    chunk_times,
    initial_state,
    input_breaks,
    step_chunk,
)
from guideway.solvers.coupled_system import CoupledSystem, static_reactions
from guideway.solvers.results import ResultAccessors, history_psd

__all__ = [
    "CoupledBatchResponse", "CoupledCase", "CoupledResponse", "CoupledSolver", "CoupledWindow",
    "default_time_step", "static_reactions",
]  # fmt: skip

FloatArray = npt.NDArray[np.floating[Any]]

_CHUNK = 256
#: the engines of ``CoupledSolver(engine=...)``
_ENGINES = ("compiled", "numpy")


class _WithPrecamber:
    """An irregularity plus the guideway's precamber."""

    def __init__(self, guideway: Guideway, irregularity: Any) -> None:
        self.guideway, self.irregularity = guideway, irregularity

    def elevation(self, x: FloatArray) -> FloatArray:
        base = 0.0 if self.irregularity is None else self.irregularity.elevation(x)
        return np.asarray(self.guideway.precamber(x) + base, dtype=float)

    def gradient(self, x: FloatArray) -> FloatArray:
        base = 0.0 if self.irregularity is None else self.irregularity.gradient(x)
        return np.asarray(self.guideway.precamber_gradient(x) + base, dtype=float)

    def breakpoints_m(self, lo: float, hi: float) -> FloatArray:
        span = self.guideway.beam.span.span_length_m
        piers = self.guideway.start_m + span * np.arange(
            self.guideway.beam.n_spans * self.guideway.n_beams + 1
        )
        finder = getattr(self.irregularity, "breakpoints_m", None)
        inner = np.asarray(finder(lo, hi), dtype=float) if callable(finder) else np.zeros(0)
        return np.concatenate([piers[(piers >= lo) & (piers <= hi)], inner])


@dataclasses.dataclass(frozen=True, kw_only=True)
class CoupledResponse(ResultAccessors):
    """Result of a coupled run (the accessors of
    :class:`~guideway.solvers.results.SolverResult`; ``psd`` is a Welch estimate of the
    vehicle outputs' histories over ``window_s`` and needs ``store_history=True``).

    Attributes
    ----------
    rms
        RMS over ``window_s`` of every vehicle output (Dataset as the other solvers).
    peak
        Largest ``|y|`` over the window of every vehicle output.
    max_deflection_m
        Largest downward deflection [m] at each midspan over the whole run (dim ``midspan``).
    max_moment_n_m
        Largest sagging bending moment [N m] at each midspan over the run.
    history
        Time histories (vehicle outputs, ``deflection`` and bending ``moment`` at midspans,
        suspension ``force``, absolute body ``displacement`` at every point [m, up] and each
        car's ``heave`` [m] and ``pitch`` [rad]), or None when ``store_history=False``
        (memory then does not grow with the steps).
    duration_s
        How long the run lasted [s] (its last step may be shortened to end there).
    windows
        A :class:`CoupledWindow` (RMS, peaks, largest midspan deflection) for each of the
        ``windows_s`` asked of :meth:`CoupledSolver.solve`, without keeping histories.
    """

    rms: xr.Dataset
    peak: xr.Dataset
    max_deflection_m: xr.DataArray
    max_moment_n_m: xr.DataArray
    window_s: tuple[float, float]
    time_step_s: float
    history: xr.Dataset | None
    duration_s: float = 0.0
    windows: tuple[CoupledWindow, ...] = ()

    @functools.cached_property
    def psd(self) -> xr.Dataset:
        """Welch PSD estimates of the vehicle outputs over ``window_s``."""
        if self.history is None:
            raise SolverError(
                "the run kept no history (store_history=False): a PSD needs the history"
            )
        t = self.history["time"].values
        tol = 1e-9 * self.time_step_s
        inside = (t >= self.window_s[0] - tol) & (t <= self.window_s[1] + tol)
        outputs = self.history[[str(v) for v in self.rms.data_vars]].isel(time=inside)
        return history_psd(outputs)


#: ``stop_when`` of a run: called with the windows completed so far, True ends the run
StopWhen = Callable[[tuple[CoupledWindow, ...]], bool]


def _response(run: RunEnd, plan: _RunPlan) -> CoupledResponse:
    """The :class:`CoupledResponse` of a finished run (stopped at ``run.end_s`` with
    ``run.n_windows`` of its ``windows_s`` completed: its own RMS over what it ran)."""
    acc = run.acc
    rms, peaks = acc.window_datasets(0, over_samples=run.end_s < plan.duration_s)
    max_d, max_m = acc.maxima()
    return CoupledResponse(
        rms=rms, peak=peaks, max_deflection_m=max_d, max_moment_n_m=max_m,
        window_s=plan.windows_s[0], time_step_s=plan.dt,
        history=acc.history(run.end_s, plan.dt), duration_s=run.end_s,
        windows=tuple(acc.window(i) for i in range(1, 1 + run.n_windows)),
    )  # fmt: skip


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class CoupledCase:
    """One case of :meth:`CoupledSolver.solve_batch`: the arguments of
    :meth:`CoupledSolver.solve` (speed [m/s], run-in [m], duration [s], windows [s])."""

    vehicle: Car | Train
    guideway: Guideway
    speed_m_per_s: float
    run_in_m: float | None = None
    duration_s: float | None = None
    window_s: tuple[float, float] | None = None
    irregularity: GuidewayProfile | None = None
    windows_s: tuple[tuple[float, float], ...] = ()
    stop_when: StopWhen | None = None
    #: this case's step [s] (default: the solver's ``time_step_s`` or its default step)
    time_step_s: float | None = None


@dataclasses.dataclass(frozen=True, kw_only=True)
class CoupledBatchResponse:
    """Results of :meth:`CoupledSolver.solve_batch`, labelled by a ``case`` dimension.

    Attributes
    ----------
    rms, peak
        RMS and largest ``|y|`` of every vehicle output over each case's ``window_s``
        (dims ``case`` and the outputs' own).
    max_deflection_m, max_moment_n_m
        Largest midspan deflection [m, down] and sagging moment [N m] over each run (dims
        ``case, midspan``).
    responses
        The :class:`CoupledResponse` of every case, in order (windows, histories).
    """

    rms: xr.Dataset
    peak: xr.Dataset
    max_deflection_m: xr.DataArray
    max_moment_n_m: xr.DataArray
    responses: tuple[CoupledResponse, ...]

    @classmethod
    def of(cls, responses: tuple[CoupledResponse, ...], labels: list[Any]) -> CoupledBatchResponse:
        """The responses stacked along ``case`` (labels ``labels``)."""
        case = pd.Index(labels, name="case")

        def stack(objs: list[Any]) -> Any:
            return xr.concat(objs, dim=case, coords="minimal", compat="override",
                             combine_attrs="drop_conflicts")  # fmt: skip

        return cls(
            rms=stack([r.rms for r in responses]), peak=stack([r.peak for r in responses]),
            max_deflection_m=stack([r.max_deflection_m for r in responses]),
            max_moment_n_m=stack([r.max_moment_n_m for r in responses]), responses=responses,
        )  # fmt: skip

    def __len__(self) -> int:
        return len(self.responses)

    def __getitem__(self, index: int) -> CoupledResponse:
        return self.responses[index]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class CoupledSolver:
    """Coupled time integration (see the module docstring).

    Parameters
    ----------
    time_step_s
        Fixed step [s]; default :func:`default_time_step`: 1/40 of the vehicle's shortest
        period, 1/100 of the second beam mode's, at most 1/200 of a span crossing, and 1/60
        of the highest retained beam mode's period when a damper acts between a suspension
        and the guideway (it passes the beam's velocity under the pad into the body).
    spectral_radius
        ``rho_inf`` in [0, 1] of the generalised-alpha method (module docstring): 1 has no
        numerical damping, 0 the most.
    coupling
        False: beams carry the static weights only; the vehicle rides a rigid guideway.
    store_history
        Keep time histories (memory grows with the steps); metrics are always accumulated.
    standard_gravity
        ``g`` [m/s^2] for the static weights.
    points_m
        Extra body points for acceleration.
    engine
        ``"compiled"`` (default): the steps compiled with numba
        (:mod:`guideway.solvers.coupled_batch_kernel`), a step costs about its arithmetic;
        ``"numpy"``: the same steps vectorised over batches of steps with numpy (the
        reference the compiled steps are tested against; results agree to rounding).
    """

    time_step_s: float | None = None
    coupling: bool = True
    store_history: bool = True
    standard_gravity: float = 9.81
    points_m: tuple[float, ...] = ()
    spectral_radius: float = 0.8
    engine: str = "compiled"

    def __post_init__(self) -> None:
        check_in_range("spectral_radius", self.spectral_radius, 0.0, 1.0)
        if self.engine not in _ENGINES:
            raise GuidewayValueError("engine", self.engine, f"must be one of {sorted(_ENGINES)}")

    def solve(
        self,
        vehicle: Car | Train,
        guideway: Guideway,
        *,
        speed_m_per_s: float,
        run_in_m: float | None = None,
        duration_s: float | None = None,
        window_s: tuple[float, float] | None = None,
        irregularity: GuidewayProfile | None = None,
        windows_s: Sequence[tuple[float, float]] = (),
        stop_when: StopWhen | None = None,
    ) -> CoupledResponse:
        """Run the train over the guideway.

        The train starts at rest in static equilibrium on a rigid approach, its front pad
        ``run_in_m`` before the first beam (default: just enough for the whole train), and
        runs for ``duration_s`` (default: until its last pad has left the last beam).
        RMS and peaks are over ``window_s`` (default: the whole run); ``windows_s`` asks for
        the metrics of more windows (:attr:`CoupledResponse.windows`). ``irregularity`` is any
        profile with ``elevation(x)`` and ``gradient(x)`` added to the guideway.

        ``stop_when`` (windows in order of their ends) is called with the windows completed so
        far each time one completes; when it returns True the run ends there (at that
        window's end): ``duration_s`` is then the time reached, ``windows`` the completed
        ones, and the run's own RMS is over ``window_s`` up to that time.
        """
        case = CoupledCase(
            vehicle=vehicle, guideway=guideway, speed_m_per_s=speed_m_per_s, run_in_m=run_in_m,
            duration_s=duration_s, window_s=window_s, irregularity=irregularity,
            windows_s=tuple(windows_s), stop_when=stop_when,
        )  # fmt: skip
        system, plan = self._prepare(case)
        return _response(self._run(system, plan, stop_when), plan)

    def solve_batch(
        self, cases: Sequence[CoupledCase], *, labels: Sequence[Any] | None = None
    ) -> CoupledBatchResponse:
        """Run every case (the arguments of :meth:`solve` each) and label the results by a
        ``case`` dimension (``labels``, default ``0 .. n - 1``).

        With the compiled engine, cases sharing a structure (the same vehicle layout and
        guideway layout: degrees of freedom, suspensions, outputs, beams and modes per beam;
        speeds, spans, designs, windows and irregularities may differ) are stepped together:
        one compiled call per chunk of 1,024 samples advances every case
        (:mod:`guideway.solvers.coupled_batch`); each case keeps its own step, kinks and
        windows, so its results are those of :meth:`solve` (equal to rounding); a case with
        ``stop_when`` leaves the batch when it says so. Memory without histories:
        O(cases x unknowns), independent of the steps."""
        cases = list(cases)
        if not cases:
            raise GuidewayValueError("cases", cases, "needs at least one CoupledCase")
        for i, case in enumerate(cases):
            if not isinstance(case, CoupledCase):
                raise GuidewayValueError(f"cases[{i}]", case, "must be a CoupledCase")
        names = list(range(len(cases))) if labels is None else list(labels)
        if len(names) != len(cases) or len(set(names)) != len(names):
            raise GuidewayValueError(
                "labels", labels, f"needs {len(cases)} distinct labels, one per case"
            )
        prepared = [self._prepare(case) for case in cases]
        method = AlphaMethod.from_spectral_radius(self.spectral_radius)
        for (_, plan), case in zip(prepared, cases, strict=True):
            _check_stop(plan, case.stop_when)
        if self.engine == "compiled":
            runs = run_compiled([s for s, _ in prepared], [p for _, p in prepared], method,
                                self.store_history, [c.stop_when for c in cases])  # fmt: skip
        else:
            runs = [
                self._run(system, plan, case.stop_when)
                for (system, plan), case in zip(prepared, cases, strict=True)
            ]
        responses = tuple(
            _response(run, plan) for run, (_, plan) in zip(runs, prepared, strict=True)
        )
        return CoupledBatchResponse.of(responses, names)

    def _prepare(self, case: CoupledCase) -> tuple[CoupledSystem, _RunPlan]:
        """The system and the plan of one case."""
        speed = check_positive("speed_m_per_s", case.speed_m_per_s)
        guideway, irregularity = case.guideway, case.irregularity
        if guideway.precamber_m != 0.0:
            irregularity = _WithPrecamber(guideway, irregularity)
        model = assemble(as_train(case.vehicle), points_m=self.points_m)
        origin0, duration = _start_and_duration(
            model, guideway, speed, case.run_in_m, case.duration_s
        )
        system = CoupledSystem.build(
            model, guideway, speed_m_per_s=speed, origin0_m=origin0, irregularity=irregularity,
            coupling=self.coupling, standard_gravity=self.standard_gravity,
        )  # fmt: skip
        plan = self._plan(system, duration, case.window_s, case.windows_s, case.time_step_s)
        return system, plan

    def time_step(self, vehicle: Car | Train, guideway: Guideway, *, speed_m_per_s: float) -> float:
        """The step [s] a run of ``vehicle`` over ``guideway`` at ``speed_m_per_s`` uses:
        ``time_step_s`` or :func:`default_time_step`."""
        model = assemble(as_train(vehicle), points_m=self.points_m)
        speed = check_positive("speed_m_per_s", speed_m_per_s)
        return self._time_step(model, guideway, speed)

    def _time_step(self, model: LinearModel, guideway: Guideway, speed: float) -> float:
        poles = vehicle_poles(model, finite_run=True)
        modes = guideway.beam.modes()
        cgg = model.input_self_damping[0]
        dt = self.time_step_s or default_time_step(
            f_vehicle_hz=float(np.abs(poles).max()) / (2 * np.pi),
            f_beam2_hz=float(modes.omega[min(1, modes.n_modes - 1)]) / (2 * np.pi),
            f_beam_max_hz=float(modes.omega[-1]) / (2 * np.pi),
            damped_to_guideway=bool(self.coupling and np.any(cgg != 0.0)),
            span_crossing_s=guideway.beam.span.span_length_m / speed,
        )  # fmt: skip
        return check_positive("time_step_s", dt)

    def _plan(
        self, system: CoupledSystem, duration: float, window_s: tuple[float, float] | None,
        windows_s: Sequence[tuple[float, float]], time_step_s: float | None = None,
    ) -> _RunPlan:  # fmt: skip
        """The step (the case's, the solver's or :func:`default_time_step`), the steps and
        the windows."""
        dt = (
            check_positive("time_step_s", time_step_s)
            if time_step_s is not None
            else self._time_step(system.model, system.guideway, system.speed_m_per_s)
        )
        # a shortened final step ends the run at duration_s exactly
        n_steps = max(1, int(np.ceil(duration / dt - 1e-9)))
        windows = [_window("window_s", (0.0, duration) if window_s is None else window_s, duration)]
        windows += [_window(f"windows_s[{i}]", w, duration) for i, w in enumerate(windows_s)]
        return _RunPlan(dt, n_steps, duration, windows)

    def _run(
        self, system: CoupledSystem, plan: _RunPlan, stop_when: StopWhen | None = None
    ) -> RunEnd:
        """Step the run chunk by chunk, each chunk's samples into the accumulator (chunks
        end at window ends when ``stop_when`` may stop the run there)."""
        _check_stop(plan, stop_when)
        method = AlphaMethod.from_spectral_radius(self.spectral_radius)
        if self.engine == "compiled":
            return run_compiled([system], [plan], method, self.store_history, [stop_when])[0]
        acc = RunAccumulator(system, plan.windows_s, self.store_history)
        state, first = initial_state(system)
        acc.add(first.t, system.outputs(first.d, first.v, first.qdd, first.ops))
        # kinks of the inputs (profile breakpoints, beam ends under point pads): steps end on
        # them, and restart from the one-sided limits after them
        breaks = input_breaks(
            system.irregularity, system.guideway, system.model.input_positions_m,
            system.model.pad_lengths_m, system.origin0_m, system.speed_m_per_s, plan.duration_s,
        )  # fmt: skip
        watch = WindowWatch(plan, stop_when)
        for c0, c1 in chunk_ranges(plan, _CHUNK, watch.cuts):
            idx = np.arange(c0, c1)
            t_before = float(plan.times_of(idx[:1] - 1)[0])
            tc, is_break = chunk_times(plan.times_of(idx), t_before, breaks, plan.dt)
            state, out = step_chunk(system, state, tc, is_break, t_before, plan.dt, method)
            acc.add(out.t, system.outputs(out.d, out.v, out.qdd, out.ops))
            if watch.stops(acc, float(out.t[-1])):
                return RunEnd(acc, float(out.t[-1]), watch.n_done)
        return RunEnd(acc, plan.duration_s, len(plan.windows_s) - 1)


def _check_stop(plan: _RunPlan, stop_when: StopWhen | None) -> None:
    """``windows_s`` in order of their ends when a run may stop at them."""
    ends = [w[1] for w in plan.windows_s[1:]]
    if stop_when is not None and ends != sorted(ends):
        raise GuidewayValueError(
            "windows_s", plan.windows_s[1:], "must be in order of their ends with stop_when"
        )


def _window(name: str, window: Any, duration: float) -> tuple[float, float]:
    """A ``(start, end)`` window [s] within ``[0, duration]``, or a clear error."""
    try:
        start, end = (float(w) for w in window)
    except (TypeError, ValueError):
        raise GuidewayValueError(name, window, "must be a (start_s, end_s) pair") from None
    if not (0.0 <= start < end <= duration + 1e-12):
        raise GuidewayValueError(name, window, f"must lie within [0, {duration:.4g}] s")
    return start, end


def _start_and_duration(
    model: LinearModel, guideway: Guideway, speed: float, run_in_m: float | None,
    duration_s: float | None,
) -> tuple[float, float]:  # fmt: skip
    """The train-axis origin at ``t = 0`` (its front pad ``run_in_m`` before the first beam)
    and the run's duration (default: until its last pad has left the last beam)."""
    x_in, pads = model.input_positions_m, model.pad_lengths_m
    front = float(np.max(x_in + 0.5 * pads))
    rear = float(np.min(x_in - 0.5 * pads))
    length = front - rear
    run_in = length + 1e-6 if run_in_m is None else check_positive("run_in_m", run_in_m)
    if run_in < length:
        raise GuidewayValueError(
            "run_in_m",
            run_in,
            f"the train ({length:.3g} m pad to pad) must start off the flexible guideway: "
            f"needs run_in_m >= {length:.3g}",
        )
    origin0 = guideway.start_m - run_in - front
    if duration_s is None:
        return origin0, (guideway.end_m - (origin0 + rear)) / speed
    return origin0, check_positive("duration_s", duration_s)


#: steps per period of the second beam mode, and of the highest retained one when a damper
#: acts between the vehicle and the guideway (the accuracy contract of CoupledSolver)
STEPS_PER_PERIOD_BEAM2 = 100.0
STEPS_PER_PERIOD_BEAM_MAX = 60.0


def default_time_step(
    *, f_vehicle_hz: float, f_beam2_hz: float, f_beam_max_hz: float, damped_to_guideway: bool,
    span_crossing_s: float,
) -> float:  # fmt: skip
    """The default step of :class:`CoupledSolver` [s]: 1/40 of the vehicle's shortest
    period, 1/100 of the second beam mode's period, at most 1/200 of a span crossing and,
    when a damper connects a suspension to the guideway (``B_u`` of Models III-IV, ``B_s``
    of Model I), 1/60 of the period of the highest retained beam mode: the damper passes
    the beam's velocity under the pad, high modes included, straight into the body."""
    dt = min(
        1.0 / (40.0 * f_vehicle_hz),
        1.0 / (STEPS_PER_PERIOD_BEAM2 * f_beam2_hz),
        span_crossing_s / 200.0,
    )
    if damped_to_guideway:
        dt = min(dt, 1.0 / (STEPS_PER_PERIOD_BEAM_MAX * f_beam_max_hz))
    return dt
