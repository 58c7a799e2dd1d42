"""Compiled adaptive band integrals for delayed, pad-filtered inputs (numba).

For a batch of designs of one structure (cars whose suspensions sit at different
positions ``X_i`` and may have finite pads of length ``L_i``), this computes in one
compiled loop over designs what :func:`guideway.solvers.random._adaptive_mean_square`
computes design by design with array operations: the mean square of every output over
each band, ::

    sigma_y^2 = int_{f1}^{f2} |H_y(j w)|^2 S_g(f) df,   w = 2 pi f,   S_g(f) = c f^(-n)

    H_y(j w) = [P(j w) Z(j w)^-1 (K_g + j w C_g) + W_u + j w W_v] e(j w)
    Z = K - w^2 M + j w C,   P = Y_q + j w Y_v - w^2 Y_a,
    e_i(j w) = sin(w h_i)/(w h_i) exp(j w tau_i),   tau_i = X_i/v,   h_i = L_i/(2|v|)

(docs/models.md §4.1; :func:`guideway.solvers.frequency.frequency_response_array` is
the same frequency response in numpy). The spectrum is a power law (a
:class:`~guideway.models.profiles.RandomRoughness`): ``c = A |v|^(n-1)``.

The quadrature is that of :func:`guideway.solvers.quadrature.adaptive_band_integral`,
step for step: the same initial panels (a few geometric panels per decade, split at the
design's damped frequencies and their half-power neighbours), the same G7/K15 pair, the
same stopping rule (``sum |K15 - G7| <= rtol |I|`` per band and output, the budget shared
in proportion to panel width) and the same bisection of the panels that fail it. So the
panels are the same and the values agree with the array version to rounding
(``tests/solvers/test_delayed_kernels.py``). At each node the 2n x 2n complex system
``Z q = rhs`` is solved by Gaussian elimination with partial pivoting, in registers
instead of batched ``(B, nf, n, n)`` temporaries: the integrand costs well under a
microsecond per frequency instead of several. Why numba: see
:mod:`guideway.solvers.small_kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
import numpy.typing as npt

from guideway.models.equations import LinearModel
from guideway.models.linear_system import check_stable
from guideway.solvers.quadrature import NODES, WEIGHTS_G, WEIGHTS_K

__all__ = ["BREAKPOINT_MULTIPLES", "delayed_band_integrals"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

#: a mode's damped frequency plus these multiples of its half-power half-width are where
#: initial panels start (as in :func:`guideway.solvers.random._breakpoints`)
BREAKPOINT_MULTIPLES = np.array([-4.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0])

IntArray = npt.NDArray[np.intp]
#: sparse real coefficients: ``(target, feature)`` pairs (T, 2) and values per design (B, T)
Terms = tuple[IntArray, FloatArray]
#: ``(mats, rhs, rows, geometry, psd, poles, forcing, vq, modal)``: the arrays of
#: :func:`_integrand` and of :func:`_modal_panel` (used for the designs with ``modal[d]``)
Model = tuple[
    FloatArray,
    Terms,
    Terms,
    FloatArray,
    FloatArray,
    ComplexArray,
    ComplexArray,
    ComplexArray,
    npt.NDArray[np.bool_],
]
#: per-panel scratch of :func:`_modal_panel`: inputs, modes, features, outputs (re, im)
Scratch = tuple[
    FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray
]
#: scratch: ``Z`` (n, n), features (3n + 2m), outputs (p) complex and (p) real; the modal
#: evaluation's scratch
Work = tuple[ComplexArray, ComplexArray, ComplexArray, FloatArray, Scratch]
#: scratch of the adaptive loop: work, node values, K15 integrals and their errors
Buffers = tuple[Work, FloatArray, FloatArray, FloatArray]

#: eigenvector matrices worse conditioned than this use the complex solve per frequency
MAX_EIGENVECTOR_CONDITION = 1e7

#: status codes of the kernel
OK, TOO_MANY_PANELS, NOT_FINITE = 0, 1, 2

#: panels the kernel's scratch holds at first (it grows when a design needs more)
SCRATCH_PANELS = 256
#: a scratch grown past this many panels by one design is given back after that design
#: (one design near ``max_panels`` would otherwise keep its gigabyte for the whole batch)
SCRATCH_PANELS_KEPT = 4096


@numba.njit(cache=True, error_model="numpy")
def _solve(z: ComplexArray, q: ComplexArray, n: int) -> None:  # pragma: no cover - compiled
    """Solve ``z x = q[:n]`` in place (``q[:n]`` becomes ``x``; ``z`` is overwritten by its
    factors) by Gaussian elimination with partial pivoting (pivot by ``|re| + |im|``, as
    LAPACK's ``izamax``); the reciprocal of each pivot is formed once, in real arithmetic."""
    for col in range(n):
        piv, best = col, abs(z[col, col].real) + abs(z[col, col].imag)
        for r in range(col + 1, n):
            size = abs(z[r, col].real) + abs(z[r, col].imag)
            if size > best:
                piv, best = r, size
        if piv != col:
            for c in range(col, n):
                z[col, c], z[piv, c] = z[piv, c], z[col, c]
            q[col], q[piv] = q[piv], q[col]
        p = z[col, col]
        scale = 1.0 / (p.real * p.real + p.imag * p.imag)
        inv = complex(p.real * scale, -p.imag * scale)
        z[col, col] = inv
        for r in range(col + 1, n):
            factor = z[r, col] * inv
            if factor != 0:
                for c in range(col + 1, n):
                    z[r, c] -= factor * z[col, c]
                q[r] -= factor * q[col]
    for r in range(n - 1, -1, -1):
        acc = q[r]
        for c in range(r + 1, n):
            acc -= z[r, c] * q[c]
        q[r] = acc * z[r, r]


@numba.njit(cache=True, error_model="numpy")
def _integrand(
    f: float,
    d: int,
    mats: FloatArray,
    rhs_index: IntArray,
    rhs_coef: FloatArray,
    row_index: IntArray,
    row_coef: FloatArray,
    geometry: FloatArray,
    psd: FloatArray,
    z: ComplexArray,
    feat: ComplexArray,
    acc: ComplexArray,
    out: FloatArray,
) -> None:  # pragma: no cover - compiled
    """``|H_y(j 2 pi f)|^2 S_g(f)`` of every output of design ``d`` into ``out``.

    ``model = (mats, rhs, rows, geometry, psd)``: ``mats[d] = (M, C, K)`` (3, n, n);
    ``rhs`` the terms ``(dof, feature, coefficient[d])`` of ``K_g e + j w C_g e`` over
    the input features ``[e, j w e]``; ``rows`` the terms ``(output, feature,
    coefficient[d])`` of ``y`` over the features ``[q, j w q, -w^2 q, e, j w e]``
    (:func:`terms`); ``geometry = (tau, h)`` (2, m); ``psd = (c, n)``."""
    n, m = mats.shape[2], geometry.shape[1]
    w = 2.0 * math.pi * f
    w2 = w * w
    for i in range(m):
        arg = w * geometry[1, i]
        filt = math.sin(arg) / arg if arg != 0.0 else 1.0
        phase = w * geometry[0, i]
        e = (
            complex(filt * math.cos(phase), filt * math.sin(phase))
            if phase != 0.0
            else complex(filt, 0.0)
        )
        feat[3 * n + i] = e
        feat[3 * n + m + i] = complex(-w * e.imag, w * e.real)
    for r in range(n):
        for c in range(n):
            z[r, c] = complex(mats[d, 2, r, c] - w2 * mats[d, 0, r, c], w * mats[d, 1, r, c])
        feat[r] = 0j
    for t in range(rhs_index.shape[0]):
        feat[rhs_index[t, 0]] += rhs_coef[d, t] * feat[3 * n + rhs_index[t, 1]]
    _solve(z, feat, n)
    for c in range(n):
        x = feat[c]
        feat[n + c] = complex(-w * x.imag, w * x.real)
        feat[2 * n + c] = -w2 * x
    s = psd[0] / (f * f) if psd[1] == 2.0 else psd[0] * f ** (-psd[1])
    acc[:] = 0j
    for t in range(row_index.shape[0]):
        acc[row_index[t, 0]] += row_coef[d, t] * feat[row_index[t, 1]]
    for o in range(out.size):
        out[o] = (acc[o].real * acc[o].real + acc[o].imag * acc[o].imag) * s


@numba.njit(cache=True, error_model="numpy")
def _pad_filter(arg: float) -> float:  # pragma: no cover - compiled
    """``sin(x)/x`` (1 at 0): the average of ``exp(j w t)`` over a pad's passage."""
    return math.sin(arg) / arg if arg != 0.0 else 1.0


@numba.njit(cache=True, error_model="numpy")
def _inputs_at(
    w: FloatArray, geometry: FloatArray, e_re: FloatArray, e_im: FloatArray
) -> None:  # pragma: no cover - compiled
    """``e_i(j w)`` (m, J) at the angular frequencies ``w`` (J,), real and imaginary parts."""
    for i in range(geometry.shape[1]):
        # the first input is undelayed (its e is its filter): reuse it for equal pads
        reuse = i > 0 and geometry[0, 0] == 0.0 and geometry[1, i] == geometry[1, 0]
        for j in range(w.size):
            filt = e_re[0, j] if reuse else _pad_filter(w[j] * geometry[1, i])
            phase = w[j] * geometry[0, i]
            if phase != 0.0:
                e_re[i, j], e_im[i, j] = filt * math.cos(phase), filt * math.sin(phase)
            else:
                e_re[i, j], e_im[i, j] = filt, 0.0


@numba.njit(cache=True, error_model="numpy")
def _modal_panel(
    w: FloatArray, d: int, model: Model, scratch: Scratch, fx: FloatArray
) -> None:  # pragma: no cover - compiled
    """``|H_y|^2`` (without ``S_g``) of design ``d`` at the frequencies ``w`` (J,) into
    ``fx`` (p, J) from the modal form: ``x_k = sum_i R_ki e_i / (j w - p_k)``,
    ``q = V_q x``, then the output terms over ``[q, j w q, -w^2 q, e, j w e]``. Every loop
    runs over the frequencies innermost (vectorised by the compiler)."""
    _, _, (row_index, row_coef), geometry, _, poles, forcing, vq, _ = model
    e_re, e_im, x_re, x_im, f_re, f_im, y_re, y_im = scratch
    n, m, s, nj = vq.shape[1], geometry.shape[1], poles.shape[1], w.size
    _inputs_at(w, geometry, e_re, e_im)
    for k in range(s):
        pr, pi = poles[d, k].real, poles[d, k].imag
        x_re[k, :nj], x_im[k, :nj] = 0.0, 0.0
        for i in range(m):  # the modal forcing sum_i R_ki e_i
            rr, ri = forcing[d, k, i].real, forcing[d, k, i].imag
            for j in range(nj):
                x_re[k, j] += rr * e_re[i, j] - ri * e_im[i, j]
                x_im[k, j] += rr * e_im[i, j] + ri * e_re[i, j]
        for j in range(nj):  # divided by j w - p_k
            u_re, u_im = x_re[k, j], x_im[k, j]
            den_re, den_im = -pr, w[j] - pi
            scale = 1.0 / (den_re * den_re + den_im * den_im)
            x_re[k, j] = (u_re * den_re + u_im * den_im) * scale
            x_im[k, j] = (u_im * den_re - u_re * den_im) * scale
    for c in range(n):
        f_re[c, :nj], f_im[c, :nj] = 0.0, 0.0
        for k in range(s):
            vr, vi = vq[d, c, k].real, vq[d, c, k].imag
            for j in range(nj):
                f_re[c, j] += vr * x_re[k, j] - vi * x_im[k, j]
                f_im[c, j] += vr * x_im[k, j] + vi * x_re[k, j]
    _features(w, n, m, e_re, e_im, f_re, f_im)
    y_re[:, :nj], y_im[:, :nj] = 0.0, 0.0
    for t in range(row_index.shape[0]):
        o, g, coef = row_index[t, 0], row_index[t, 1], row_coef[d, t]
        for j in range(nj):
            y_re[o, j] += coef * f_re[g, j]
            y_im[o, j] += coef * f_im[g, j]
    for o in range(fx.shape[0]):
        for j in range(nj):
            fx[o, j] = y_re[o, j] * y_re[o, j] + y_im[o, j] * y_im[o, j]


@numba.njit(cache=True, error_model="numpy")
def _features(
    w: FloatArray,
    n: int,
    m: int,
    e_re: FloatArray,
    e_im: FloatArray,
    f_re: FloatArray,
    f_im: FloatArray,
) -> None:  # pragma: no cover - compiled
    """Fill the features ``j w q, -w^2 q, e, j w e`` after ``q`` (rows ``0..n``)."""
    for c in range(n):
        for j in range(w.size):
            f_re[n + c, j], f_im[n + c, j] = -w[j] * f_im[c, j], w[j] * f_re[c, j]
            w2 = w[j] * w[j]
            f_re[2 * n + c, j], f_im[2 * n + c, j] = -w2 * f_re[c, j], -w2 * f_im[c, j]
    for i in range(m):
        for j in range(w.size):
            f_re[3 * n + i, j], f_im[3 * n + i, j] = e_re[i, j], e_im[i, j]
            f_re[3 * n + m + i, j] = -w[j] * e_im[i, j]
            f_im[3 * n + m + i, j] = w[j] * e_re[i, j]


@numba.njit(cache=True, error_model="numpy")
def _initial_panels(
    grid: FloatArray, grid_start: npt.NDArray[np.intp], breaks: FloatArray, cap: int
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.intp], int]:  # pragma: no cover
    """Panels of every band (geometric edges ``grid[grid_start[i]:grid_start[i+1]]`` split
    at the breakpoints inside the band), arrays of capacity ``cap``; and their count."""
    nb = grid_start.size - 1
    total = grid.size + nb * breaks.size
    cap = max(cap, 2 * total)
    a, b = np.empty(cap), np.empty(cap)
    band = np.empty(cap, dtype=np.intp)
    count = 0
    for i in range(nb):
        g = grid[grid_start[i] : grid_start[i + 1]]
        lo, hi = g[0], g[-1]
        edges = np.empty(g.size + breaks.size)
        k = 0
        for x in g:
            edges[k] = x
            k += 1
        for x in breaks:
            if lo < x < hi:
                edges[k] = x
                k += 1
        edges = np.unique(edges[:k])
        for j in range(edges.size - 1):
            a[count], b[count], band[count] = edges[j], edges[j + 1], i
            count += 1
    return a, b, band, count


@numba.njit(cache=True, error_model="numpy")
def _breakpoints(poles: ComplexArray) -> FloatArray:  # pragma: no cover - compiled
    """Damped frequencies of the modes (poles with positive imaginary part) and their
    half-power neighbours [Hz], the positive ones."""
    out = np.empty(poles.size * BREAKPOINT_MULTIPLES.size)
    k = 0
    for p in poles:
        if p.imag > 0:
            fd, sigma = p.imag / (2 * math.pi), -p.real / (2 * math.pi)
            for mult in BREAKPOINT_MULTIPLES:
                x = fd + mult * sigma
                if x > 0:
                    out[k] = x
                    k += 1
    return out[:k]


@numba.njit(cache=True, error_model="numpy")
def _values(
    a: FloatArray, b: FloatArray, count: int, d: int, model: Model, work: Work, fx: FloatArray
) -> None:  # pragma: no cover - compiled
    """The integrand (p, 15 count) of design ``d`` at the K15 nodes of the first ``count``
    panels ``[a, b]``: all nodes in one modal evaluation, or one complex solve per node."""
    mats, (rhs_index, rhs_coef), (row_index, row_coef), geometry, psd = model[:5]
    z, feat, acc, column, scratch = work
    nj = NODES.size
    f = np.empty(count * nj)
    for j in range(count):
        half, mid = 0.5 * (b[j] - a[j]), 0.5 * (a[j] + b[j])
        for i in range(nj):
            f[j * nj + i] = mid + half * NODES[i]
    if model[8][d]:
        _modal_panel(2.0 * math.pi * f, d, model, scratch, fx)
        for t in range(f.size):
            s = psd[0] / (f[t] * f[t]) if psd[1] == 2.0 else psd[0] * f[t] ** (-psd[1])
            for o in range(fx.shape[0]):
                fx[o, t] *= s
        return
    for t in range(f.size):
        _integrand(f[t], d, mats, rhs_index, rhs_coef, row_index, row_coef, geometry, psd,
                   z, feat, acc, column)  # fmt: skip
        fx[:, t] = column


@numba.njit(cache=True, error_model="numpy")
def _kronrod(
    a: FloatArray, b: FloatArray, count: int, fx: FloatArray, kron: FloatArray, err: FloatArray
) -> bool:  # pragma: no cover - compiled
    """K15 integrals (count, p) of the panels from the node values ``fx`` (p, 15 count)
    into ``kron``, their errors ``|K15 - G7|`` into ``err``; False if a value is not
    finite."""
    nj = NODES.size
    for j in range(count):
        half = 0.5 * (b[j] - a[j])
        for o in range(fx.shape[0]):
            k_sum, g_sum = 0.0, 0.0
            for i in range(nj):
                value = fx[o, j * nj + i]
                if not math.isfinite(value):
                    return False
                k_sum += WEIGHTS_K[i] * value
                g_sum += WEIGHTS_G[i] * value
            kron[j, o] = half * k_sum
            err[j, o] = abs(kron[j, o] - half * g_sum)
    return True


@numba.njit(cache=True, error_model="numpy")
def _work(n: int, m: int, s: int, p: int, columns: int) -> Work:  # pragma: no cover - compiled
    """Scratch for :func:`_values` with room for ``columns`` nodes."""
    nf = 3 * n + 2 * m
    scratch = (np.empty((m, columns)), np.empty((m, columns)), np.empty((s, columns)),
               np.empty((s, columns)), np.empty((nf, columns)), np.empty((nf, columns)),
               np.empty((p, columns)), np.empty((p, columns)))  # fmt: skip
    return (np.empty((n, n), np.complex128), np.empty(nf, np.complex128),
            np.empty(p, np.complex128), np.empty(p), scratch)  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _buffers(n: int, m: int, s: int, p: int, panels: int) -> Buffers:  # pragma: no cover
    """Scratch of :func:`_adaptive_design` for up to ``panels`` panels: :func:`_work`,
    the node values (p, 15 panels), the K15 integrals and their errors (panels, p)."""
    columns = panels * NODES.size
    return (_work(n, m, s, p, columns), np.empty((p, columns)), np.empty((panels, p)),
            np.empty((panels, p)))  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _adaptive_design(
    d: int,
    model: Model,
    n_out: int,
    panels: tuple[FloatArray, FloatArray, npt.NDArray[np.intp], int],
    width: FloatArray,
    tolerance: FloatArray,
    done: FloatArray,
    buffers: Buffers,
) -> tuple[int, Buffers]:  # pragma: no cover - compiled
    """Adaptive integrals (nb, p) of design ``d`` into ``done`` from the initial
    ``panels``; ``tolerance = (rtol, atol, max_panels)``. Returns a status code and the
    scratch (:func:`_buffers`: ``buffers``, or larger ones if the panels outgrew them;
    the loops index the panels and nodes in use only, so larger scratch changes no
    number)."""
    a, b, band, count = panels
    n, m, p, s = model[0].shape[2], model[3].shape[1], n_out, model[5].shape[1]
    if buffers[2].shape[0] < a.size:
        buffers = _buffers(n, m, s, p, a.size)
    work, fx, kron, err = buffers
    total = count
    done[:] = 0.0
    while count:
        _values(a, b, count, d, model, work, fx)
        if not _kronrod(a, b, count, fx, kron, err):
            return NOT_FINITE, (work, fx, kron, err)
        estimate = done.copy()
        for j in range(count):
            estimate[band[j]] += kron[j]
        keep = 0
        for j in range(count):
            share = (b[j] - a[j]) / width[band[j]]
            ok = True
            for o in range(p):
                if err[j, o] > (tolerance[0] * abs(estimate[band[j], o]) + tolerance[1]) * share:
                    ok = False
                    break
            if ok:
                done[band[j]] += kron[j]
            else:
                a[keep], b[keep], band[keep] = a[j], b[j], band[j]
                keep += 1
        if keep == 0:
            break
        total += keep
        if total > tolerance[2]:
            return TOO_MANY_PANELS, (work, fx, kron, err)
        if 2 * keep > a.size:
            a, b = np.concatenate((a, np.empty(2 * keep))), np.concatenate((b, np.empty(2 * keep)))
            band = np.concatenate((band, np.empty(2 * keep, np.intp)))
            if kron.shape[0] < a.size:
                work, fx, kron, err = _buffers(n, m, s, p, a.size)
        for j in range(keep):
            mid = 0.5 * (a[j] + b[j])
            a[keep + j], b[keep + j], band[keep + j] = mid, b[j], band[j]
            b[j] = mid
        count = 2 * keep
    return OK, (work, fx, kron, err)


@numba.njit(cache=True, error_model="numpy")
def _kernel(
    model: Model,
    poles: ComplexArray,
    grid: FloatArray,
    grid_start: npt.NDArray[np.intp],
    tolerance: FloatArray,
    result: FloatArray,
    status: npt.NDArray[np.intp],
    scratch_panels: tuple[int, int],
) -> None:  # pragma: no cover - compiled
    """Every design's integrals into ``result`` (B, nb, p) and status codes (B,).

    The scratch is allocated once for the batch, for ``scratch_panels[0]`` panels, and
    reused design after design (grown when a design's panels outgrow it; given back after
    a design that grew it past ``scratch_panels[1]``): allocated per design, its megabytes
    came from fresh pages (the C allocator maps blocks this large one by one), and touching
    them cost as much as the arithmetic."""
    width = np.empty(grid_start.size - 1)
    for i in range(width.size):
        width[i] = grid[grid_start[i + 1] - 1] - grid[grid_start[i]]
    n, m, p, s = model[0].shape[2], model[3].shape[1], result.shape[2], model[5].shape[1]
    first, kept = scratch_panels
    buffers = _buffers(n, m, s, p, first)
    for d in range(poles.shape[0]):
        panels = _initial_panels(grid, grid_start, _breakpoints(poles[d]), 256)
        status[d], buffers = _adaptive_design(d, model, p, panels, width, tolerance,
                                              result[d], buffers)  # fmt: skip
        if buffers[2].shape[0] > kept:
            buffers = _buffers(n, m, s, p, first)


def terms(coefficients: FloatArray) -> Terms:
    """Sparse form of real coefficients (B, targets, features): the ``(target, feature)``
    pairs nonzero in any design, and their values per design."""
    pairs = np.argwhere(np.any(coefficients != 0.0, axis=0)).astype(np.intp)
    values = (
        coefficients[:, pairs[:, 0], pairs[:, 1]]
        if pairs.size
        else np.zeros((len(coefficients), 0))
    )
    return np.ascontiguousarray(pairs), np.ascontiguousarray(values, dtype=float)


def compiled_model(
    model: LinearModel,
    rows: Sequence[int],
    speed_m_per_s: float,
    psd_coefficient: float,
    psd_exponent: float,
) -> Model:
    """The arrays of the kernel for the output ``rows`` of ``model`` at speed ``v``,
    roughness ``S_g(f) = psd_coefficient f^(-psd_exponent)``.

    The delays are taken relative to the first suspension: ``|H_y|^2`` does not change
    when every input is shifted by one common phase."""
    x = model.input_positions_m
    sel = list(rows)
    batch = model.batch_size
    mats = np.ascontiguousarray(np.stack([model.mass, model.damping, model.stiffness], axis=1))
    rhs = terms(np.concatenate([model.input_stiffness, model.input_damping], axis=2))
    direct = np.broadcast_to(
        np.concatenate([model.w_u[sel], model.w_v[sel]], axis=1), (batch, len(sel), 2 * x.size)
    )
    out = terms(
        np.concatenate([model.y_q[:, sel], model.y_v[:, sel], model.y_a[:, sel], direct], axis=2)
    )
    geometry = np.stack(
        [(x - x[0]) / speed_m_per_s, model.pad_lengths_m / (2 * abs(speed_m_per_s))]
    )
    psd = np.array([psd_coefficient, psd_exponent], dtype=float)
    poles, forcing, vq, modal = modal_form(model)
    return (mats, rhs, out, np.ascontiguousarray(geometry, dtype=float), psd, poles, forcing,
            vq, modal)  # fmt: skip


def modal_form(
    model: LinearModel,
) -> tuple[ComplexArray, ComplexArray, ComplexArray, npt.NDArray[np.bool_]]:
    """Poles ``p_k`` (B, 2n), modal forcing ``R = V^-1 (B + A B')`` (B, 2n, m) and the
    displacement rows ``V_q`` (B, n, 2n) of the eigenvectors of ``x' = A x + B u + B' u'``
    (``x = [q, q']``), so that ``q(j w) = V_q diag(1/(j w - p)) R e(j w)``; and per design
    whether its eigenvector matrix is well conditioned (``||V||_1 ||V^-1||_1 < 1e7``: the
    others use the complex solve per frequency). Raises for unstable designs."""
    n = model.n_dof
    a = model.state_matrix()
    minv = np.linalg.solve(
        model.mass, np.concatenate([model.input_stiffness, model.input_damping], axis=2)
    )
    m = model.n_inputs
    b_u = np.concatenate([np.zeros_like(minv[..., :m]), minv[..., :m]], axis=1)
    b_rate = np.concatenate([np.zeros_like(minv[..., m:]), minv[..., m:]], axis=1)
    poles, vecs = np.linalg.eig(a)
    poles = np.asarray(poles, dtype=complex)
    check_stable(poles)
    vecs = np.asarray(vecs, dtype=complex)
    with np.errstate(all="ignore"):
        inv = np.linalg.inv(vecs)
        cond = np.abs(vecs).sum(axis=1).max(axis=1) * np.abs(inv).sum(axis=1).max(axis=1)
        forcing = inv @ (b_u + a @ b_rate)
    modal = (
        np.isfinite(cond)
        & (cond < MAX_EIGENVECTOR_CONDITION)
        & np.all(np.isfinite(forcing), axis=(1, 2))
    )
    return poles, np.ascontiguousarray(forcing), np.ascontiguousarray(vecs[:, :n]), modal


def delayed_band_integrals(
    model: Model,
    n_out: int,
    bands: FloatArray,
    *,
    rtol: float,
    atol: float = 0.0,
    max_panels: int = 200_000,
) -> tuple[FloatArray, npt.NDArray[np.intp]]:
    """Band integrals (B, nb, n_out) of ``|H_y|^2 S_g`` for every design, and a status per
    design (0 converged, 1 more than ``max_panels`` panels, 2 integrand not finite).

    ``model`` from :func:`compiled_model` (its poles give the breakpoints); ``bands``
    (nb, 2) in Hz with ``0 < low < high``; ``rtol``, ``atol``, ``max_panels`` as in
    :func:`guideway.solvers.quadrature.adaptive_band_integral`.
    """
    grids = []
    for lo, hi in bands:
        n_geo = max(2, int(np.ceil(4 * np.log10(hi / lo))))
        grids.append(np.geomspace(lo, hi, n_geo + 1))
    grid = np.concatenate(grids)
    grid_start = np.concatenate([[0], np.cumsum([g.size for g in grids])]).astype(np.intp)
    poles = model[5]
    batch = poles.shape[0]
    result = np.zeros((batch, bands.shape[0], n_out))
    status = np.zeros(batch, dtype=np.intp)
    tolerance = np.array([rtol, atol, float(max_panels)])
    _kernel(model, np.ascontiguousarray(poles, dtype=complex), grid, grid_start, tolerance,
            result, status, (int(SCRATCH_PANELS), int(SCRATCH_PANELS_KEPT)))  # fmt: skip
    return result, status
