"""The stepper of a coupled run: generalised-alpha steps of a :class:`CoupledSystem`.

Pure functions of a :class:`StepState` (displacement, velocity, algorithmic acceleration
and the residual ``g = C v + K d - F`` of every unknown) and the system: :func:`step_chunk`
advances the state over a chunk of sample times and returns the samples' displacements,
velocities and vehicle accelerations with the new state; nothing is saved here (that is
the accumulator's job, :mod:`guideway.solvers.coupled_record`). The method and its
coefficients: module docstring of :mod:`guideway.solvers.coupled`.
"""

from __future__ import annotations

import itertools
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from guideway.models.beams import Guideway
from guideway.solvers.coupled_system import CoupledSystem, Operators

__all__ = [
    "AlphaMethod", "ChunkSamples", "StepState", "chunk_times", "coupled_steps", "free_modes",
    "initial_state", "input_breaks", "step_chunk",
]  # fmt: skip

FloatArray = npt.NDArray[np.floating[Any]]

#: largest number of entries of a batched (steps, s, s) operator array
_BATCH_ENTRIES = 32768


class AlphaMethod(NamedTuple):
    """Coefficients ``a_m, a_f, gamma, beta`` of the generalised-alpha method."""

    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float

    @classmethod
    def from_spectral_radius(cls, rho: float) -> AlphaMethod:
        """[Chung & Hulbert 1993] for the spectral radius at infinite frequency ``rho``."""
        alpha_m, alpha_f = (2.0 * rho - 1.0) / (rho + 1.0), rho / (rho + 1.0)
        gamma = 0.5 - alpha_m + alpha_f
        return cls(alpha_m, alpha_f, gamma, 0.25 * (1.0 - alpha_m + alpha_f) ** 2)


class StepState(NamedTuple):
    """State of every unknown ``(n,)``: displacement, velocity, algorithmic acceleration and
    the residual ``g = C v + K d - F`` of the equations."""

    d: FloatArray
    v: FloatArray
    a: FloatArray
    g: FloatArray


class ChunkSamples(NamedTuple):
    """A chunk's sample times ``t`` ``(T,)``, displacements ``d`` and velocities ``v``
    ``(T, n)``, vehicle accelerations of the equations ``qdd`` ``(T, vehicle dofs)`` and the
    operators there (right limits at kinks)."""

    t: FloatArray
    d: FloatArray
    v: FloatArray
    qdd: FloatArray
    ops: Operators


def initial_state(system: CoupledSystem) -> tuple[StepState, ChunkSamples]:
    """The state at ``t = 0`` (rest, static equilibrium) and its sample."""
    d, v = system.initial_state()
    ops = system.operators(np.zeros(1))
    a, g = system.consistent(d, v, ops)
    qdd = -np.linalg.inv(system.model.mass[0]) @ g[: system.n_vehicle]
    return StepState(d, v, a, g), ChunkSamples(np.zeros(1), d[None], v[None], qdd[None], ops)


def chunk_times(
    t_uni: FloatArray, t_before: float, breaks: FloatArray, dt: float
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """The step ends of a chunk: its sample times ``t_uni`` and the kinks of the inputs
    between ``t_before`` and them (a kink on a sample makes that sample a kink); and which
    are kinks."""
    inner = breaks[(breaks > t_before + 1e-6 * dt) & (breaks < t_uni[-1] + 1e-6 * dt)]
    on_sample = np.zeros(t_uni.size, bool)
    if inner.size:
        gap = np.abs(inner[:, None] - t_uni[None, :])
        near = gap.min(axis=1) < 1e-6 * dt
        on_sample[gap[near].argmin(axis=1)] = True
        inner = inner[~near]
    tc = np.concatenate([t_uni, inner])
    order = np.argsort(tc, kind="stable")
    is_break = np.concatenate([on_sample, np.ones(inner.size, bool)])[order]
    return tc[order], is_break


def _segments(
    masks: npt.NDArray[np.bool_], steps: FloatArray, is_break: npt.NDArray[np.bool_], nv: int,
    dt: float,
) -> list[int]:  # fmt: skip
    """Bounds of the runs of steps with the same beam modes under pads, the same step and
    no kink inside, cut into sub-runs of bounded memory (batched operators hold
    ``(steps, s, s)`` arrays)."""
    n_c = steps.size
    change = np.any(masks[1:] != masks[:-1], axis=1)
    change |= np.abs(np.diff(steps)) > 1e-9 * dt
    change |= is_break[:-1]
    bounds = [0, *(np.flatnonzero(change) + 1).tolist(), n_c]
    fine: list[int] = [0]
    for start, stop in itertools.pairwise(bounds):
        size = nv + int(masks[start].sum())
        batch = max(4, _BATCH_ENTRIES // (size * size))
        fine += [*range(start + batch, stop, batch), stop]
    return fine


def step_chunk(
    system: CoupledSystem, state: StepState, tc: FloatArray, is_break: npt.NDArray[np.bool_],
    t_before: float, dt: float, method: AlphaMethod,
) -> tuple[StepState, ChunkSamples]:  # fmt: skip
    """Steps from ``state`` at ``t_before`` to each of the times ``tc`` (kinks where
    ``is_break``: the operators are their left limits there, and the state restarts from
    the right limits after them)."""
    eps_t = 1e-9 * dt
    ops = system.operators(tc - eps_t * is_break)  # left limits at the kinks
    steps = np.diff(np.concatenate([[t_before], tc]))
    n_c, nv, n = tc.size, system.n_vehicle, system.n
    masks = (
        np.any(ops.p != 0.0, axis=2) if system.coupling else np.zeros((n_c, system.n_beam), bool)
    )
    rs, rds, qdds = np.empty((n_c, n)), np.empty((n_c, n)), np.empty((n_c, nv))
    mv_inv = np.linalg.inv(system.model.mass[0])
    for start, stop in itertools.pairwise(_segments(masks, steps, is_break, nv, dt)):
        seg = slice(start, stop)
        state = _step_segment(system, state, masks[start], ops.at(seg), float(steps[start]),
                              method, rs[seg], rds[seg], qdds[seg], mv_inv)  # fmt: skip
        if is_break[stop - 1]:  # restart from the right limits: consistent a, g
            right = system.operators(np.array([tc[stop - 1] + eps_t]))
            for full, one in zip(ops, right, strict=True):
                full[stop - 1] = one[0]
            a, g = system.consistent(state.d, state.v, right)
            state = StepState(state.d, state.v, a, g)
            qdds[stop - 1] = -mv_inv @ g[:nv]
    return state, ChunkSamples(tc, rs, rds, qdds, ops)


def _step_segment(
    system: CoupledSystem, state: StepState, mask: npt.NDArray[np.bool_], ops: Operators,
    h: float, method: AlphaMethod, rs: FloatArray, rds: FloatArray, qdds: FloatArray,
    mv_inv: FloatArray,
) -> StepState:  # fmt: skip
    """Equal steps ``h`` with the same beam modes under the pads; fills the samples
    ``rs, rds, qdds`` (views of the chunk's) and returns the state after the last."""
    nv = system.n_vehicle
    r, rd, rdd, g = (x.copy() for x in state)
    rows = np.flatnonzero(mask)
    free = nv + np.flatnonzero(~mask)
    sel = np.concatenate([np.arange(nv), nv + rows])
    m_red, c_red, k_red, f_red = system.reduced(rows, ops)
    # the vehicle and the beam modes under pads: coupled, step by step
    x0 = np.concatenate([r[sel], rd[sel], rdd[sel], g[sel]])
    xs = coupled_steps(x0, m_red, c_red, k_red, f_red, h, method)
    size = sel.size
    rs[:, sel], rds[:, sel] = xs[:, :size], xs[:, size : 2 * size]
    # the accelerations of the equations at t_i (second order, unlike a)
    qdds[:] = -xs[:, 3 * size : 3 * size + nv] @ mv_inv.T
    rdd[sel], g[sel] = xs[-1, 2 * size : 3 * size], xs[-1, 3 * size :]
    # beam modes under no pad: uncoupled, one constant 4x4 map per mode
    f_free = (
        None if system.coupling else np.einsum("tbm,m->tb", ops.p[:, free - nv], system.weights_n)
    )
    fm = free - nv
    xf = free_modes(
        np.stack([r[free], rd[free], rdd[free], g[free]], axis=1), system.beam_mass[fm],
        system.beam_damping[fm], system.beam_stiffness[fm], f_free, rs.shape[0], h, method,
    )  # fmt: skip
    rs[:, free], rds[:, free] = xf[:, :, 0], xf[:, :, 1]
    rdd[free], g[free] = xf[-1, :, 2], xf[-1, :, 3]
    return StepState(rs[-1].copy(), rds[-1].copy(), rdd, g)


def coupled_steps(
    x0: FloatArray, m: FloatArray, c: FloatArray, k: FloatArray, f: FloatArray, h: float,
    method: AlphaMethod,
) -> FloatArray:  # fmt: skip
    """States ``x = (d, v, a, g)`` ``(T, 4 s)`` after each of ``T`` generalised-alpha
    steps ``h`` (module docstring) from ``x0``, under the operators ``c, k`` ``(T, s, s)``,
    loads ``f`` ``(T, s)`` and mass ``m`` ``(s, s)`` of each step's end.

    With ``pd = d + h v + (1/2 - beta) h^2 a``, ``pv = v + (1 - gamma) h a`` and
    ``w = a_m M a + a_f g``: ``a+ = E^-1 ((1 - a_f)(F - C pv - K pd) - w)`` with
    ``E = (1 - a_m) M + (1 - a_f)(gamma h C + beta h^2 K)``, ``d+ = pd + beta h^2 a+``,
    ``v+ = pv + gamma h a+`` and ``g+ = -((1 - a_m) M a+ + w) / (1 - a_f)``: per step, the
    load term ``G u`` of ``u = (pd, pv, w)`` (``G`` assembled for all steps at once),
    ``E^-1`` and a constant linear map to the next ``u``: four matrix-vector products."""
    steps, s = f.shape
    alpha_m, alpha_f, gamma, beta = method
    c1, c2 = (0.5 - beta) * h * h, (1.0 - gamma) * h
    e_inv = np.linalg.inv(
        (1.0 - alpha_m) * m + (1.0 - alpha_f) * (gamma * h * c + beta * h * h * k)
    )
    eye, zero = np.eye(s), np.zeros((s, s))
    # the step needs only u = (pd, pv, w) of the state before it: a+ = E^-1 (load - G u)
    g_op = np.concatenate(
        [(1.0 - alpha_f) * k, (1.0 - alpha_f) * c, np.broadcast_to(eye, k.shape)], axis=2
    )
    load = (1.0 - alpha_f) * f
    ratio = alpha_f / (1.0 - alpha_f)
    # u of the next step: pd' = pd + h pv + (beta h^2 + gamma h^2 + c1) a+, pv' = pv + h a+,
    # w' = (a_m - ratio (1 - a_m)) M a+ - ratio w
    lin = np.block([[eye, h * eye, zero], [zero, eye, zero], [zero, zero, -ratio * eye]])
    new_a = np.vstack(
        [(beta + gamma) * h * h * eye + c1 * eye, h * eye, (alpha_m - ratio * (1.0 - alpha_m)) * m]
    )
    d0, v0, a0, g0 = x0[:s], x0[s : 2 * s], x0[2 * s : 3 * s], x0[3 * s :]
    u = np.concatenate([d0 + h * v0 + c1 * a0, v0 + c2 * a0, alpha_m * (m @ a0) + alpha_f * g0])
    us = np.empty((steps, 3 * s))
    acc = np.empty((steps, s))
    for i in range(steps):
        us[i] = u
        a = e_inv[i] @ (load[i] - g_op[i] @ u)
        acc[i] = a
        u = lin @ u + new_a @ a
    return np.concatenate(
        [
            us[:, :s] + beta * h * h * acc,
            us[:, s : 2 * s] + gamma * h * acc,
            acc,
            -((1.0 - alpha_m) * (acc @ m.T) + us[:, 2 * s :]) / (1.0 - alpha_f),
        ],
        axis=1,
    )


def free_modes(
    x0: FloatArray, m: FloatArray, c: FloatArray, k: FloatArray, f: FloatArray | None,
    steps: int, h: float, method: AlphaMethod,
) -> FloatArray:  # fmt: skip
    """States ``(steps, modes, 4)`` after each of ``steps`` equal steps ``h`` of uncoupled
    beam modes (modal mass, damping, stiffness ``m, c, k``; loads ``f`` ``(steps, modes)``,
    or None for none) from ``x0`` ``(modes, 4)`` = ``(d, v, a, g)``: the step of
    :func:`coupled_steps` for one mode, a constant 4x4 map, applied by its powers when
    there is no load."""
    nf = m.size
    if nf == 0:
        return np.zeros((steps, 0, 4))
    alpha_m, alpha_f, gamma, beta = method
    c1, c2 = (0.5 - beta) * h * h, (1.0 - gamma) * h
    e = (1.0 - alpha_m) * m + (1.0 - alpha_f) * (gamma * h * c + beta * h * h * k)
    da = np.stack(
        [-(1.0 - alpha_f) * k, -(1.0 - alpha_f) * (c + h * k),
         -(1.0 - alpha_f) * (c2 * c + c1 * k) - alpha_m * m, np.full(nf, -alpha_f)],
        axis=1,
    ) / e[:, None]  # fmt: skip
    zero = np.zeros(nf)
    a_map = np.stack(
        [
            np.stack([zero + 1.0, zero + h, zero + c1, zero], axis=1) + beta * h * h * da,
            np.stack([zero, zero + 1.0, zero + c2, zero], axis=1) + gamma * h * da,
            da,
            -(
                (1.0 - alpha_m) * m[:, None] * da
                + np.stack([zero, zero, alpha_m * m, zero + alpha_f], axis=1)
            )
            / (1.0 - alpha_f),
        ],
        axis=1,
    )  # (modes, 4, 4)
    if f is not None:  # loaded (the uncoupled case): step by step
        fa = (1.0 - alpha_f) * f / e  # (steps, modes)
        load = np.stack(
            [beta * h * h * fa, gamma * h * fa, fa, -(1.0 - alpha_m) * m * fa / (1.0 - alpha_f)],
            axis=2,
        )
        out = np.empty((steps, nf, 4))
        x = x0
        for i in range(steps):
            x = np.einsum("mij,mj->mi", a_map, x) + load[i]
            out[i] = x
        return out
    powers = np.empty((steps, nf, 4, 4))
    powers[0] = a_map
    done = 1
    while done < steps:  # A^(n+1..2n) = A^(1..n) A^n
        more = min(done, steps - done)
        powers[done : done + more] = powers[:more] @ powers[done - 1]
        done += more
    return np.asarray(np.einsum("tmij,mj->tmi", powers, x0))


def input_breaks(
    irregularity: Any,
    guideway: Guideway,
    x_in: FloatArray,
    pads: FloatArray,
    origin0: float,
    speed: float,
    duration: float,
) -> FloatArray:
    """Times in ``(0, duration)`` at which a point suspension (no pad) crosses a kink or jump
    of its input: a breakpoint of the profile (``breakpoints_m(lo, hi)``, where the profile
    has one) or a beam end (where the mode shapes start and stop). Finite pads average the
    profile and the shapes, which makes their inputs smooth there."""
    points = x_in[pads <= 0.0]
    if points.size == 0:
        return np.zeros(0)
    lo = origin0 + float(points.min())
    hi = origin0 + speed * duration + float(points.max())
    marks = [guideway.beam_starts_m(), np.array([guideway.end_m])]
    finder = getattr(irregularity, "breakpoints_m", None)
    if callable(finder):
        marks.append(np.asarray(finder(lo, hi), dtype=float))
    where = np.concatenate(marks)
    times = ((where[:, None] - origin0 - points[None, :]) / speed).ravel()
    return np.unique(times[(times > 0.0) & (times < duration)])
