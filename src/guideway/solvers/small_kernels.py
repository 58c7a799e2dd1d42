"""Compiled band integrals of batches of small state-space models (numba).

For every design ``i`` of a batch, with ``A`` of size 2 or 4, this computes in one compiled
loop what :func:`guideway.solvers.small_systems.poles_and_residues` followed by
:func:`guideway.solvers.quadrature.rational_band_integral` compute with array operations:

1. ``chi(s) = det(sI - A)`` and the adjugate by Faddeev-LeVerrier;
2. its roots in closed form (quadratic formula, Ferrari's quartic), three Newton steps;
3. residues ``R_ok = C_o adj(p_k I - A) B / chi'(p_k)``;
4. ``int_{w1}^{w2} |D_o + sum_k R_ok / (jw - p_k)|^2 dw`` in closed form (logarithms).

The arithmetic is the same, step for step, so results agree with the array version to
rounding (``tests/solvers/test_small_kernels.py``); the ``ok`` flags follow the same rules
(roots finite, last Newton step below ``1e-10`` relative, poles separated by more than
``1e-6`` of the largest, residues finite), and designs not ``ok`` are left to the
eigen-decomposition by the caller. The loop keeps every intermediate in registers instead of
``(B, ...)`` temporaries: for a batch of 10^4 one-dimensional cars it takes about a tenth of
the array version's time. Why numba: it compiles this scalar loop to machine code with no
build step (``cache=True`` keeps the compiled code on disk between runs).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

from guideway.models.equations import LinearModel

__all__ = ["lumped_velocity_realisation", "small_band_integrals"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

_MIN_SEPARATION = 1e-6
_MAX_NEWTON_STEP = 1e-10


@numba.njit(cache=True, error_model="numpy")
def _cdiv(a: complex, b: complex) -> complex:  # pragma: no cover - compiled
    """``a / b`` without scaling (the values here are far from overflow); ``b = 0`` gives
    a non-finite result instead of raising."""
    den = b.real * b.real + b.imag * b.imag
    return complex(
        (a.real * b.real + a.imag * b.imag) / den, (a.imag * b.real - a.real * b.imag) / den
    )


@numba.njit(cache=True, error_model="numpy")
def _csqrt(z: complex) -> complex:  # pragma: no cover - compiled
    """Principal square root in real arithmetic (cheaper than ``cmath.sqrt`` here)."""
    x, y = z.real, z.imag
    r = math.hypot(x, y)
    if r == 0.0:
        return 0j
    if x >= 0.0:
        t = math.sqrt(0.5 * (r + x))
        return complex(t, y / (2.0 * t))
    t = math.sqrt(0.5 * (r - x))
    return complex(abs(y) / (2.0 * t), math.copysign(t, y))


@numba.njit(cache=True, error_model="numpy")
def _clog(z: complex) -> complex:  # pragma: no cover - compiled
    """Principal logarithm ``log|z| + j arg z``."""
    return complex(math.log(math.hypot(z.real, z.imag)), math.atan2(z.imag, z.real))


@numba.njit(cache=True, error_model="numpy")
def _ccbrt(z: complex) -> complex:  # pragma: no cover - compiled
    """Principal cube root ``|z|^(1/3) exp(j arg(z) / 3)``."""
    r = math.hypot(z.real, z.imag) ** (1.0 / 3.0)
    phi = math.atan2(z.imag, z.real) / 3.0
    return complex(r * math.cos(phi), r * math.sin(phi))


@numba.njit(cache=True, error_model="numpy")
def _real_quadratic(lin: float, const: float, z: ComplexArray, j: int) -> None:  # pragma: no cover
    """Roots of ``s^2 + lin s + const`` (real coefficients) into ``z[j], z[j + 1]``: the
    larger without cancellation, the other from the product of the roots."""
    disc = lin * lin - 4.0 * const
    if disc >= 0.0:
        big = -0.5 * (lin + math.copysign(math.sqrt(disc), lin))
        z[j] = big
        z[j + 1] = const / big
    else:
        im = 0.5 * math.sqrt(-disc)
        z[j] = complex(-0.5 * lin, im)
        z[j + 1] = complex(-0.5 * lin, -im)


@numba.njit(cache=True, error_model="numpy")
def _largest_cubic_root(pp: float, qq: float) -> float:  # pragma: no cover - compiled
    """Largest real root of ``t^3 + pp t + qq`` (Cardano; trigonometric for three roots)."""
    half_q, third_p = 0.5 * qq, pp / 3.0
    disc = half_q * half_q + third_p * third_p * third_p
    if disc > 0.0:
        u = np.cbrt(-half_q - math.copysign(math.sqrt(disc), half_q))  # the larger |u|
        return u - third_p / u if u != 0.0 else 0.0
    if third_p == 0.0:
        return 0.0
    radius = math.sqrt(-third_p)
    cos_arg = min(1.0, max(-1.0, -half_q / (radius * radius * radius)))
    return 2.0 * radius * math.cos(math.acos(cos_arg) / 3.0)


@numba.njit(cache=True, error_model="numpy")
def _characteristic(a: FloatArray, coeffs: FloatArray) -> None:  # pragma: no cover - compiled
    """``det(sI - A) = s^n + c_1 s^(n-1) + ... + c_n`` for n = 2, 4 from the principal minors
    (``c_k = (-1)^k`` times the sum of the k x k principal minors)."""
    n = a.shape[0]
    coeffs[0] = 1.0
    if n == 2:
        coeffs[1] = -(a[0, 0] + a[1, 1])
        coeffs[2] = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        return
    trace = a[0, 0] + a[1, 1] + a[2, 2] + a[3, 3]
    minors2 = 0.0
    for r in range(4):
        for s in range(r + 1, 4):
            minors2 += a[r, r] * a[s, s] - a[r, s] * a[s, r]
    minors3 = 0.0
    for skip in range(4):  # the principal 3 x 3 minor without row and column `skip`
        i0, i1, i2 = int(skip <= 0), 1 + int(skip <= 1), 2 + int(skip <= 2)
        minors3 += (
            a[i0, i0] * (a[i1, i1] * a[i2, i2] - a[i1, i2] * a[i2, i1])
            - a[i0, i1] * (a[i1, i0] * a[i2, i2] - a[i1, i2] * a[i2, i0])
            + a[i0, i2] * (a[i1, i0] * a[i2, i1] - a[i1, i1] * a[i2, i0])
        )
    # det by Laplace expansion along rows 0-1: sum of +- (2 x 2 minor of rows 0-1, columns
    # j < l2) (complementary minor of rows 2-3)
    det = 0.0
    for j in range(4):
        for l2 in range(j + 1, 4):
            top = a[0, j] * a[1, l2] - a[0, l2] * a[1, j]
            c0 = 0  # the complementary columns c0 < c1
            while c0 in (j, l2):
                c0 += 1
            c1 = c0 + 1
            while c1 in (j, l2):
                c1 += 1
            bottom = a[2, c0] * a[3, c1] - a[2, c1] * a[3, c0]
            sign = 1.0 if (j + l2) % 2 == 1 else -1.0
            det += sign * top * bottom
    coeffs[1] = -trace
    coeffs[2] = minors2
    coeffs[3] = -minors3
    coeffs[4] = det


@numba.njit(cache=True, error_model="numpy")
def _roots(coeffs: FloatArray, n: int, z: ComplexArray) -> bool:  # pragma: no cover - compiled
    if n == 2:
        _real_quadratic(coeffs[1], coeffs[2], z, 0)
    else:
        # Ferrari with s = y - b/4: y^4 + p y^2 + q y + r factors over the reals with the
        # largest root m >= 0 of the resolvent m^3 + p m^2 + (p^2/4 - r) m - q^2/8
        # (negative at m = 0), as y^2 -+ sqrt(2m) y + p/2 + m +- q / (2 sqrt(2m))
        b, c2, d, e = coeffs[1], coeffs[2], coeffs[3], coeffs[4]
        b2 = b * b
        p = c2 - 0.375 * b2
        q = d - 0.5 * b * c2 + 0.125 * b2 * b
        r = e - 0.25 * b * d + 0.0625 * b2 * c2 - 3.0 * b2 * b2 / 256.0
        a1 = 0.25 * p * p - r
        m = _largest_cubic_root(
            a1 - p * p / 3.0, 2.0 * p * p * p / 27.0 - p * a1 / 3.0 - q * q / 8.0
        )
        m = max(m - p / 3.0, 0.0)
        s2m = math.sqrt(2.0 * m)
        shift = q / (2.0 * s2m)  # s2m = 0 (q = 0): not finite, the caller falls back
        _real_quadratic(-s2m, 0.5 * p + m + shift, z, 0)
        _real_quadratic(s2m, 0.5 * p + m - shift, z, 2)
        for k in range(4):
            z[k] -= 0.25 * b
    for k in range(n):
        if not (np.isfinite(z[k].real) and np.isfinite(z[k].imag)):
            return False
    settled = True
    k = 0
    while k < n:
        x = z[k]
        # a complex pair from one real quadratic: polish one, its partner is the conjugate
        # (Newton's steps on real coefficients are conjugation-symmetric, to the bit)
        pair = k + 1 < n and x.imag != 0.0 and z[k + 1] == x.conjugate()
        step = 0j
        for _ in range(3):
            value = 1.0 + 0j
            slope = 0j
            for i in range(1, n + 1):
                slope = slope * x + value
                value = value * x + coeffs[i]
            step = _cdiv(value, slope)
            x = x - step
            if abs(step) <= 2.3e-16 * abs(x):  # settled to rounding: another step is noise
                break
        if not (np.isfinite(x.real) and np.isfinite(x.imag)):
            return False
        if abs(step) > _MAX_NEWTON_STEP * max(abs(x), 1e-300):
            settled = False
        z[k] = x
        if pair:
            z[k + 1] = x.conjugate()
            k += 1
        k += 1
    return settled


@numba.njit(cache=True, error_model="numpy")
def _adjugate_b(
    a: FloatArray, b: FloatArray, coeffs: FloatArray, adj_b: FloatArray
) -> None:  # pragma: no cover - compiled
    """Rows ``M_k B`` of ``adj(sI - A) B = sum_k s^(n-1-k) M_k B``: with Faddeev-LeVerrier's
    ``M_0 = I``, ``M_k = A M_(k-1) + c_k I``, so ``M_k B = A (M_(k-1) B) + c_k B``
    (matrix-vector products only)."""
    n = b.shape[0]
    for r in range(n):
        adj_b[0, r] = b[r]
    for k in range(1, n):
        for r in range(n):
            acc = coeffs[k] * b[r]
            for t in range(n):
                acc += a[r, t] * adj_b[k - 1, t]
            adj_b[k, r] = acc


@numba.njit(cache=True, error_model="numpy")
def _separated(z: ComplexArray) -> bool:  # pragma: no cover - compiled
    """No two poles closer than ``_MIN_SEPARATION`` of the largest (simple-pole residues)."""
    n = z.shape[0]
    biggest = 1e-300
    for k in range(n):
        biggest = max(biggest, abs(z[k]))
    for k in range(n):
        for j in range(k + 1, n):
            if abs(z[k] - z[j]) <= _MIN_SEPARATION * biggest:
                return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _residues(
    c: FloatArray, adj_b: FloatArray, coeffs: FloatArray, z: ComplexArray, res: ComplexArray
) -> bool:  # pragma: no cover - compiled
    """``R_ok = C_o adj(p_k I - A) B / chi'(p_k)`` into ``res``; False if not finite."""
    n_out, n = c.shape[0], z.shape[0]
    good = True
    for j in range(n):
        x = z[j]
        if j > 0 and x.imag != 0.0 and x == z[j - 1].conjugate():
            for o in range(n_out):  # real C, adj and chi: conjugate residues
                res[o, j] = res[o, j - 1].conjugate()
            continue
        slope = 0j
        for k in range(n):
            slope = slope * x + (n - k) * coeffs[k]
        inv_slope = _cdiv(1.0 + 0j, slope)
        if not (np.isfinite(inv_slope.real) and np.isfinite(inv_slope.imag)):
            good = False
        for o in range(n_out):
            value = 0j
            for k in range(n):
                numerator_k = 0.0  # coefficient of s^(n-1-k): C_o M_k B
                for t in range(n):
                    numerator_k += c[o, t] * adj_b[k, t]
                value = value * x + numerator_k
            res[o, j] = value * inv_slope
    return good


@numba.njit(cache=True, error_model="numpy")
def _band(
    z: ComplexArray,
    res: ComplexArray,
    d: FloatArray,
    lo: float,
    hi: float,
    out: FloatArray,
    scratch: ComplexArray,
) -> None:  # pragma: no cover - compiled
    """``int_lo^hi |D_o + sum_k R_ok / (jw - p_k)|^2 dw`` into ``out`` (p,); ``scratch``
    (n + 2, n) holds ``alpha``, the logarithms and the cross terms (no allocation here)."""
    n_out, n = res.shape
    alpha, span, cross = scratch[0], scratch[1], scratch[2:]
    for k in range(n):
        alpha[k] = -1j * z[k]
        span[k] = _clog(hi - alpha[k]) - _clog(lo - alpha[k])
    # cross_kl = (L_k - conj L_l) / (alpha_k - conj alpha_l) is Hermitian
    for k in range(n):
        for j in range(k, n):
            cross[k, j] = _cdiv(span[k] - span[j].conjugate(), alpha[k] - alpha[j].conjugate())
    for o in range(n_out):
        quad = 0.0
        lin = 0j
        for k in range(n):
            rk = res[o, k]
            lin += rk * (-1j * span[k])
            quad += (rk * rk.conjugate()).real * cross[k, k].real
            for j in range(k + 1, n):
                quad += 2.0 * (rk * cross[k, j] * res[o, j].conjugate()).real
        out[o] = d[o] * d[o] * (hi - lo) + 2.0 * (d[o] * lin).real + quad


@numba.njit(cache=True, error_model="numpy")
def _kernel(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    w1: FloatArray,
    w2: FloatArray,
    out: FloatArray,
    poles: ComplexArray,
    ok: npt.NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    batch, n = a.shape[0], a.shape[1]
    coeffs = np.empty(n + 1)
    adj_b = np.empty((n, n))
    z = np.empty(n, dtype=np.complex128)
    res = np.empty((c.shape[1], n), dtype=np.complex128)
    scratch = np.empty((n + 2, n), dtype=np.complex128)
    for i in range(batch):
        _characteristic(a[i], coeffs)
        _adjugate_b(a[i], b[i], coeffs, adj_b)
        good = _roots(coeffs, n, z) and _separated(z)
        poles[i] = z
        good = good and _residues(c[i], adj_b, coeffs, z, res)
        ok[i] = good
        if good:
            for band in range(w1.shape[0]):
                _band(z, res, d[i], w1[band], w2[band], out[i, band], scratch)


def small_band_integrals(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    omega_low: FloatArray,
    omega_high: FloatArray,
) -> tuple[FloatArray, ComplexArray, npt.NDArray[np.bool_]]:
    """Band integrals ``(B, nb, p)`` of ``|C (jwI - A)^-1 B + D|^2``, the poles ``(B, n)``
    and ``ok`` ``(B,)`` for real ``a`` (B, n, n) with n = 2 or 4, ``b`` (B, n), ``c`` (B, p, n),
    ``d`` (B, p) and band edges [rad/s] ``omega_low``, ``omega_high`` (nb,).

    Integrals of designs with ``ok`` False are not computed (see the module docstring).
    """
    a = np.ascontiguousarray(a, dtype=float)
    n = a.shape[1]
    if n not in (2, 4):
        raise ValueError(f"state size {n} is not handled in closed form (only 2 and 4)")
    batch, n_out = a.shape[0], c.shape[1]
    w1 = np.ascontiguousarray(np.atleast_1d(omega_low), dtype=float)
    w2 = np.ascontiguousarray(np.atleast_1d(omega_high), dtype=float)
    out = np.zeros((batch, w1.size, n_out))
    poles = np.zeros((batch, n), dtype=complex)
    ok = np.zeros(batch, dtype=bool)
    _kernel(
        a,
        np.ascontiguousarray(b, dtype=float),
        np.ascontiguousarray(c, dtype=float),
        np.ascontiguousarray(d, dtype=float),
        w1,
        w2,
        out,
        poles,
        ok,
    )
    return out, poles, ok


@numba.njit(cache=True, error_model="numpy")
def _lumped_realisation(
    mass: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
    input_damping: FloatArray,
    translation: FloatArray,
    rows: FloatArray,
    rate_direct: FloatArray,
    out: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> None:  # pragma: no cover - compiled
    """:func:`guideway.models.linear_system.velocity_state_space` for lumped (diagonal)
    masses, design by design: ``A = [[0, I], [-K/m, -C/m]]``, ``B = [-T; (C_g 1)/m]``,
    ``C = [Y_q - Y_a K/m, Y_v - Y_a C/m]``, ``D = Y_a (C_g 1)/m + W_v 1``, where ``rows``
    is ``(Y_q, Y_v, Y_a)`` (3, B, p, n) and ``rate_direct`` is ``W_v 1`` (p,)."""
    a, b, c, d = out
    n = mass.shape[1]
    for i in range(mass.shape[0]):
        for r in range(n):
            m = mass[i, r, r]
            cg = 0.0
            for j in range(input_damping.shape[2]):
                cg += input_damping[i, r, j]
            b[i, r], b[i, n + r] = -translation[r], cg / m
            a[i, r, n + r] = 1.0
            for col in range(n):
                a[i, n + r, col] = -(stiffness[i, r, col] / m)
                a[i, n + r, n + col] = -(damping[i, r, col] / m)
        for o in range(rows.shape[2]):
            direct = 0.0
            for r in range(n):
                direct += rows[2, i, o, r] * b[i, n + r]
            d[i, o] = direct + rate_direct[o]
            for col in range(n):
                s_k, s_c = 0.0, 0.0
                for r in range(n):
                    s_k += rows[2, i, o, r] * -a[i, n + r, col]
                    s_c += rows[2, i, o, r] * -a[i, n + r, n + col]
                c[i, o, col] = rows[0, i, o, col] - s_k
                c[i, o, n + col] = rows[1, i, o, col] - s_c


def lumped_velocity_realisation(
    model: LinearModel,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None:
    """``(A, B, C, D)`` of :func:`~guideway.models.linear_system.velocity_state_space`
    (single input: ``B`` (B, 2n), ``D`` (B, p)) in one compiled loop, for a model whose
    masses are lumped (diagonal mass matrices); None otherwise."""
    mass = model.mass
    n = mass.shape[1]
    if np.any(mass[:, ~np.eye(n, dtype=bool)]):
        return None
    batch, p = mass.shape[0], model.y_q.shape[1]
    out = (np.zeros((batch, 2 * n, 2 * n)), np.empty((batch, 2 * n)),
           np.empty((batch, p, 2 * n)), np.empty((batch, p)))  # fmt: skip
    rows = np.ascontiguousarray(np.stack([model.y_q, model.y_v, model.y_a]), dtype=float)
    _lumped_realisation(
        np.ascontiguousarray(mass, dtype=float),
        np.ascontiguousarray(model.damping, dtype=float),
        np.ascontiguousarray(model.stiffness, dtype=float),
        np.ascontiguousarray(model.input_damping, dtype=float),
        np.ascontiguousarray(model.translation, dtype=float),
        rows,
        np.ascontiguousarray(model.w_v.sum(axis=1), dtype=float),
        out,
    )
    return out
