"""Compiled helpers of the coupled runs (numba), used by
:mod:`guideway.solvers.coupled_batch_kernel`: a dot product, Gaussian elimination with
partial pivoting in place, the gathering of the beams under the pads of one step with their
pad averages and slopes (``beam``: for each suspension the, at most ``J``, beams under its
pad, ``-1`` for none; ``phi``, ``dphi``: the pad averages and slopes of those beams'
modes), the static weights on an uncoupled mode, and the parts of the reduced system that
depend on the step size only. numba compiles them on first use (cached on disk where the
package directory is writable).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
import numpy.typing as npt

__all__: list[str] = []

FloatArray = npt.NDArray[np.floating[Any]]


@numba.njit(cache=True)
def _solve_in_place(e: FloatArray, b: FloatArray, s: int) -> None:
    """``b <- E^-1 b`` for the leading ``s x s`` block of ``e`` (destroyed)."""
    for col in range(s):
        piv = col
        big = abs(e[col, col])
        for r in range(col + 1, s):
            if abs(e[r, col]) > big:
                big, piv = abs(e[r, col]), r
        if piv != col:
            for c in range(s):
                e[col, c], e[piv, c] = e[piv, c], e[col, c]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / e[col, col]
        for r in range(col + 1, s):
            f = e[r, col] * inv
            if f != 0.0:
                for c in range(col + 1, s):
                    e[r, c] -= f * e[col, c]
                b[r] -= f * b[col]
    for r in range(s - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, s):
            acc -= e[r, c] * b[c]
        b[r] = acc / e[r, r]


@numba.njit(cache=True)
def _find(active: Any, na: int, b: int) -> int:
    for q in range(na):
        if active[q] == b:
            return q
    return -1


@numba.njit(cache=True)
def _gather(beam: Any, phi: Any, dphi: Any, nm: int, active: Any, pa: Any, dpa: Any) -> int:
    """Beams with a nonzero pad average under some pad at one step into ``active``
    (returns how many) and their pad averages and slopes ``pa, dpa`` ``(beams * nm,
    suspensions)`` from every pad on them (a pad whose average is still zero may have a
    slope: the tip of a pad entering a beam)."""
    m_in, slots = beam.shape
    na = 0
    for k in range(m_in):
        for j in range(slots):
            b = beam[k, j]
            if b < 0 or _find(active, na, b) >= 0:
                continue
            for mode in range(nm):
                if phi[k, j, mode] != 0.0:
                    active[na] = b
                    na += 1
                    break
    pa[: na * nm] = 0.0
    dpa[: na * nm] = 0.0
    for k in range(m_in):
        for j in range(slots):
            q = _find(active, na, beam[k, j]) if beam[k, j] >= 0 else -1
            if q < 0:
                continue
            for mode in range(nm):
                pa[q * nm + mode, k] += phi[k, j, mode]
                dpa[q * nm + mode, k] += dphi[k, j, mode]
    return na


@numba.njit(cache=True)
def _free_load(beam: Any, phi: Any, weights: Any, target: int, mode: int) -> float:
    """Static weights on mode ``mode`` of beam ``target`` (the uncoupled case)."""
    acc = 0.0
    for k in range(beam.shape[0]):
        for j in range(beam.shape[1]):
            if beam[k, j] == target:
                acc += phi[k, j, mode] * weights[k]
    return acc


@numba.njit(cache=True)
def _per_step_size(h: float, coef: Any, mv: Any, fixed: Any, beam_m: Any) -> Any:
    """The parts of ``E`` that depend on the step ``h`` only (see
    :func:`guideway.solvers.coupled_batch_kernel._schur_solve`)."""
    cv, kv, kg, cg, kgg, cgg, _, beam_c, beam_k, speed = fixed
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    mf, cf, kf = 1.0 - am, (1.0 - af) * gamma * h, (1.0 - af) * beta * h * h
    diag = mf * beam_m + cf * beam_c + kf * beam_k
    return (mf * mv + cf * cv + kf * kv, cf * cg + kf * kg, kf * speed * cg,
            cf * cgg + kf * kgg, kf * speed * cgg, diag)  # fmt: skip
