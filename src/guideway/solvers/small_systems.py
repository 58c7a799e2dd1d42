"""Poles and residues of batches of small state-space models without an eigen-solver.

For ``H(s) = C (sI - A)^-1 B`` with ``A`` of size 2 or 4 (the one-dimensional vehicle of
Model I, and of Models II-IV), this computes in a few vectorised array operations what
``numpy.linalg.eig`` and an inverse would give for every design of a batch:

1. the characteristic polynomial ``chi(s) = det(sI - A) = s^n + c_1 s^(n-1) + ... + c_n``
   and the adjugate ``adj(sI - A) = sum_k s^(n-1-k) M_k`` by the Faddeev-LeVerrier
   recursion ``M_0 = I``, ``c_k = -tr(A M_(k-1))/k``, ``M_k = A M_(k-1) + c_k I``;
2. its roots in closed form (quadratic formula; Ferrari's method through the resolvent
   cubic for the quartic), each polished by three Newton steps on ``chi``;
3. the residues ``R_k = C adj(p_k I - A) B / chi'(p_k)`` at the (simple) poles.

A design is reported as not handled (``ok`` False) when its roots are not finite, the
last Newton step does not settle, or two poles are too close for simple-pole residues;
callers then use the eigen-decomposition.

Accuracy: going through the characteristic polynomial is less well conditioned than an
eigen-solver when the poles spread over decades. Over a survey of 20,000 one-dimensional
designs far beyond the study's range (damping ratios up to 1.5, ``f_u`` up to 15 Hz) the band
mean squares agree with the eigen-decomposition's to 5e-10 relative (2e-11 for 99.9 % of
them), and the benchmark designs agree with adaptive quadrature to 4e-12; the study needs
1e-6 (``tests/solvers/test_small_systems.py``). It is an accelerator for the exact band
integral of :mod:`guideway.solvers.random`: about 3x less time than ``numpy.linalg.eig``
plus the inverse of the eigenvectors for a batch of 10^4 designs.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["SIZES", "characteristic_polynomial", "poles_and_residues", "polynomial_roots"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

#: state sizes handled in closed form
SIZES = (2, 4)
#: relative pole separation below which simple-pole residues are not trusted
_MIN_SEPARATION = 1e-6
#: relative size of the last Newton step above which a root is not trusted
_MAX_NEWTON_STEP = 1e-10


def characteristic_polynomial(a: FloatArray) -> tuple[FloatArray, list[FloatArray]]:
    """Coefficients ``(B, n+1)`` of ``det(sI - A)`` (``c_0 = 1`` first) and the adjugate
    terms ``M_0 .. M_(n-1)`` (each ``(B, n, n)``), by Faddeev-LeVerrier."""
    batch, n, _ = a.shape
    coeffs = np.ones((batch, n + 1))
    m = np.zeros((batch, n, n))
    m[:, range(n), range(n)] = 1.0
    terms = [m]
    for k in range(1, n + 1):
        am = a @ m
        coeffs[:, k] = -np.einsum("bii->b", am) / k
        if k < n:
            m = am
            m[:, range(n), range(n)] += coeffs[:, k : k + 1]
            terms.append(m)
    return coeffs, terms


def _quadratic_roots(c: FloatArray) -> ComplexArray:
    b, d = c[:, 1].astype(complex), c[:, 2].astype(complex)
    disc = np.sqrt(b * b - 4.0 * d)
    # the larger root without cancellation, the other from the product of the roots
    big = np.where(np.real(np.conj(b) * disc) >= 0, -(b + disc) / 2.0, -(b - disc) / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = d / big
    return np.stack([big, small], axis=1)


def _quartic_roots(c: FloatArray) -> ComplexArray:
    """Ferrari: ``s = y - b/4`` gives ``y^4 + p y^2 + q y + r``; with a root ``m`` of the
    resolvent cubic ``8 m^3 + 8 p m^2 + (2 p^2 - 8 r) m - q^2 = 0`` it factors into
    ``y^2 -+ sqrt(2m) y + p/2 + m +- q / (2 sqrt(2m))``."""
    b, c2, d, e = (c[:, i].astype(complex) for i in range(1, 5))
    p = c2 - 3.0 * b**2 / 8.0
    q = d - b * c2 / 2.0 + b**3 / 8.0
    r = e - b * d / 4.0 + b**2 * c2 / 16.0 - 3.0 * b**4 / 256.0
    # resolvent cubic m^3 + p m^2 + (p^2/4 - r) m - q^2/8, by Cardano (m = t - p/3)
    a1 = p**2 / 4.0 - r
    a0 = -(q**2) / 8.0
    pp = a1 - p**2 / 3.0
    qq = 2.0 * p**3 / 27.0 - p * a1 / 3.0 + a0
    root = np.sqrt((qq / 2.0) ** 2 + (pp / 3.0) ** 3)
    u_plus, u_minus = -qq / 2.0 + root, -qq / 2.0 - root
    u = np.where(np.abs(u_plus) >= np.abs(u_minus), u_plus, u_minus) ** (1.0 / 3.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        m = u - pp / (3.0 * u) - p / 3.0
        s2m = np.sqrt(2.0 * m)
        shift = q / (2.0 * s2m)
    roots = []
    for sign in (1.0, -1.0):
        lin = -sign * s2m
        const = p / 2.0 + m + sign * shift
        disc = np.sqrt(lin * lin - 4.0 * const)
        roots += [(-lin + disc) / 2.0, (-lin - disc) / 2.0]
    return np.asarray(np.stack(roots, axis=1) - (b / 4.0)[:, None], dtype=complex)


def polynomial_roots(c: FloatArray) -> tuple[ComplexArray, npt.NDArray[np.bool_]]:
    """Roots ``(B, n)`` of monic polynomials ``c`` ``(B, n+1)`` of degree 2 or 4, polished by
    Newton's method, and whether each design's roots are trustworthy."""
    degree = c.shape[1] - 1
    if degree == 2:
        z = _quadratic_roots(c)
    elif degree == 4:
        z = _quartic_roots(c)
    else:
        raise ValueError(f"degree {degree} is not handled in closed form (only {SIZES})")
    ok = np.all(np.isfinite(z), axis=1)
    z = np.where(ok[:, None], z, 0.0).astype(complex)
    # Newton steps: the closed form can lose digits on the smaller roots when the modes lie
    # far apart (3e-5 relative is seen); three steps take that below 1e-15 and the size of the
    # last one bounds what is left
    for _ in range(3):
        value, slope = np.ones_like(z), np.zeros_like(z)
        for k in range(1, degree + 1):
            slope = slope * z + value
            value = value * z + c[:, k][:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = value / slope
        z = z - step
    scale = np.maximum(np.abs(z), 1e-300)
    ok &= np.all(np.isfinite(z), axis=1) & np.all(np.abs(step) <= _MAX_NEWTON_STEP * scale, axis=1)
    return z, ok


def poles_and_residues(
    a: FloatArray, b: FloatArray, c: FloatArray
) -> tuple[ComplexArray, ComplexArray, npt.NDArray[np.bool_]]:
    """Poles ``(B, n)``, residues ``(B, p, n)`` of ``C (sI - A)^-1 B`` and ``ok`` ``(B,)``.

    ``a`` is ``(B, n, n)`` with ``n`` in :data:`SIZES`, ``b`` ``(B, n)``, ``c`` ``(B, p, n)``.
    Designs with ``ok`` False (see the module docstring) must be solved another way.
    """
    n = a.shape[1]
    coeffs, terms = characteristic_polynomial(a)
    poles, ok = polynomial_roots(coeffs)
    # separation of the closest pair of poles, relative to the largest
    gaps = np.where(np.eye(n, dtype=bool), np.inf, np.abs(poles[:, :, None] - poles[:, None, :]))
    scale = np.maximum(np.abs(poles).max(axis=1), 1e-300)
    ok &= gaps.min(axis=(1, 2)) > _MIN_SEPARATION * scale
    adj_b = np.stack([(m @ b[..., None])[..., 0] for m in terms], axis=-1)  # (B, n, n)
    numerator_coeffs = (c @ adj_b).astype(complex)  # (B, p, n): of s^(n-1-k)
    powers = np.empty((*poles.shape, n), dtype=complex)  # (B, poles, k): p^(n-1-k)
    powers[..., n - 1] = 1.0
    for k in range(n - 2, -1, -1):
        powers[..., k] = powers[..., k + 1] * poles
    numerator = numerator_coeffs @ np.swapaxes(powers, 1, 2)  # (B, p, poles)
    slope_coeffs = (n - np.arange(n)) * coeffs[:, :n]  # chi'(s) = sum_k (n-k) c_k s^(n-1-k)
    slope = (powers * slope_coeffs[:, None, :]).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        residues = numerator / slope[:, None, :]
    ok &= np.all(np.isfinite(residues), axis=(1, 2))
    return poles, residues, ok
