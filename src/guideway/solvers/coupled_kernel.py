"""Compiled generalised-alpha steps of a coupled run (numba).

The same steps as :func:`guideway.solvers.coupled_stepper.coupled_steps` and
:func:`~guideway.solvers.coupled_stepper.free_modes` (module docstring of
:mod:`guideway.solvers.coupled`), written as one loop over the steps so that a step costs
its arithmetic: per step the predictors of every unknown, the reduced system of the vehicle
and the beam modes of the beams under a pad (assembled from the pad averages of those
beams only, solved by Gaussian elimination with partial pivoting), and the uncoupled beam
modes one by one. numba compiles it on first use (cached on disk where the package
directory is writable).

The operators come in the compact form of
:meth:`guideway.solvers.coupled_system.CoupledSystem.pad_operators`: for each step and
suspension the (at most ``J``) beams under its pad, ``beam`` (``-1`` for none), and the
pad averages ``phi`` and slopes ``dphi`` of those beams' modes.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
import numpy.typing as npt

__all__ = ["chunk_outputs", "chunk_steps"]

FloatArray = npt.NDArray[np.floating[Any]]


@numba.njit(cache=True)
def _dot(row: Any, x: Any) -> float:
    acc = 0.0
    for c in range(x.size):
        acc += row[c] * x[c]
    return acc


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
def _rhs(
    s: int, nv: int, nm: int, active: Any, pa: Any, dpa: Any, z: Any, zd: Any, fixed: Any,
    pv: Any, pd: Any, w: Any, af: float, sel: Any, rhs: Any, work: Any,
) -> None:  # fmt: skip
    """``rhs = (1 - a_f)(F - C pv - K pd) - w`` of the reduced system of one step (the
    vehicle, then the modes of the beams in ``active``; their unknowns into ``sel``),
    through what the suspensions see: ``u = z - P^T pd``, ``u' = z' - P^T pv - v P'^T pd``."""
    cv, kv, kg, cg, kgg, cgg, weights, beam_c, beam_k, speed = fixed
    m_in, nb = z.size, s - nv
    for i in range(nv):
        sel[i] = i
    for q in range(nb):
        sel[nv + q] = nv + active[q // nm] * nm + q % nm
    uu, uud, fk = work[0], work[1], work[2]
    for k in range(m_in):
        uu[k], uud[k] = z[k], zd[k]
        for q in range(nb):
            r = sel[nv + q]
            uu[k] -= pa[q, k] * pd[r]
            uud[k] -= pa[q, k] * pv[r] + speed * dpa[q, k] * pd[r]
    for i in range(nv):
        acc = 0.0
        for k in range(m_in):
            acc += kg[i, k] * uu[k] + cg[i, k] * uud[k]
        for c in range(nv):
            acc -= cv[i, c] * pv[c] + kv[i, c] * pd[c]
        rhs[i] = (1.0 - af) * acc - w[i]
    for k in range(m_in):
        fk[k] = weights[k] + kgg[k] * uu[k] + cgg[k] * uud[k]
        for i in range(nv):
            fk[k] -= kg[i, k] * pd[i] + cg[i, k] * pv[i]
    for q in range(nb):
        r = sel[nv + q]
        acc = 0.0
        for k in range(m_in):
            acc += pa[q, k] * fk[k]
        acc -= beam_c[r - nv] * pv[r] + beam_k[r - nv] * pd[r]
        rhs[nv + q] = (1.0 - af) * acc - w[r]


@numba.njit(cache=True)
def _schur_solve(
    s: int, nv: int, pa: Any, dpa: Any, per_h: Any, sel: Any, rhs: Any, work: Any, x: Any,
    g12: Any, h12: Any, small: Any,
) -> None:  # fmt: skip
    """``rhs <- E^-1 rhs`` for ``E = [[E_vv, A1 P^T + A2 P'^T], [P A1^T, D_b + P (D1 P^T +
    D2 P'^T)]]`` (:func:`_per_step_size`) through the suspension inputs: with ``y = A1^T
    x_v + (D1 P^T + D2 P'^T) x_b`` (one value per suspension), ``x_b = D_b^-1 (r_b - P
    y)`` and ``(x_v, y)`` solve a system of size vehicle + suspensions, built from
    ``G1 = P^T D_b^-1 P`` and ``G2 = P'^T D_b^-1 P``."""
    e_vv, a1, a2, d1, d2, diag = per_h
    m_in, nb = pa.shape[1], s - nv
    g1, g2, h1, h2 = g12[0], g12[1], h12[0], h12[1]
    g12[:] = 0.0
    h12[:] = 0.0
    for q in range(nb):
        dinv = 1.0 / diag[sel[nv + q] - nv]
        rb = dinv * rhs[nv + q]
        x[q] = dinv
        for k in range(m_in):
            h1[k] += pa[q, k] * rb
            h2[k] += dpa[q, k] * rb
            for m in range(m_in):
                g1[k, m] += pa[q, k] * dinv * pa[q, m]
                g2[k, m] += dpa[q, k] * dinv * pa[q, m]
    size = nv + m_in
    work[:nv, :nv] = e_vv
    for i in range(nv):
        for m in range(m_in):
            acc = 0.0
            for k in range(m_in):
                acc += a1[i, k] * g1[k, m] + a2[i, k] * g2[k, m]
            work[i, nv + m] = -acc
            work[nv + m, i] = -a1[i, m]
        for k in range(m_in):
            rhs[i] -= a1[i, k] * h1[k] + a2[i, k] * h2[k]
    for k in range(m_in):
        for m in range(m_in):
            work[nv + k, nv + m] = d1[k] * g1[k, m] + d2[k] * g2[k, m]
        work[nv + k, nv + k] += 1.0
    small[:nv] = rhs[:nv]
    for k in range(m_in):
        small[nv + k] = d1[k] * h1[k] + d2[k] * h2[k]
    _solve_in_place(work, small, size)
    rhs[:nv] = small[:nv]
    for q in range(nb):
        acc = rhs[nv + q]
        for k in range(m_in):
            acc -= pa[q, k] * small[nv + k]
        rhs[nv + q] = x[q] * acc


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
    """The parts of ``E`` that depend on the step ``h`` only (see :func:`_schur_solve`)."""
    cv, kv, kg, cg, kgg, cgg, _, beam_c, beam_k, speed = fixed
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    mf, cf, kf = 1.0 - am, (1.0 - af) * gamma * h, (1.0 - af) * beta * h * h
    diag = mf * beam_m + cf * beam_c + kf * beam_k
    return (mf * mv + cf * cv + kf * kv, cf * cg + kf * kg, kf * speed * cg,
            cf * cgg + kf * kgg, kf * speed * cgg, diag)  # fmt: skip


@numba.njit(cache=True)
def _predict(
    h: float, coef: Any, mv: Any, beam_m: Any, d: Any, v: Any, a: Any, g: Any, pd: Any,
    pv: Any, w: Any,
) -> None:  # fmt: skip
    """``pd = d + h v + (1/2 - beta) h^2 a``, ``pv = v + (1 - gamma) h a``, ``w = a_m M a +
    a_f g`` of every unknown."""
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    c1, c2 = (0.5 - beta) * h * h, (1.0 - gamma) * h
    nv = mv.shape[0]
    for r in range(d.size):
        pd[r] = d[r] + h * v[r] + c1 * a[r]
        pv[r] = v[r] + c2 * a[r]
    for r in range(nv):
        w[r] = am * _dot(mv[r], a[:nv]) + af * g[r]
    for r in range(nv, d.size):
        w[r] = am * (beam_m[r - nv] * a[r]) + af * g[r]


@numba.njit(cache=True)
def _correct(
    h: float, coef: Any, mv: Any, beam_m: Any, d: Any, v: Any, a: Any, g: Any, pd: Any,
    pv: Any, w: Any,
) -> None:  # fmt: skip
    """``d = pd + beta h^2 a``, ``v = pv + gamma h a``, ``g = -((1 - a_m) M a + w)/(1 - a_f)``."""
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    nv = mv.shape[0]
    for r in range(d.size):
        d[r] = pd[r] + beta * h * h * a[r]
        v[r] = pv[r] + gamma * h * a[r]
    for r in range(nv):
        g[r] = -((1.0 - am) * _dot(mv[r], a[:nv]) + w[r]) / (1.0 - af)
    for r in range(nv, d.size):
        g[r] = -((1.0 - am) * beam_m[r - nv] * a[r] + w[r]) / (1.0 - af)


@numba.njit(cache=True)
def _free_modes(
    i: int, h: float, coef: Any, coupling: bool, beam: Any, phi: Any, is_active: Any, nv: int,
    fixed: Any, beam_m: Any, pd: Any, pv: Any, w: Any, a: Any,
) -> None:  # fmt: skip
    """New accelerations of the beam modes under no pad (uncoupled, one by one)."""
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    weights, beam_c, beam_k = fixed[6], fixed[7], fixed[8]
    nm = phi.shape[3]
    for b in range(is_active.size):
        if is_active[b]:
            is_active[b] = False
            continue
        for mode in range(nm):
            r = nv + b * nm + mode
            m_, c_, k_ = beam_m[r - nv], beam_c[r - nv], beam_k[r - nv]
            f = 0.0 if coupling else _free_load(beam[i], phi[i], weights, b, mode)
            e_ = (1.0 - am) * m_ + (1.0 - af) * (gamma * h * c_ + beta * h * h * k_)
            a[r] = ((1.0 - af) * (f - c_ * pv[r] - k_ * pd[r]) - w[r]) / e_


@numba.njit(cache=True)
def chunk_steps(
    state: Any, steps: Any, beam: Any, phi: Any, dphi: Any, z: Any, zd: Any, mv: Any,
    mv_inv: Any, fixed: Any, beam_m: Any, coupling: bool, coef: Any, out_d: Any, out_v: Any,
    out_qdd: Any,
) -> None:  # fmt: skip
    """Generalised-alpha steps ``steps[i]`` from ``state`` ``(4, n)`` = ``(d, v, a, g)``
    (updated in place): the samples after each step into ``out_d, out_v`` ``(T, n)`` and
    the vehicle accelerations of the equations into ``out_qdd`` ``(T, nv)``. ``fixed`` =
    ``(C, K, K_g, C_g, K_gg, C_gg, W, beam damping, beam stiffness, speed)``, ``coef`` =
    ``(a_m, a_f, gamma, beta)``, ``phi.shape[3]`` modes per beam."""
    af = coef[1]
    d, v, a, g = state[0], state[1], state[2], state[3]
    nv, n, nm = mv.shape[0], state.shape[1], phi.shape[3]
    m_in, slots = beam.shape[1], beam.shape[2]
    smax = nv + m_in * slots * nm
    e, rhs, sel = np.empty((nv + m_in, nv + m_in)), np.empty(smax), np.empty(smax, np.int64)
    scratch, small, work3 = np.empty(smax), np.empty(nv + m_in), np.empty((3, m_in))
    g12, h12 = np.empty((2, m_in, m_in)), np.empty((2, m_in))
    pd, pv, w = np.empty(n), np.empty(n), np.empty(n)
    active = np.empty(m_in * slots, np.int64)
    pa, dpa = np.empty((m_in * slots * nm, m_in)), np.empty((m_in * slots * nm, m_in))
    is_active = np.zeros((n - nv) // nm, np.bool_)
    h_prev = -1.0
    per_h = _per_step_size(1.0, coef, mv, fixed, beam_m)
    for i in range(steps.size):
        h = steps[i]
        if h != h_prev:
            per_h = _per_step_size(h, coef, mv, fixed, beam_m)
            h_prev = h
        _predict(h, coef, mv, beam_m, d, v, a, g, pd, pv, w)
        na = _gather(beam[i], phi[i], dphi[i], nm, active, pa, dpa) if coupling else 0
        s = nv + na * nm
        _rhs(s, nv, nm, active, pa, dpa, z[i], zd[i], fixed, pv, pd, w, af, sel, rhs, work3)
        _schur_solve(s, nv, pa, dpa, per_h, sel, rhs, e, scratch, g12, h12, small)
        for r in range(s):
            a[sel[r]] = rhs[r]
        for q in range(na):
            is_active[active[q]] = True
        _free_modes(i, h, coef, coupling, beam, phi, is_active, nv, fixed, beam_m, pd, pv, w, a)
        _correct(h, coef, mv, beam_m, d, v, a, g, pd, pv, w)
        out_d[i] = d
        out_v[i] = v
        for r in range(nv):
            out_qdd[i, r] = -_dot(mv_inv[r], g[:nv])


@numba.njit(cache=True)
def chunk_outputs(
    rs: Any, rds: Any, qdds: Any, beam: Any, phi: Any, dphi: Any, z: Any, zd: Any,
    rows: Any, inputs: Any, kg: Any, cg: Any, kgg: Any, cgg: Any, weights: Any,
    mid_shape: Any, mid_curv: Any, disp_rows: Any, speed: float, coupling: bool, ei: float,
    y: Any, defl: Any, force: Any, disp: Any, moment: Any,
) -> None:  # fmt: skip
    """The samples of :meth:`guideway.solvers.coupled_system.CoupledSystem.outputs` for
    compact operators: ``rows = (Y_q, Y_v, Y_a)``, ``inputs = (W_u, W_v)`` of the model."""
    nv, nm = qdds.shape[1], phi.shape[3]
    m_in, slots = beam.shape[1], beam.shape[2]
    u, ud = np.empty(m_in), np.empty(m_in)
    for i in range(rs.shape[0]):
        q, qd, eta, etad = rs[i, :nv], rds[i, :nv], rs[i, nv:], rds[i, nv:]
        for k in range(m_in):
            u[k], ud[k] = z[i, k], zd[i, k]
            if not coupling:
                continue
            for j in range(slots):
                b = beam[i, k, j]
                if b < 0:
                    continue
                for mode in range(nm):
                    r = b * nm + mode
                    u[k] -= phi[i, k, j, mode] * eta[r]
                    ud[k] -= phi[i, k, j, mode] * etad[r] + speed * dphi[i, k, j, mode] * eta[r]
        for o in range(y.shape[1]):
            y[i, o] = (
                _dot(rows[0, o], q) + _dot(rows[1, o], qd) + _dot(rows[2, o], qdds[i])
                + _dot(inputs[0, o], u) + _dot(inputs[1, o], ud)
            )  # fmt: skip
        for k in range(m_in):
            force[i, k] = weights[k]
            if coupling:
                force[i, k] += u[k] * kgg[k] - _dot(kg[:, k], q) + ud[k] * cgg[k]
                force[i, k] -= _dot(cg[:, k], qd)
        for s in range(defl.shape[1]):
            defl[i, s] = _dot(mid_shape[s], eta)
            moment[i, s] = -ei * _dot(mid_curv[s], eta)
        for p in range(disp.shape[1]):
            disp[i, p] = _dot(disp_rows[p], q)
