"""Compiled coupled runs of a batch of cases: pad operators, steps, outputs and metrics (numba).

One call advances every case of a batch over its sample times (a chunk), computing at each
step the beams under each pad and the pad averages and slopes of their modes (the
closed-form modes ``sqrt(2) sin(m pi X / L)`` by one complex rotation per pad end, the
finite-element modes by the same closed-form antiderivative as
:meth:`~guideway.models.beams.BeamModes.pad_average`), then the generalised-alpha step of
:func:`~guideway.solvers.coupled_stepper.coupled_steps` (helpers in
:mod:`guideway.solvers.coupled_kernel`), the sample's outputs (those of
:meth:`~guideway.solvers.coupled_system.CoupledSystem.outputs`) and the running metrics of
:class:`~guideway.solvers.coupled_record.RunAccumulator` (trapezoidal ``int y^2`` and peak
``|y|`` per window, largest midspan deflection and moment). A run keeping metrics only
therefore holds no per-step arrays but the chunk's sample times.

The cases share a structure (vehicle degrees of freedom, suspensions, outputs, beams and
modes per beam); every per-case array has a leading case axis. A step that ends on a kink
of the inputs (``brk``) stops the case there: the caller restarts it from the right limits
and records that sample with :func:`record_sample`.

This module's helpers of a step and of a sample (``_pad_ops``; ``_step`` with its
predictor, right-hand side, Schur solve, free modes and corrector; ``_record`` with the
outputs and metrics) are compiled inline into the step loop (``inline="always"``; the small
helpers of :mod:`guideway.solvers.coupled_kernel` stay ordinary calls). As separate
compiled calls, each passed its tuples of arrays and array views across a function
boundary (building and reference-counting them) and cost about a third of a crossing's
time; inlined, the arithmetic is the same (results bit-identical) and one crossing of
``benchmarks/bench_coupled.py`` runs in 0.034 s instead of 0.050 s. The price is a longer
first compilation (about 10 s more, once per machine: numba caches the compiled code).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from guideway.solvers.coupled_kernel import (
    _free_load,
    _gather,
    _per_step_size,
    _solve_in_place,
)

__all__ = ["batch_steps", "record_sample"]

_SQRT2 = math.sqrt(2.0)


@numba.njit(cache=True, inline="always")
def _fe_element(x: float, nodes: Any) -> tuple[int, float, float]:
    """Element ``e`` of ``x`` (``searchsorted(nodes, x, side="right") - 1``, clipped to the
    elements), its length ``h`` and ``s = (x - X_e) / h``: a guess for equal elements,
    corrected by walking to the element whose nodes bracket ``x``."""
    last = nodes.size - 2
    guess = (x - nodes[0]) / (nodes[last + 1] - nodes[0]) * (last + 1)
    e = last if guess >= last else (int(guess) if guess > 0.0 else 0)  # NaN: 0
    while e < last and nodes[e + 1] <= x:
        e += 1
    while e > 0 and nodes[e] > x:
        e -= 1
    h = nodes[e + 1] - nodes[e]
    return e, h, (x - nodes[e]) / h


@numba.njit(cache=True)
def _fe_add(x: float, length: float, nodes: Any, dofs: Any, weight: float, slope: bool,
            out: Any) -> None:  # fmt: skip
    """``out[m] += weight Phi_m(x)`` (or ``Phi_m'`` with ``slope``) of Hermite-cubic
    finite-element modes (nodal deflections and slopes ``dofs``); nothing outside the beam."""
    if x < 0.0 or x > length:
        return
    e, h, s = _fe_element(x, nodes)
    s2, s3 = s * s, s * s * s
    if slope:
        n1, n2 = (-6 * s + 6 * s2) / h, 1 - 4 * s + 3 * s2
        n3, n4 = (6 * s - 6 * s2) / h, -2 * s + 3 * s2
    else:
        n1, n2 = 1 - 3 * s2 + 2 * s3, h * (s - 2 * s2 + s3)
        n3, n4 = 3 * s2 - 2 * s3, h * (-s2 + s3)
    for m in range(out.size):
        out[m] += weight * (
            n1 * dofs[e, 0, m] + n2 * dofs[e, 1, m] + n3 * dofs[e + 1, 0, m]
            + n4 * dofs[e + 1, 1, m]
        )  # fmt: skip


@numba.njit(cache=True, inline="always")
def _fe_end(x: float, length: float, nodes: Any) -> tuple[int, Any, Any]:
    """At a pad end ``x``: the element of ``x`` clipped to ``[0, L]``, the integrals from its
    start node of the four Hermite shape functions there (``models.beams._hermite_integrals``)
    and the shape functions at ``x`` (zero outside the beam)."""
    e, h, s = _fe_element(min(max(x, 0.0), length), nodes)
    s2 = s * s
    s3 = s2 * s
    q = (
        h * s * (1.0 + s2 * (-1.0 + 0.5 * s)),
        h * h * s2 * (0.5 + s * (-2.0 / 3.0 + 0.25 * s)),
        h * s3 * (1.0 - 0.5 * s),
        h * h * s3 * (-1.0 / 3.0 + 0.25 * s),
    )
    if not 0.0 <= x <= length:
        return e, q, (0.0, 0.0, 0.0, 0.0)
    return e, q, (1 - 3 * s2 + 2 * s3, h * (s - 2 * s2 + s3), 3 * s2 - 2 * s3, h * (-s2 + s3))


@numba.njit(cache=True, inline="always")
def _fe_pad(x: float, pad: float, length: float, nodes: Any, dofs: Any, integrals: Any,
            phi: Any, dphi: Any) -> None:  # fmt: skip
    """Pad average and slope of finite-element modes at ``x`` (point values for ``pad = 0``),
    as :meth:`~guideway.models.beams.BeamModes.pad_average` (the same operations): the
    antiderivative at the ends clipped to the beam, ``integrals`` (``int_0^{X_i} Phi_m`` per
    node) plus the quartic within the end's element; ends difference of ``Phi`` for the slope."""
    if pad <= 0.0:
        phi[:] = 0.0
        dphi[:] = 0.0
        _fe_add(x, length, nodes, dofs, 1.0, False, phi)
        _fe_add(x, length, nodes, dofs, 1.0, True, dphi)
        return
    half = 0.5 * pad
    ea, qa, na = _fe_end(x - half, length, nodes)
    eb, qb, nb = _fe_end(x + half, length, nodes)
    inv = 1.0 / pad
    for m in range(phi.size):
        da0, da1, da2, da3 = dofs[ea, 0, m], dofs[ea, 1, m], dofs[ea + 1, 0, m], dofs[ea + 1, 1, m]
        db0, db1, db2, db3 = dofs[eb, 0, m], dofs[eb, 1, m], dofs[eb + 1, 0, m], dofs[eb + 1, 1, m]
        local_a = qa[0] * da0 + qa[1] * da1 + qa[2] * da2 + qa[3] * da3
        local_b = qb[0] * db0 + qb[1] * db1 + qb[2] * db2 + qb[3] * db3
        phi[m] = ((integrals[eb, m] - integrals[ea, m]) + (local_b - local_a)) * inv
        shape_a = na[0] * da0 + na[1] * da1 + na[2] * da2 + na[3] * da3
        shape_b = nb[0] * db0 + nb[1] * db1 + nb[2] * db2 + nb[3] * db3
        dphi[m] = (shape_b - shape_a) / pad


@numba.njit(cache=True, inline="always")
def _closed_pad(x: float, pad: float, length: float, span: float, phi: Any, dphi: Any) -> None:
    """Pad average and slope of the modes ``sqrt(2) sin(m pi X / span)`` at ``x`` (point
    values for ``pad = 0``): ``cos, sin`` of mode ``m`` at each end as the ``m``-th power of
    the end's rotation ``exp(i pi X / span)``."""
    nm = phi.size
    if pad <= 0.0:
        inside = 0.0 <= x <= length
        for m in range(nm):
            k = (m + 1) * math.pi / span
            phi[m] = _SQRT2 * math.sin(k * x) if inside else 0.0
            dphi[m] = _SQRT2 * k * math.cos(k * x) if inside else 0.0
        return
    half = 0.5 * pad
    a = min(max(x - half, 0.0), length)
    b = min(max(x + half, 0.0), length)
    ra = complex(math.cos((math.pi / span) * a), math.sin((math.pi / span) * a))
    rb = complex(math.cos((math.pi / span) * b), math.sin((math.pi / span) * b))
    pa, pb = ra, rb
    scale = _SQRT2 / pad
    for m in range(nm):
        k = (m + 1) * math.pi / span
        phi[m] = scale * (pa.real - pb.real) / k
        dphi[m] = scale * (pb.imag - pa.imag)
        pa, pb = pa * ra, pb * rb


@numba.njit(cache=True, inline="always")
def _pad_ops(t: float, b: int, geo: Any, beam: Any, phi: Any, dphi: Any) -> None:
    """Beams under each pad and their modes' pad averages and slopes at ``t`` of case ``b``
    into ``beam`` ``(suspensions, J)`` (``-1``: none) and ``phi, dphi`` ``(suspensions, J,
    modes)``: the pad averages of :meth:`~guideway.solvers.coupled_system.CoupledSystem.operators`
    in compact form."""
    speed, origin0, x_in, pads, start, length = geo[0], geo[1], geo[2], geo[3], geo[4], geo[5]
    span, nodes, dofs, integ, n_beams, closed = geo[6], geo[7], geo[8], geo[9], geo[10], geo[11]
    m_in, slots = beam.shape
    for k in range(m_in):
        x = origin0[b] + speed[b] * t + x_in[b, k]
        half = 0.5 * pads[b, k]
        first = math.floor((x - half - start[b]) / length[b])
        for j in range(slots):
            bj = first + j
            x_rel = x - (start[b] + length[b] * bj)
            beam[k, j] = -1
            phi[k, j, :] = 0.0
            dphi[k, j, :] = 0.0
            if bj < 0 or bj >= n_beams or x_rel + half < 0.0 or x_rel - half > length[b]:
                continue
            if closed:
                _closed_pad(x_rel, pads[b, k], length[b], span[b], phi[k, j], dphi[k, j])
            else:
                _fe_pad(x_rel, pads[b, k], length[b], nodes[b], dofs[b], integ[b],
                        phi[k, j], dphi[k, j])  # fmt: skip
            for mode in range(phi.shape[2]):
                if phi[k, j, mode] != 0.0 or dphi[k, j, mode] != 0.0:
                    beam[k, j] = bj
                    break
            if beam[k, j] < 0:
                phi[k, j, :] = 0.0
                dphi[k, j, :] = 0.0


@numba.njit(cache=True, inline="always")
def _row_dot(rows: Any, o: int, x: Any) -> float:
    """``rows[o] . x`` (no views in the loop)."""
    acc = 0.0
    for c in range(x.size):
        acc += rows[o, c] * x[c]
    return acc


@numba.njit(cache=True, inline="always")
def _inputs(d: Any, v: Any, beam: Any, phi: Any, dphi: Any, z: Any, zd: Any, nv: int,
            speed: float, coupling: bool, u: Any, ud: Any) -> None:  # fmt: skip
    """What each suspension sees: ``u = z - P^T eta``, ``u' = z' - P^T eta' - v P'^T eta``."""
    m_in, slots = beam.shape
    nm = phi.shape[2]
    for k in range(m_in):
        u[k], ud[k] = z[k], zd[k]
        if not coupling:
            continue
        for j in range(slots):
            if beam[k, j] < 0:
                continue
            for mode in range(nm):
                r = nv + beam[k, j] * nm + mode
                u[k] -= phi[k, j, mode] * d[r]
                ud[k] -= phi[k, j, mode] * v[r] + speed * dphi[k, j, mode] * d[r]


@numba.njit(cache=True, inline="always")
def _outputs(d: Any, v: Any, qdd: Any, beam: Any, phi: Any, dphi: Any, z: Any, zd: Any,
             case: Any, speed: float, coupling: bool, out: Any, u: Any, live_rows: int,
             nz_gt: Any) -> None:  # fmt: skip
    """One sample's vehicle outputs, midspan deflections, forces, displacements and moments
    into ``out`` (as :meth:`~guideway.solvers.coupled_system.CoupledSystem.outputs`); ``case`` =
    the case's ``(K_g, C_g, K_gg, C_gg, W, output rows (values, columns of [u, u', q, q',
    q'']), displacement rows, midspan shapes, curvatures, EI, their nonzero columns)``;
    ``u`` work of size ``2 suspensions + 3 dofs``. Midspans whose modes all lie past the
    first ``live_rows`` beam-mode rows (beams at rest, :func:`_live_beams`) are 0;
    ``nz_gt``: the nonzeros of ``(K_g, C_g)`` by columns (:func:`_vehicle_patterns`)."""
    kg, cg, kgg, cgg, weights, vals, cols, disp_rows, mid_shape, mid_curv, ei, mid_cols = case
    y, defl, force, disp, moment = out
    nv, m_in = qdd.size, beam.shape[0]
    ud = u[m_in:]
    _inputs(d, v, beam, phi, dphi, z, zd, nv, speed, coupling, u, ud)
    x = u  # [q, q', q'', u, u'] for the sparse output rows
    for c in range(nv):
        x[2 * m_in + c], x[2 * m_in + nv + c] = d[c], v[c]
        x[2 * m_in + 2 * nv + c] = qdd[c]
    for o in range(y.size):
        acc = 0.0
        for c in range(cols.shape[1]):
            if cols[o, c] < 0:
                break
            acc += vals[o, c] * x[cols[o, c]]
        y[o] = acc
    for k in range(m_in):
        force[k] = weights[k]
        if coupling:
            aq, av = 0.0, 0.0
            for a in range(1, nz_gt[k, 0] + 1):
                i = nz_gt[k, a]
                aq += kg[i, k] * d[i]
                av += cg[i, k] * v[i]
            force[k] += u[k] * kgg[k] - aq + ud[k] * cgg[k]
            force[k] -= av
    for s in range(defl.size):
        ad, am = 0.0, 0.0
        for r in range(mid_cols[s, 0], mid_cols[s, 1] if mid_cols[s, 0] < live_rows else 0):
            ad += mid_shape[s, r] * d[nv + r]
            am += mid_curv[s, r] * d[nv + r]
        defl[s], moment[s] = ad, -ei * am
    for p in range(disp.size):
        acc = 0.0
        for c in range(nv):
            acc += disp_rows[p, c] * d[c]
        disp[p] = acc


@numba.njit(cache=True, inline="always")
def _accumulate(t: float, y: Any, defl: Any, moment: Any, acc: Any) -> None:
    """Add one sample (time ``t``) to one case's metrics ``acc`` = ``(windows (W, 2), times
    (W, 4): first, last, previous sample and whether there is one, sum of y^2 dt, peak |y|,
    previous y^2 (W, outputs), largest deflection (W, midspans), run maxima (2, midspans))``."""
    win, times, sums, peaks, prev, wdefl, maxima = acc
    for s in range(defl.size):
        maxima[0, s] = max(maxima[0, s], defl[s])
        maxima[1, s] = max(maxima[1, s], moment[s])
    for w in range(win.shape[0]):
        if t < win[w, 0] - 1e-12 or t > win[w, 1] + 1e-12:
            continue
        if times[w, 3] == 0.0:
            times[w, 0] = t
        times[w, 1] = t
        for s in range(defl.size):
            wdefl[w, s] = max(wdefl[w, s], defl[s])
        for o in range(y.size):
            sq = y[o] * y[o]
            if times[w, 3] != 0.0:
                sums[w, o] += 0.5 * (sq + prev[w, o]) * (t - times[w, 2])
            prev[w, o] = sq
            peaks[w, o] = max(peaks[w, o], abs(y[o]))
        times[w, 2] = t
        times[w, 3] = 1.0


@numba.njit(cache=True, inline="always")
def _case_fixed(b: int, veh: Any, beams: Any, speed: float) -> Any:
    """The fixed arrays of the steps (damping, stiffness, input rows, weights, beam damping
    and stiffness, speed) of case ``b``."""
    cv, kv, kg, cg, kgg, cgg, weights = veh[2], veh[3], veh[4], veh[5], veh[6], veh[7], veh[8]
    return (cv[b], kv[b], kg[b], cg[b], kgg[b], cgg[b], weights[b], beams[1][b], beams[2][b],
            speed)  # fmt: skip


@numba.njit(cache=True)
def _scratch(nv: int, n: int, m_in: int, slots: int, nm: int, n_out: int, n_mid: int,
             n_disp: int) -> Any:  # fmt: skip
    """Work arrays of one case's steps."""
    smax = nv + m_in * slots * nm
    ops = (np.empty((1, m_in, slots), np.int64), np.empty((1, m_in, slots, nm)),
           np.empty((1, m_in, slots, nm)))  # fmt: skip
    solve = (np.empty((nv + m_in, nv + m_in)), np.empty(smax), np.empty(smax, np.int64),
             np.empty(smax), np.empty(nv + m_in), np.empty((3, m_in)),
             np.empty((2, m_in, m_in)), np.empty((2, m_in)),
             np.empty(2 * m_in + 3 * nv), np.empty((m_in, m_in + 1), np.int64))  # fmt: skip
    pred = (np.empty(n), np.empty(n), np.empty(n), np.empty(nv))
    gather = (np.empty(m_in * slots, np.int64), np.empty((m_in * slots * nm, m_in)),
              np.empty((m_in * slots * nm, m_in)), np.zeros((n - nv) // nm, np.bool_),
              np.empty((m_in * slots * nm, m_in + 1), np.int64))  # fmt: skip
    sample = (np.empty(n_out), np.empty(n_mid), np.empty(m_in), np.empty(n_disp),
              np.empty(n_mid))  # fmt: skip
    return ops, solve, pred, gather, sample


@numba.njit(cache=True, inline="always")
def _support(nb: int, pa: Any, dpa: Any, nz: Any) -> None:
    """Per mode row ``q`` of the reduced system the suspensions acting on it: ``nz[q, 0]``
    of them, in ``nz[q, 1:]`` (a mode sees the pads on its own beam only; :func:`_pattern`
    of the first ``nb`` rows of ``P, P'``)."""
    _pattern_into(pa[:nb], dpa[:nb], nz)


@numba.njit(cache=True, inline="always")
def _rhs(s: int, nv: int, nm: int, active: Any, pa: Any, dpa: Any, nz: Any, z: Any, zd: Any,
         fixed: Any, pv: Any, pd: Any, w: Any, af: float, sel: Any, rhs: Any,
         work: Any, vpat: Any) -> None:  # fmt: skip
    """The right-hand side of the reduced system (the sums of
    :func:`~guideway.solvers.coupled_stepper.coupled_steps` in the same order) over the
    nonzeros of ``P`` (:func:`_support`) and of the vehicle's matrices (``vpat``,
    :func:`_vehicle_patterns`) only."""
    nz_g, nz_gt, nz_v = vpat[0], vpat[1], vpat[2]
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
        for a in range(1, nz[q, 0] + 1):
            k = nz[q, a]
            uu[k] -= pa[q, k] * pd[r]
            uud[k] -= pa[q, k] * pv[r] + speed * dpa[q, k] * pd[r]
    for i in range(nv):
        acc = 0.0
        for a in range(1, nz_g[i, 0] + 1):
            k = nz_g[i, a]
            acc += kg[i, k] * uu[k] + cg[i, k] * uud[k]
        for a in range(1, nz_v[i, 0] + 1):
            c = nz_v[i, a]
            acc -= cv[i, c] * pv[c] + kv[i, c] * pd[c]
        rhs[i] = (1.0 - af) * acc - w[i]
    for k in range(m_in):
        fk[k] = weights[k] + kgg[k] * uu[k] + cgg[k] * uud[k]
        for a in range(1, nz_gt[k, 0] + 1):
            i = nz_gt[k, a]
            fk[k] -= kg[i, k] * pd[i] + cg[i, k] * pv[i]
    for q in range(nb):
        r = sel[nv + q]
        acc = 0.0
        for a in range(1, nz[q, 0] + 1):
            acc += pa[q, nz[q, a]] * fk[nz[q, a]]
        acc -= beam_c[r - nv] * pv[r] + beam_k[r - nv] * pd[r]
        rhs[nv + q] = (1.0 - af) * acc - w[r]


@numba.njit(cache=True)
def _pattern(a: Any, b: Any) -> Any:
    """Per row ``r`` of ``a`` and ``b`` (same shape) the columns where either is nonzero:
    ``out[r, 0]`` of them, in ascending order in ``out[r, 1:]``. The loops over these rows
    skip exact zeros only (a train's cars are independent blocks), keeping the order of the
    other terms, so the sums are those of the dense loops."""
    out = np.zeros((a.shape[0], a.shape[1] + 1), np.int64)
    _pattern_into(a, b, out)
    return out


@numba.njit(cache=True)
def _vehicle_patterns(fixed: Any, mv: Any, mv_inv: Any) -> Any:
    """Nonzero patterns (:func:`_pattern`) of the vehicle's fixed matrices: ``(K_g, C_g)``
    by rows and by columns, ``(C_v, K_v)``, ``M_v`` and ``M_v^-1``."""
    cv, kv, kg, cg = fixed[0], fixed[1], fixed[2], fixed[3]
    kgt, cgt = np.ascontiguousarray(kg.T), np.ascontiguousarray(cg.T)
    return (_pattern(kg, cg), _pattern(kgt, cgt), _pattern(cv, kv), _pattern(mv, mv),
            _pattern(mv_inv, mv_inv))  # fmt: skip


@numba.njit(cache=True, inline="always")
def _pattern_into(a: Any, b: Any, out: Any) -> None:
    """:func:`_pattern` into ``out``."""
    for r in range(a.shape[0]):
        c = 0
        for j in range(a.shape[1]):
            if a[r, j] != 0.0 or b[r, j] != 0.0:
                c += 1
                out[r, c] = j
        out[r, 0] = c


@numba.njit(cache=True)
def _per_h(h: float, coef: Any, mv: Any, fixed: Any, beam_m: Any) -> Any:
    """What the step's system needs of ``h`` alone: with ``E_vv, A1, A2, D1, D2, D_b`` of
    :func:`~guideway.solvers.coupled_kernel._per_step_size`, ``E_vv^-1``, ``A1, A2``,
    ``S = A1^T E_vv^-1``, ``U1 = D1 - S A1``, ``U2 = D2 - S A2``, ``D_b`` and the nonzero
    patterns (:func:`_pattern`) of ``(A1, A2)``, ``S``, ``(U1, U2)`` and ``E_vv^-1``
    (:func:`_schur_solve`)."""
    e_vv, a1, a2, d1, d2, diag = _per_step_size(h, coef, mv, fixed, beam_m)
    nv, m_in = a1.shape
    e_inv = np.empty((nv, nv))
    work, col = np.empty((nv, nv)), np.empty(nv)
    for c in range(nv):
        work[:] = e_vv
        col[:] = 0.0
        col[c] = 1.0
        _solve_in_place(work, col, nv)
        e_inv[:, c] = col
    s_mat = a1.T @ e_inv
    u1, u2 = -(s_mat @ a1), -(s_mat @ a2)
    for k in range(m_in):
        u1[k, k] += d1[k]
        u2[k, k] += d2[k]
    d12 = np.empty((2, m_in))
    d12[0], d12[1] = d1, d2
    a1, a2 = np.ascontiguousarray(a1), np.ascontiguousarray(a2)
    patterns = (_pattern(a1, a2), _pattern(s_mat, s_mat), _pattern(u1, u2),
                _pattern(e_inv, e_inv))  # fmt: skip
    return e_inv, a1, a2, s_mat, u1, u2, d12, diag, patterns


@numba.njit(cache=True, inline="always")
def _schur_solve(s: int, nv: int, pa: Any, dpa: Any, nz: Any, per_h: Any, sel: Any,
                 rhs: Any, work: Any, x: Any, g12: Any, h12: Any, small: Any,
                 g_nz: Any) -> None:  # fmt: skip
    """``rhs <- E^-1 rhs`` for the step's system ``E = [[E_vv, A1 P^T + A2 P'^T], [P A1^T,
    D_b + P (D1 P^T + D2 P'^T)]]`` through the suspension inputs ``y = A1^T x_v + (D1 P^T +
    D2 P'^T) x_b``: ``x_b = D_b^-1 (r_b - P y)``; with ``G1 = P^T D_b^-1 P``, ``G2 = P'^T
    D_b^-1 P``, ``h = P^T D_b^-1 r_b``, ``P'^T D_b^-1 r_b`` and the vehicle block
    eliminated by its inverse (:func:`_per_h`): ``(I + U1 G1 + U2 G2) y = D1 h1 + D2 h2 + S
    r_v'`` with ``r_v' = r_v - A1 h1 - A2 h2``, then ``x_v = E_vv^-1 (r_v' + A1 G1 y + A2
    G2 y)``. Zeros of ``P`` (a mode is under the pads of its own beam only) and of ``G1,
    G2`` (pads on different beams; pattern ``g_nz``, :func:`_pattern`) are skipped."""
    e_inv, a1, a2, s_mat, u1, u2, d12, diag, patterns = per_h
    m_in, nb = pa.shape[1], s - nv
    g1, g2, h1, h2 = g12[0], g12[1], h12[0], h12[1]
    g12[:] = 0.0
    h12[:] = 0.0
    for q in range(nb):
        dinv = 1.0 / diag[sel[nv + q] - nv]
        rb = dinv * rhs[nv + q]
        x[q] = dinv
        for a in range(1, nz[q, 0] + 1):
            k = nz[q, a]
            pk, dk = pa[q, k], dpa[q, k]
            h1[k] += pk * rb
            h2[k] += dk * rb
            for c in range(1, nz[q, 0] + 1):
                m = nz[q, c]
                g1[k, m] += pk * dinv * pa[q, m]
                g2[k, m] += dk * dinv * pa[q, m]
    _pattern_into(g1, g2, g_nz)
    _vehicle_block(nv, m_in, rhs, e_inv, a1, a2, s_mat, u1, u2, d12, g1, g2, h1, h2, work,
                   small, (*patterns, g_nz))  # fmt: skip
    for q in range(nb):
        acc = rhs[nv + q]
        for a in range(1, nz[q, 0] + 1):
            acc -= pa[q, nz[q, a]] * small[nz[q, a]]
        rhs[nv + q] = x[q] * acc


@numba.njit(cache=True, inline="always")
def _vehicle_block(nv: int, m_in: int, rhs: Any, e_inv: Any, a1: Any, a2: Any, s_mat: Any,
                   u1: Any, u2: Any, d12: Any, g1: Any, g2: Any, h1: Any, h2: Any, work: Any,
                   small: Any, patterns: Any) -> None:  # fmt: skip
    """The suspension inputs ``y`` into ``small[:m_in]`` and ``x_v`` into ``rhs[:nv]`` (the
    equations of :func:`_schur_solve`; products over the nonzeros of ``patterns``)."""
    d1, d2 = d12[0], d12[1]
    nz_a, nz_s, nz_u, nz_e, nz_g = patterns
    rv = small[m_in:]
    for i in range(nv):
        acc = rhs[i]
        for a in range(1, nz_a[i, 0] + 1):
            k = nz_a[i, a]
            acc -= a1[i, k] * h1[k] + a2[i, k] * h2[k]
        rv[i] = acc
    for k in range(m_in):
        acc = 0.0
        for a in range(1, nz_s[k, 0] + 1):
            acc += s_mat[k, nz_s[k, a]] * rv[nz_s[k, a]]
        small[k] = d1[k] * h1[k] + d2[k] * h2[k] + acc
    for k in range(m_in):  # I + U1 G1 + U2 G2, each entry's sum in ascending j
        work[k, :m_in] = 0.0
        for a in range(1, nz_u[k, 0] + 1):
            j = nz_u[k, a]
            uk1, uk2 = u1[k, j], u2[k, j]
            for c in range(1, nz_g[j, 0] + 1):
                m = nz_g[j, c]
                work[k, m] += uk1 * g1[j, m] + uk2 * g2[j, m]
        work[k, k] += 1.0
    _solve_in_place(work, small, m_in)
    for m in range(m_in):  # t1 = G1 y, t2 = G2 y into h1, h2
        h1[m], h2[m] = 0.0, 0.0
    for j in range(m_in):
        for c in range(1, nz_g[j, 0] + 1):
            m = nz_g[j, c]
            h1[j] += g1[j, m] * small[m]
            h2[j] += g2[j, m] * small[m]
    for i in range(nv):
        for a in range(1, nz_a[i, 0] + 1):
            k = nz_a[i, a]
            rv[i] += a1[i, k] * h1[k] + a2[i, k] * h2[k]
    for i in range(nv):
        acc = 0.0
        for a in range(1, nz_e[i, 0] + 1):
            acc += e_inv[i, nz_e[i, a]] * rv[nz_e[i, a]]
        rhs[i] = acc


@numba.njit(cache=True, inline="always")
def _predict(h: float, coef: Any, mv: Any, beam_m: Any, state: Any, pd: Any, pv: Any,
             w: Any, n: int, nz_m: Any) -> None:  # fmt: skip
    """``pd = d + h v + (1/2 - beta) h^2 a``, ``pv = v + (1 - gamma) h a``, ``w = a_m M a +
    a_f g`` of the first ``n`` unknowns (``state = (d, v, a, g)``; ``nz_m``: the nonzeros
    of ``M``)."""
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    c1, c2 = (0.5 - beta) * h * h, (1.0 - gamma) * h
    nv = mv.shape[0]
    for r in range(n):
        pd[r] = state[0, r] + h * state[1, r] + c1 * state[2, r]
        pv[r] = state[1, r] + c2 * state[2, r]
    for r in range(nv):
        acc = 0.0
        for a in range(1, nz_m[r, 0] + 1):
            acc += mv[r, nz_m[r, a]] * state[2, nz_m[r, a]]
        w[r] = am * acc + af * state[3, r]
    for r in range(nv, n):
        w[r] = am * (beam_m[r - nv] * state[2, r]) + af * state[3, r]


@numba.njit(cache=True, inline="always")
def _correct(h: float, coef: Any, mv: Any, beam_m: Any, state: Any, pd: Any, pv: Any,
             w: Any, n: int, nz_m: Any) -> None:  # fmt: skip
    """``d = pd + beta h^2 a``, ``v = pv + gamma h a``, ``g = -((1 - a_m) M a + w)/(1 - a_f)``
    of the first ``n`` unknowns."""
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    nv = mv.shape[0]
    for r in range(n):
        state[0, r] = pd[r] + beta * h * h * state[2, r]
        state[1, r] = pv[r] + gamma * h * state[2, r]
    for r in range(nv):
        acc = 0.0
        for a in range(1, nz_m[r, 0] + 1):
            acc += mv[r, nz_m[r, a]] * state[2, nz_m[r, a]]
        state[3, r] = -((1.0 - am) * acc + w[r]) / (1.0 - af)
    for r in range(nv, n):
        state[3, r] = -((1.0 - am) * beam_m[r - nv] * state[2, r] + w[r]) / (1.0 - af)


@numba.njit(cache=True, inline="always")
def _free_e(h: float, coef: Any, beam_m: Any, beam_c: Any, beam_k: Any, out: Any) -> None:
    """``E = (1 - a_m) m + (1 - a_f)(gamma h c + beta h^2 k)`` of every beam mode alone."""
    am, af, gamma, beta = coef[0], coef[1], coef[2], coef[3]
    for r in range(out.size):
        out[r] = (1.0 - am) * beam_m[r] + (1.0 - af) * (
            gamma * h * beam_c[r] + beta * h * h * beam_k[r]
        )


@numba.njit(cache=True, inline="always")
def _free_modes(coef: Any, coupling: bool, beam: Any, phi: Any, is_active: Any, nv: int,
                fixed: Any, e_free: Any, pd: Any, pv: Any, w: Any, state: Any,
                n_live: int) -> None:  # fmt: skip
    """New accelerations of the modes of the first ``n_live`` beams under no pad (uncoupled,
    one by one; ``E`` of each from :func:`_free_e`); the active beams' flags are cleared."""
    af = coef[1]
    weights, beam_c, beam_k = fixed[6], fixed[7], fixed[8]
    nm = phi.shape[3]
    for b in range(n_live):
        if is_active[b]:
            is_active[b] = False
            continue
        for mode in range(nm):
            r = nv + b * nm + mode
            c_, k_ = beam_c[r - nv], beam_k[r - nv]
            f = 0.0 if coupling else _free_load(beam[0], phi[0], weights, b, mode)
            state[2, r] = ((1.0 - af) * (f - c_ * pv[r] - k_ * pd[r]) - w[r]) / e_free[r - nv]


@numba.njit(cache=True, inline="always")
def _step(h: float, per_h: Any, e_free: Any, state: Any, z: Any, zd: Any, mv: Any,
          beam_m: Any, fixed: Any, coef: Any, coupling: bool, work: Any,
          n_live: int, vpat: Any) -> int:  # fmt: skip
    """One generalised-alpha step ``h`` of a case under the operators in ``work[0]`` (the
    step of :func:`~guideway.solvers.coupled_stepper.coupled_steps`, compiled), of the
    first ``n_live`` beams (:func:`_live_beams`: those past are at rest and stay so; raised
    to cover every beam under a pad). Returns ``n_live``."""
    (beam, phi, dphi), solve, (pd, pv, w, _), gather, _ = work
    e, rhs, sel, scratch, small, work3, g12, h12, _, g_nz = solve
    active, pa, dpa, is_active, nz = gather
    nv, nm = mv.shape[0], phi.shape[3]
    na = _gather(beam[0], phi[0], dphi[0], nm, active, pa, dpa) if coupling else 0
    for k in range(beam.shape[1]):
        for j in range(beam.shape[2]):
            n_live = max(n_live, beam[0, k, j] + 1)
    _predict(h, coef, mv, beam_m, state, pd, pv, w, nv + n_live * nm, vpat[3])
    s = nv + na * nm
    _support(s - nv, pa, dpa, nz)
    _rhs(s, nv, nm, active, pa, dpa, nz, z, zd, fixed, pv, pd, w, coef[1], sel, rhs, work3,
         vpat)  # fmt: skip
    _schur_solve(s, nv, pa, dpa, nz, per_h, sel, rhs, e, scratch, g12, h12, small, g_nz)
    for r in range(s):
        state[2, sel[r]] = rhs[r]
    for q in range(na):
        is_active[active[q]] = True
    _free_modes(coef, coupling, beam, phi, is_active, nv, fixed, e_free, pd, pv, w, state,
                n_live)  # fmt: skip
    _correct(h, coef, mv, beam_m, state, pd, pv, w, nv + n_live * nm, vpat[3])
    return n_live


@numba.njit(cache=True, inline="always")
def _case_outputs(b: int, veh: Any, mid: Any) -> Any:
    """Case ``b``'s arrays of :func:`_outputs`."""
    return (veh[4][b], veh[5][b], veh[6][b], veh[7][b], veh[8][b], veh[9][b], veh[10][b],
            veh[11][b], mid[0][b], mid[1][b], mid[2][b], mid[3][b])  # fmt: skip


@numba.njit(cache=True, inline="always")
def _live_beams(state: Any, nv: int, nm: int) -> int:
    """How many beams from the first one hold a nonzero state (``(4, n)``: ``d, v, a, g``).
    The beams past them are at rest and unloaded (no pad has reached them), so they stay
    exactly at rest: the steps skip them, which changes no number, and a step's cost does
    not grow with the chain's length."""
    for b in range((state.shape[1] - nv) // nm - 1, -1, -1):
        for r in range(nv + b * nm, nv + (b + 1) * nm):
            for q in range(4):
                if state[q, r] != 0.0:
                    return b + 1
    return 0


@numba.njit(cache=True, inline="always")
def _record(t: float, state: Any, z: Any, zd: Any, mv_inv: Any, case: Any, speed: float,
            coupling: bool, work: Any, acc: Any, live_rows: int, vpat: Any) -> None:  # fmt: skip
    """Outputs of a case's state under the operators in ``work[0]`` into ``work``'s sample
    arrays, added to its metrics at the sample time ``t`` (beam modes past ``live_rows``
    at rest; ``vpat``: :func:`_vehicle_patterns`)."""
    (beam, phi, dphi), solve, (_, _, _, qdd), _, sample = work
    nv = mv_inv.shape[0]
    nz_mi = vpat[4]
    for r in range(nv):
        acc_r = 0.0
        for a in range(1, nz_mi[r, 0] + 1):
            acc_r += mv_inv[r, nz_mi[r, a]] * state[3, nz_mi[r, a]]
        qdd[r] = -acc_r
    _outputs(state[0], state[1], qdd, beam[0], phi[0], dphi[0], z, zd, case, speed,
             coupling, sample, solve[8], live_rows, vpat[1])  # fmt: skip
    _accumulate(t, sample[0], sample[1], sample[4], acc)


@numba.njit(cache=True)
def _case_steps(b: int, state: Any, pos: Any, count: Any, tc: Any, brk: Any, t_before: Any,
                eps: Any, dt: Any, z: Any, zd: Any, veh: Any, beams: Any, geo: Any, mid: Any,
                coef: Any, coupling: bool, keep: bool, out: Any, acc: Any) -> None:  # fmt: skip
    """Case ``b``'s steps from sample ``pos[b]`` to ``count[b]``, or up to a kink."""
    mv = veh[0][b]
    nv, n, m_in = mv.shape[0], state.shape[2], z.shape[2]
    slots, nm = geo[12], geo[8].shape[3]
    work = _scratch(nv, n, m_in, slots, nm, out[0].shape[2], out[1].shape[2], out[3].shape[2])
    fixed = _case_fixed(b, veh, beams, geo[0][b])
    case_acc = (acc[0][b], acc[1][b], acc[2][b], acc[3][b], acc[4][b], acc[5][b], acc[6][b])
    case, mv_inv, speed = _case_outputs(b, veh, mid), veh[1][b], geo[0][b]
    beam_m, e_free = beams[0][b], np.empty(beams[0].shape[1])
    h_prev = -1.0
    per_h = _per_h(1.0, coef, mv, fixed, beam_m)
    n_live = _live_beams(state[b], nv, nm)
    vpat = _vehicle_patterns(fixed, mv, mv_inv)
    for i in range(pos[b], count[b]):
        h = tc[b, i] - (tc[b, i - 1] if i > 0 else t_before[b])
        # a step of the nominal size dt (to rounding of the sample times) is dt: one system
        # matrix for all, however the run is cut into chunks; eps = 1e-9 dt
        if abs(h - dt[b]) <= eps[b]:
            h = dt[b]
        if h != h_prev:
            per_h = _per_h(h, coef, mv, fixed, beam_m)
            _free_e(h, coef, beam_m, fixed[7], fixed[8], e_free)
            h_prev = h
        t_ops = tc[b, i] - eps[b] * brk[b, i]  # left limits at a kink
        beam, phi, dphi = work[0]
        _pad_ops(t_ops, b, geo, beam[0], phi[0], dphi[0])
        n_live = _step(h, per_h, e_free, state[b], z[b, i], zd[b, i], mv, beam_m, fixed, coef,
                       coupling, work, n_live, vpat)  # fmt: skip
        if brk[b, i]:  # the caller restarts from the right limits and records the sample
            pos[b] = i + 1
            return
        _record(tc[b, i], state[b], z[b, i], zd[b, i], mv_inv, case, speed, coupling, work,
                case_acc, n_live * nm, vpat)  # fmt: skip
        if keep:
            for q in range(5):
                out[q][b, i] = work[4][q]
    pos[b] = count[b]


@numba.njit(cache=True)
def batch_steps(state: Any, pos: Any, count: Any, tc: Any, brk: Any, t_before: Any, eps: Any,
                dt: Any, z: Any, zd: Any, veh: Any, beams: Any, geo: Any, mid: Any, coef: Any,
                coupling: bool, keep: bool, out: Any, acc: Any) -> None:  # fmt: skip
    """Steps of every case ``b`` from its sample ``pos[b]`` to ``count[b]`` of the chunk's
    sample times ``tc`` ``(B, T)`` (the step before the first from ``t_before[b]``; a step
    within ``eps[b]`` of the case's nominal step ``dt[b]`` is taken as ``dt[b]``), each
    case stopping after a step that ends on a kink (``brk``; ``pos[b]`` is then the next
    sample). ``state`` ``(B, 4, n)`` is updated in place; with ``keep`` the samples go to
    ``out`` = ``(y, deflection, force, displacement, moment)`` ``(B, T, ...)``; metrics to
    ``acc`` (:func:`_accumulate`, per case)."""
    for b in range(state.shape[0]):
        if pos[b] < count[b]:
            _case_steps(b, state, pos, count, tc, brk, t_before, eps, dt, z, zd, veh, beams, geo,
                        mid, coef, coupling, keep, out, acc)  # fmt: skip


@numba.njit(cache=True)
def record_sample(
    b: int,
    t_ops: float,
    t: float,
    state: Any,
    z: Any,
    zd: Any,
    veh: Any,
    beams: Any,
    geo: Any,
    mid: Any,
    coupling: bool,
    out: Any,
    acc: Any,
) -> None:
    """Record case ``b``'s state ``(4, n)`` as the sample at ``t`` with the operators of
    ``t_ops`` (the start of a run, or the right limits at a kink): its outputs into ``out``
    (one sample each) and its metrics into ``acc``."""  # fmt: skip
    nv, n, m_in = veh[0].shape[1], state.shape[1], z.size
    slots, nm = geo[12], geo[8].shape[3]
    work = _scratch(nv, n, m_in, slots, nm, out[0].size, out[1].size, out[3].size)
    case_acc = (acc[0][b], acc[1][b], acc[2][b], acc[3][b], acc[4][b], acc[5][b], acc[6][b])
    beam, phi, dphi = work[0]
    _pad_ops(t_ops, b, geo, beam[0], phi[0], dphi[0])
    vpat = _vehicle_patterns(_case_fixed(b, veh, beams, geo[0][b]), veh[0][b], veh[1][b])
    _record(t, state, z, zd, veh[1][b], _case_outputs(b, veh, mid), geo[0][b], coupling, work,
            case_acc, n - nv, vpat)  # fmt: skip
    for q in range(5):
        out[q][:] = work[4][q]
