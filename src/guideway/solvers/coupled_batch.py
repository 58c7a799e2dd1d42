"""Compiled coupled runs of a batch of cases that share a structure.

:func:`run_compiled` steps the :class:`~guideway.solvers.coupled_system.CoupledSystem` of
every case (each with its own step, sample times, kinks and windows:
:class:`RunPlan`) chunk by chunk; one compiled call
(:func:`~guideway.solvers.coupled_batch_kernel.batch_steps`) advances every case over its
chunk, pad operators, outputs and metrics included, so the Python work per chunk is paid
once for the batch. A single run is a batch of one: the two give the same numbers. The
metrics land in one :class:`~guideway.solvers.coupled_record.RunAccumulator` per case.

Cases share a structure when their vehicles have the same degrees of freedom, suspensions,
outputs and body points, and their guideways the same number of beams, modes per beam and
mode representation (closed form, or finite elements on the same nodes); speeds, spans
(``y*``, ``f*``), designs, run-ins, durations, windows and irregularities may differ.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError
from guideway.solvers.coupled_batch_kernel import batch_steps, record_sample
from guideway.solvers.coupled_record import CoupledWindow, RunAccumulator
from guideway.solvers.coupled_stepper import AlphaMethod, chunk_times, initial_state, input_breaks
from guideway.solvers.coupled_system import CoupledSystem, Samples

__all__ = ["RunEnd", "RunPlan", "WindowWatch", "chunk_ranges", "run_compiled"]

FloatArray = npt.NDArray[np.floating[Any]]

#: sample times per chunk and case (memory per chunk: O(chunk x cases), not O(steps))
CHUNK = 1024


class RunPlan(NamedTuple):
    """The times of a run: step, number of steps, duration and the RMS windows [s]."""

    dt: float
    n_steps: int
    duration_s: float
    windows_s: list[tuple[float, float]]

    def times_of(self, i: npt.NDArray[np.intp]) -> FloatArray:
        """Sample times: ``i dt``, the last one ``duration`` (a shortened final step)."""
        return np.where(
            i == self.n_steps, self.duration_s, np.minimum(i * self.dt, self.duration_s)
        )


class RunEnd(NamedTuple):
    """A finished run: its accumulator, the time reached [s] and how many of its extra
    windows (``windows_s``) completed (all, unless a ``stop_when`` ended it early)."""

    acc: RunAccumulator
    end_s: float
    n_windows: int


class WindowWatch:
    """Asks ``stop_when`` (None: never) after each completed extra window of ``plan``
    whether the run ends there; ``cuts`` are the samples after which chunks must end so
    that a run can stop exactly at a window's end."""

    def __init__(
        self, plan: RunPlan, stop_when: Callable[[tuple[CoupledWindow, ...]], bool] | None
    ) -> None:
        self.plan, self.stop_when = plan, stop_when
        self.ends = np.array([w[1] for w in plan.windows_s[1:]])
        self.cuts = (
            np.ceil(self.ends / plan.dt - 1e-9).astype(np.int64)
            if stop_when is not None
            else np.zeros(0, np.int64)
        )
        self.completed: list[CoupledWindow] = []

    @property
    def n_done(self) -> int:
        return len(self.completed)

    def stops(self, acc: RunAccumulator, t_s: float) -> bool:
        """True when the run (its samples up to ``t_s`` in ``acc``) ends here."""
        if self.stop_when is None:
            return False
        done = int(np.count_nonzero(self.ends <= t_s + 1e-9 * self.plan.dt))
        if done <= len(self.completed):
            return False
        self.completed += [acc.window(i) for i in range(1 + len(self.completed), 1 + done)]
        return bool(self.stop_when(tuple(self.completed)))


def chunk_ranges(plan: RunPlan, chunk: int, cuts: npt.NDArray[np.int64]) -> list[tuple[int, int]]:
    """Sample ranges ``[c0, c1)`` of at most ``chunk`` samples covering 1..n, a range
    ending after each of the ``cuts`` samples."""
    ends = sorted({*range(chunk, plan.n_steps, chunk), *cuts[cuts < plan.n_steps].tolist()})
    bounds = [1, *(e + 1 for e in ends), plan.n_steps + 1]
    out = []
    for c0, c1 in itertools.pairwise(bounds):
        out += [(a, min(a + chunk, c1)) for a in range(c0, c1, chunk)]
    return out


def _structure(system: CoupledSystem) -> tuple[Any, ...]:
    """What cases stepped together must share."""
    model, modes = system.model, system.modes
    nodes = modes._nodes
    return (
        model.n_dof, model.input_positions_m.size, tuple(model.outputs),
        system.displacement_rows.shape[0], system.guideway.beam_starts_m().size,
        modes.n_modes, modes._closed_form_span is None, None if nodes is None else nodes.size,
        system.midspans_m.size,
    )  # fmt: skip


def check_structure(systems: Sequence[CoupledSystem]) -> None:
    """A clear error naming the first case whose structure differs from case 0's."""
    first = _structure(systems[0])
    names = (
        "vehicle degrees of freedom", "suspensions", "outputs", "body points", "beams",
        "modes per beam", "mode representation", "finite-element nodes", "midspans",
    )  # fmt: skip
    for i, system in enumerate(systems[1:], start=1):
        for name, a, b in zip(names, first, _structure(system), strict=True):
            if a != b:
                raise GuidewayValueError(
                    f"cases[{i}]", f"{name} {b}",
                    f"cases stepped together must share a structure: case 0 has {name} {a}",
                )  # fmt: skip


def _geometry(systems: Sequence[CoupledSystem]) -> tuple[Any, ...]:
    """The ``geo`` tuple of :mod:`~guideway.solvers.coupled_batch_kernel`."""
    c = np.ascontiguousarray
    modes = [s.modes for s in systems]
    nm = modes[0].n_modes
    closed = modes[0]._closed_form_span is not None
    pads = [s.model.pad_lengths_m for s in systems]
    lengths = [s.guideway.beam.length_m for s in systems]
    slots = max(
        max(2, math.ceil(float(p.max()) / L) + 1) for p, L in zip(pads, lengths, strict=True)
    )
    nodes = c([np.zeros(1) if closed else m._nodes for m in modes])
    dofs = c([np.zeros((1, 2, nm)) if closed else m._dofs for m in modes])
    integrals = c([np.zeros((1, nm)) if closed else m._node_integrals for m in modes])
    return (
        np.array([s.speed_m_per_s for s in systems]), np.array([s.origin0_m for s in systems]),
        c([s.model.input_positions_m for s in systems]), c(pads),
        np.array([s.guideway.start_m for s in systems]), np.array(lengths),
        np.array([m._closed_form_span or 0.0 for m in modes]), nodes, dofs,
        integrals, systems[0].guideway.beam_starts_m().size, closed, slots,
    )  # fmt: skip


def _sparse_rows(systems: Sequence[CoupledSystem]) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """The output rows ``y = [W_u, W_v, Y_q, Y_v, Y_a] [u, u', q, q', q'']`` of every case as
    values and columns of their nonzeros ``(B, outputs, K)`` (columns ``-1`` past the end)."""
    dense = [
        np.hstack([s.model.w_u, s.model.w_v, s.model.y_q[0], s.model.y_v[0], s.model.y_a[0]])
        for s in systems
    ]
    width = max(1, max(int((d != 0.0).sum(axis=1).max(initial=0)) for d in dense))
    vals = np.zeros((len(dense), dense[0].shape[0], width))
    cols = np.full(vals.shape, -1, dtype=np.int64)
    for b, d in enumerate(dense):
        for o, row in enumerate(d):
            nz = np.flatnonzero(row)
            vals[b, o, : nz.size], cols[b, o, : nz.size] = row[nz], nz
    return vals, cols


def _nonzero_columns(*rows: FloatArray) -> npt.NDArray[np.int64]:
    """Per row the range ``[first, last + 1)`` holding every nonzero of the ``rows``
    arrays ``(midspans, beam modes)`` (a midspan sees its own beam's modes)."""
    nonzero = np.any(np.stack(rows) != 0.0, axis=0)
    out = np.zeros((nonzero.shape[0], 2), dtype=np.int64)
    for s, row in enumerate(nonzero):
        where = np.flatnonzero(row)
        if where.size:
            out[s] = where[0], where[-1] + 1
    return out


def stacked(systems: Sequence[CoupledSystem]) -> tuple[Any, ...]:
    """``veh, beams, geo, mid`` of the kernel: every case's arrays along a leading axis."""

    def c(f: Any) -> FloatArray:
        return np.ascontiguousarray(np.stack([np.asarray(f(s), dtype=float) for s in systems]))

    veh = (
        c(lambda s: s.model.mass[0]), c(lambda s: np.linalg.inv(s.model.mass[0])),
        c(lambda s: s.model.damping[0]), c(lambda s: s.model.stiffness[0]),
        c(lambda s: s.model.input_stiffness[0]), c(lambda s: s.model.input_damping[0]),
        c(lambda s: s.model.input_self_stiffness[0]), c(lambda s: s.model.input_self_damping[0]),
        c(lambda s: s.weights_n),
        *_sparse_rows(systems), c(lambda s: s.displacement_rows),
    )  # fmt: skip
    beams = (c(lambda s: s.beam_mass), c(lambda s: s.beam_damping), c(lambda s: s.beam_stiffness))
    mid = (c(lambda s: s.mid_shape), c(lambda s: s.mid_curvature),
           c(lambda s: s.guideway.beam.span.bending_stiffness_n_m2),
           np.stack([_nonzero_columns(s.mid_shape, s.mid_curvature) for s in systems]))  # fmt: skip
    return veh, beams, _geometry(systems), mid


def _metric_arrays(systems: Sequence[CoupledSystem], plans: Sequence[RunPlan]) -> tuple[Any, ...]:
    """Empty metrics of every case (:func:`~guideway.solvers.coupled_batch_kernel._accumulate`);
    windows past a case's own are never entered."""
    n_b, n_w = len(systems), max(len(p.windows_s) for p in plans)
    n_out, n_mid = len(systems[0].model.outputs), systems[0].midspans_m.size
    win = np.full((n_b, n_w, 2), np.inf)
    for b, plan in enumerate(plans):
        win[b, : len(plan.windows_s)] = plan.windows_s
    times = np.zeros((n_b, n_w, 4))
    times[..., :2] = np.nan
    return (
        win, times, np.zeros((n_b, n_w, n_out)), np.zeros((n_b, n_w, n_out)),
        np.zeros((n_b, n_w, n_out)), np.full((n_b, n_w, n_mid), -np.inf),
        np.full((n_b, 2, n_mid), -np.inf),
    )  # fmt: skip


def _sample_arrays(system: CoupledSystem, lead: tuple[int, ...]) -> tuple[FloatArray, ...]:
    """``(y, deflection, force, displacement, moment)`` arrays with leading dims ``lead``."""
    n_mid = system.midspans_m.size
    sizes = (len(system.model.outputs), n_mid, system.model.input_positions_m.size,
             system.displacement_rows.shape[0], n_mid)  # fmt: skip
    return tuple(np.zeros((*lead, n)) for n in sizes)


class _Batch:
    """The cases of one :func:`run_compiled` call and their kernel arrays."""

    def __init__(self, systems: Sequence[CoupledSystem], plans: Sequence[RunPlan],
                 method: AlphaMethod, keep_history: bool) -> None:  # fmt: skip
        check_structure(systems)
        self.systems, self.plans, self.keep = list(systems), list(plans), keep_history
        self.coupling = systems[0].coupling
        self.arrays = stacked(systems)
        self.coef = np.array(method, dtype=np.float64)
        self.metrics = _metric_arrays(systems, plans)
        self.accs = [
            RunAccumulator(s, p.windows_s, keep_history)
            for s, p in zip(systems, plans, strict=True)
        ]
        self.breaks = [
            input_breaks(s.irregularity, s.guideway, s.model.input_positions_m,
                         s.model.pad_lengths_m, s.origin0_m, s.speed_m_per_s, p.duration_s)
            for s, p in zip(systems, plans, strict=True)
        ]  # fmt: skip
        n = systems[0].n
        self.state = np.zeros((len(systems), 4, n))
        for b, system in enumerate(systems):
            state, first = initial_state(system)
            self.state[b] = np.stack(state)
            one = self.record(b, 0.0, 0.0, first.ops.z[0], first.ops.zd[0])
            if keep_history:
                self.accs[b].keep(np.zeros(1), Samples(*(x[None] for x in one)))

    def record(self, b: int, t_ops: float, t: float, z: FloatArray, zd: FloatArray
               ) -> tuple[FloatArray, ...]:  # fmt: skip
        """Record case ``b``'s state as the sample at ``t`` (operators of ``t_ops``); its
        outputs."""
        one = _sample_arrays(self.systems[b], ())
        veh, beams, geo, mid = self.arrays
        record_sample(b, t_ops, t, self.state[b], np.ascontiguousarray(z),
                      np.ascontiguousarray(zd), veh, beams, geo, mid, self.coupling, one,
                      self.metrics)  # fmt: skip
        return one

    def chunk(self, starts: list[int], stops: list[int]) -> tuple[Any, ...]:
        """Sample times ``(B, T)``, kinks, counts, previous times and inputs of each case's
        next chunk, uniform samples ``starts[b]`` to ``stops[b]`` (excluded; cases past
        their end: no samples)."""
        items: list[tuple[Any, Any, float]] = []
        for plan, breaks, c0, c1 in zip(self.plans, self.breaks, starts, stops, strict=True):
            if c0 > plan.n_steps:
                items.append((np.zeros(0), np.zeros(0, bool), 0.0))
                continue
            idx = np.arange(c0, c1)
            t_before = float(plan.times_of(idx[:1] - 1)[0])
            items.append((*chunk_times(plan.times_of(idx), t_before, breaks, plan.dt), t_before))
        width = max(1, max(tc.size for tc, _, _ in items))
        n_b, m_in = len(items), self.systems[0].model.input_positions_m.size
        tc, brk = np.zeros((n_b, width)), np.zeros((n_b, width), bool)
        z, zd = np.zeros((n_b, width, m_in)), np.zeros((n_b, width, m_in))
        count = np.array([t.size for t, _, _ in items], dtype=np.int64)
        for b, (times, kinks, _) in enumerate(items):
            tc[b, : times.size], brk[b, : times.size] = times, kinks
            if times.size and self.systems[b].irregularity is not None:
                t_ops = times - 1e-9 * self.plans[b].dt * kinks
                z[b, : times.size], zd[b, : times.size] = self.systems[b].irregularity_inputs(t_ops)
        return tc, brk, count, np.array([t for _, _, t in items]), z, zd

    def restart(self, b: int, i: int, tc: FloatArray, out: tuple[FloatArray, ...]) -> None:
        """Case ``b`` after the kink at its sample ``i``: consistent accelerations from the
        right limits, and that sample recorded with them."""
        system, t = self.systems[b], float(tc[b, i])
        t_right = t + 1e-9 * self.plans[b].dt
        ops = system.operators(np.array([t_right]))
        self.state[b, 2], self.state[b, 3] = system.consistent(
            self.state[b, 0], self.state[b, 1], ops
        )
        one = self.record(b, t_right, t, ops.z[0], ops.zd[0])
        if self.keep:
            for full, value in zip(out, one, strict=True):
                full[b, i] = value

    def step_chunk(self, starts: list[int], stops: list[int]) -> None:
        """Every case over its next chunk (kinks: restart and continue)."""
        tc, brk, count, t_before, z, zd = self.chunk(starts, stops)
        dt = np.array([p.dt for p in self.plans])
        eps = 1e-9 * dt
        lead = (len(self.systems), tc.shape[1] if self.keep else 1)
        out = _sample_arrays(self.systems[0], lead)
        pos, handled = np.zeros(len(self.systems), np.int64), np.full(len(self.systems), -1)
        veh, beams, geo, mid = self.arrays
        while True:
            batch_steps(self.state, pos, count, tc, brk, t_before, eps, dt, z, zd, veh, beams,
                        geo, mid, self.coef, self.coupling, self.keep, out,
                        self.metrics)  # fmt: skip
            stopped = [b for b in range(len(pos)) if pos[b] > 0 and brk[b, pos[b] - 1]
                       and handled[b] != pos[b] - 1]  # fmt: skip
            for b in stopped:
                self.restart(b, int(pos[b] - 1), tc, out)
                handled[b] = pos[b] - 1
            if not stopped:
                break
        if self.keep:
            for b, acc in enumerate(self.accs):
                if count[b]:
                    acc.keep(tc[b, : count[b]], Samples(*(o[b, : count[b]].copy() for o in out)))

    def load(self, b: int) -> RunAccumulator:
        """Case ``b``'s accumulator, its metrics so far loaded from the kernel's arrays."""
        _, times, sums, peaks, _, wdefl, maxima = self.metrics
        acc = self.accs[b]
        for w, stats in enumerate(acc.windows):
            stats.sum_sq, stats.peak = sums[b, w].copy(), peaks[b, w].copy()
            stats.max_deflection = wdefl[b, w].copy()
            stats.first_s, stats.last_s = float(times[b, w, 0]), float(times[b, w, 1])
        acc.max_deflection[:], acc.max_moment[:] = maxima[b, 0], maxima[b, 1]
        return acc


def run_compiled(
    systems: Sequence[CoupledSystem], plans: Sequence[RunPlan], method: AlphaMethod,
    keep_history: bool,
    stop_when: Sequence[Callable[[tuple[CoupledWindow, ...]], bool] | None] | None = None,
) -> list[RunEnd]:  # fmt: skip
    """Run every case (``systems[b]`` over ``plans[b]``) with the compiled batch kernel
    until its end or until its ``stop_when[b]`` ends it at a window's end (the case then
    leaves the batch); each one's accumulator (metrics; histories with ``keep_history``),
    time reached and completed windows."""
    batch = _Batch(systems, plans, method, keep_history)
    watches = [WindowWatch(p, (stop_when or [None] * len(plans))[b]) for b, p in enumerate(plans)]
    ranges = [iter(chunk_ranges(p, CHUNK, w.cuts)) for p, w in zip(plans, watches, strict=True)]
    ends: list[RunEnd | None] = [None] * len(plans)
    while True:
        nxt = [next(r, None) if end is None else None for r, end in zip(ranges, ends, strict=True)]
        if all(n is None for n in nxt):
            break
        starts = [p.n_steps + 1 if n is None else n[0] for n, p in zip(nxt, plans, strict=True)]
        batch.step_chunk(starts, [p.n_steps + 1 if n is None else n[1]
                                  for n, p in zip(nxt, plans, strict=True)])  # fmt: skip
        for b, (n, plan, watch) in enumerate(zip(nxt, plans, watches, strict=True)):
            if n is not None and watch.stop_when is not None:
                t = float(plan.times_of(np.array([n[1] - 1]))[0])
                if watch.stops(batch.load(b), t):
                    ends[b] = RunEnd(batch.accs[b], t, watch.n_done)
    return [
        end or RunEnd(batch.load(b), plans[b].duration_s, len(plans[b].windows_s) - 1)
        for b, end in enumerate(ends)
    ]
