"""Exact periodic steady state on piecewise-polynomial span-periodic profiles.

Steps, pier ramps, the parabolic camber and their superpositions are piecewise polynomials
(:class:`~guideway.models.span_profiles.PiecewisePolynomial`). Passed at speed ``v`` by
suspensions at train positions ``X_i``, every input ``u_i(t) = z(v t + X_i)`` (a pad of
length ``L``: the box average of ``z`` over the pad, a piecewise polynomial of one degree
more with breaks ``L/2`` either side of each break of ``z``) is a polynomial on each of the
``n`` pieces ``[tau_k, tau_k + h_k)`` between the times any input meets a break,
``u(tau_k + s) = alpha_k c(s)``, ``c(s) = (1, s, .., s^d)``.

In the momentum states of :func:`~guideway.models.linear_system.momentum_state_space`
(``x' = A x + B u``, ``y = C x + D u + E u'_reg``; ``x`` is continuous across a step of
``u``) each piece has the polynomial particular solution ``x_p = P_k c(s)``
(``A P_k + B alpha_k = P_k N``, ``N`` the derivative of ``c``: back substitution), so ::

    x(tau_k + s) = e^{A s} r_k + P_k c(s),   r_k = x_k - P_k c(0)
    y(tau_k + s) = C e^{A s} r_k + L_k c(s),  L_k = C P_k + D alpha_k + E alpha_k N

and ``x_{k+1} = e^{A h_k} r_k + P_k c(h_k)``. Over the period ``T`` the state map is
``x_T = Phi_T x_0 + f``; the periodic state is ``x_0 = (I - Phi_T)^-1 f`` (the vehicle's
stability makes ``I - Phi_T`` invertible). The mean square over the period is then exact,
``(1/T) sum_k int_0^{h_k} y y^T ds``, from three integrals of the matrix exponential
(Van Loan's integrals, each in closed form):

* ``W = sum_k int e^{As} r_k r_k^T e^{A^T s} ds`` solves the Lyapunov equation
  ``A W + W A^T = sum_k (e^{A h_k} r_k)(e^{A h_k} r_k)^T - r_k r_k^T`` (one solve per design
  for all pieces; unlike Van Loan's block exponential ``[[A, Q], [0, -A^T]]`` this does not
  grow like ``e^{|Re lambda| h}`` on pieces much longer than the fastest time constant);
* ``V_k = int e^{As} r_k c(s)^T ds`` by parts: ``v_0 = A^-1 (e^{Ah} - I) r``,
  ``v_j = A^-1 (h^j e^{Ah} r - j v_{j-1})``;
* ``int c c^T ds = [h^{i+j+1} / (i+j+1)]``.

The Dirac part of ``u'`` at a step is excluded from ``y`` (the study's convention,
docs/models.md §4.2): ``E u'_reg`` uses the polynomial derivative on each piece, while the
dynamics keep the step (``x`` continuous, ``q'`` jumps by ``M^-1 C_g Delta u``) -- the same
split as the harmonic sum of :mod:`guideway.solvers.periodic`, its independent check.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import scipy.linalg

from guideway.errors import SolverError
from guideway.models.equations import LinearModel
from guideway.models.span_profiles import PiecewisePolynomial, polynomial_pieces

__all__ = ["exact_applies", "exact_mean_squares", "input_pieces", "momentum_matrices"]

FloatArray = npt.NDArray[np.float64]


def exact_applies(model: LinearModel, profile: object) -> str | None:
    """Why the exact method does not apply to ``profile`` for ``model``, or None if it does."""
    if polynomial_pieces(profile) is None:
        return "needs a piecewise-polynomial profile (steps, ramps, parabolic camber)"
    return None


def momentum_matrices(model: LinearModel) -> tuple[FloatArray, ...]:
    """``(A, B, C, D, E)`` of :func:`~guideway.models.linear_system.momentum_state_space`
    for every design at once (B leading)."""
    m, c, k = model.mass, model.damping, model.stiffness
    kg, cg = model.input_stiffness, model.input_damping
    b, n = model.batch_size, model.n_dof
    minv = np.linalg.inv(m)
    a = np.zeros((b, 2 * n, 2 * n))
    a[:, :n, n:] = minv
    a[:, n:, :n] = -k
    a[:, n:, n:] = -c @ minv
    qd_u = minv @ cg
    b_in = np.concatenate([qd_u, kg - c @ qd_u], axis=1)
    qd_x = np.concatenate([np.zeros((b, n, n)), minv], axis=2)
    qdd_x = minv @ (-c @ qd_x - np.concatenate([k, np.zeros((b, n, n))], axis=2))
    qdd_u = minv @ (-c @ qd_u + kg)
    yq, yv, ya = model.y_q, model.y_v, model.y_a
    c_out = np.concatenate([yq, np.zeros_like(yq)], axis=2) + yv @ qd_x + ya @ qdd_x
    d_out = yv @ qd_u + ya @ qdd_u + model.w_u[None]
    e_out = ya @ qd_u + model.w_v[None]
    return a, b_in, c_out, d_out, e_out


def input_pieces(
    pieces: PiecewisePolynomial,
    speed: float,
    positions_m: FloatArray,
    pad_lengths_m: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Piece starts ``tau`` (n + 1, from 0 to ``T``) [s] and input polynomials ``alpha``
    (n, m, d + 1): ``u_i(tau_k + s) = sum_r alpha[k, i, r] s^r``; a suspension with a pad
    sees the pad average (:meth:`PiecewisePolynomial.box_average`, the frequency domain's
    ``sinc`` filter)."""
    pads = np.zeros(positions_m.shape) if pad_lengths_m is None else pad_lengths_m
    seen = {float(p): pieces if p == 0.0 else pieces.box_average(float(p)) for p in set(pads)}
    each = [seen[float(p)] for p in pads]
    period_m = pieces.period_m
    period = period_m / speed
    starts = [
        np.mod(e.breaks_m[:-1] - x, period_m) / speed
        for e, x in zip(each, positions_m, strict=True)
    ]
    tau = np.unique(np.concatenate([[0.0, period], *starts]))
    tau = tau[np.append(np.diff(tau) > 1e-10 * period, True)]  # coincident breaks: one
    tau[-1] = period
    degree = max(e.degree for e in each)
    alpha = np.zeros((tau.size - 1, positions_m.size, degree + 1))
    for i, (e, x) in enumerate(zip(each, positions_m, strict=True)):
        alpha[:, i, : e.degree + 1] = e.taylor(speed * tau[:-1] + x)
    return tau, alpha * speed ** np.arange(degree + 1)  # d/dx -> d/dt


def exact_mean_squares(
    model: LinearModel, pieces: PiecewisePolynomial, speed: float, *, exclude_impulse: bool = True
) -> FloatArray:
    """Mean square over one period (B, p) of every output, exactly (module docstring)."""
    a, b_in, c_out, d_out, e_out = _balanced(*momentum_matrices(model))
    tau, alpha = input_pieces(pieces, speed, model.input_positions_m, model.pad_lengths_m)
    if not exclude_impulse:
        _refuse_impulses(e_out, alpha, np.diff(tau), model)
    h = np.diff(tau)  # (n,)
    deg = alpha.shape[2] - 1
    forcing = np.einsum("bxm,kmr->bkxr", b_in, alpha)  # B alpha_k: (B, n, states, d + 1)
    part = _particular(a, forcing)  # P_k
    phi = np.stack([scipy.linalg.expm(a * hk) for hk in h], axis=1)  # (B, n, s, s)
    c_end = h[:, None] ** np.arange(deg + 1)  # c(h_k): (n, d + 1)
    x_end_part = np.einsum("bksr,kr->bks", part, c_end)  # P_k c(h_k)
    p0 = part[..., 0]  # P_k c(0)
    # x_{k+1} = Phi_k x_k + g_k,  g_k = P_k c(h_k) - Phi_k P_k c(0)
    g = x_end_part - np.einsum("bkst,bkt->bks", phi, p0)
    x = _periodic_states(phi, g)  # (B, n, s): state at each piece start
    r = x - p0
    rr_end = np.einsum("bkst,bkt->bks", phi, r)
    total = _homogeneous(a, c_out, rr_end, r)
    rate = alpha[..., 1:] * np.arange(1, deg + 1)  # u' coefficients, without the Dirac
    rate = np.concatenate([rate, np.zeros_like(alpha[..., :1])], axis=2)
    lk = (
        np.einsum("bps,bksr->bkpr", c_out, part)
        + np.einsum("bpm,kmr->bkpr", d_out, alpha)
        + np.einsum("bpm,kmr->bkpr", e_out, rate)
    )
    vk = _cross_integrals(a, rr_end, r, h, deg)  # (B, n, s, d + 1)
    total += 2.0 * np.einsum("bps,bksr,bkpr->bp", c_out, vk, lk)
    powers = np.arange(deg + 1)
    hilbert = h[:, None, None] ** (powers[:, None] + powers + 1) / (powers[:, None] + powers + 1)
    total += np.einsum("bkpr,krq,bkpq->bp", lk, hilbert, lk)
    return np.asarray(total / tau[-1], dtype=float)


def _balanced(
    a: FloatArray, b_in: FloatArray, c_out: FloatArray, d_out: FloatArray, e_out: FloatArray
) -> tuple[FloatArray, ...]:
    """The same system in diagonally scaled states ``x = S x~`` (``S^-1 A S`` balanced): the
    momenta are ~mass times the displacements, and the Lyapunov and linear solves need
    comparable scales."""
    scale = np.stack(
        [scipy.linalg.matrix_balance(ai, permute=False, separate=True)[1][0] for ai in a]
    )
    a_s = a * scale[:, None, :] / scale[:, :, None]
    return a_s, b_in / scale[:, :, None], c_out * scale[:, None, :], d_out, e_out


def _particular(a: FloatArray, forcing: FloatArray) -> FloatArray:
    """``P`` with ``A P + F = P N`` (``N c = c'``), column by column from the top power."""
    deg = forcing.shape[-1] - 1
    part = np.zeros_like(forcing)
    a_b = a[:, None]  # broadcast over pieces
    nxt: npt.NDArray[np.floating] = np.zeros_like(forcing[..., 0])
    for j in range(deg, -1, -1):
        # A P_j = (j + 1) P_{j+1} - F_j
        nxt = np.linalg.solve(a_b, ((j + 1) * nxt - forcing[..., j])[..., None])[..., 0]
        part[..., j] = nxt
    return part


def _periodic_states(phi: FloatArray, g: FloatArray) -> FloatArray:
    """States at every piece start of the periodic solution of ``x_{k+1} = Phi_k x_k + g_k``."""
    nb, n, s = g.shape
    phi_t = np.broadcast_to(np.eye(s), (nb, s, s)).copy()
    f = np.zeros((nb, s))
    for k in range(n):
        phi_t = phi[:, k] @ phi_t
        f = np.einsum("bst,bt->bs", phi[:, k], f) + g[:, k]
    x = np.empty_like(g)
    x[:, 0] = np.linalg.solve(np.eye(s) - phi_t, f[..., None])[..., 0]
    for k in range(n - 1):
        x[:, k + 1] = np.einsum("bst,bt->bs", phi[:, k], x[:, k]) + g[:, k]
    return x


def _homogeneous(a: FloatArray, c_out: FloatArray, r_end: FloatArray, r: FloatArray) -> FloatArray:
    """``diag(C W C^T)`` with ``A W + W A^T = sum_k r_end r_end^T - r r^T`` (B, p)."""
    q = np.einsum("bks,bkt->bst", r_end, r_end) - np.einsum("bks,bkt->bst", r, r)
    w = np.stack([scipy.linalg.solve_continuous_lyapunov(a[i], q[i]) for i in range(a.shape[0])])
    return np.asarray(np.einsum("bps,bst,bpt->bp", c_out, w, c_out), dtype=float)


def _cross_integrals(
    a: FloatArray, r_end: FloatArray, r: FloatArray, h: FloatArray, deg: int
) -> FloatArray:
    """``int_0^h e^{As} r s^j ds`` for ``j = 0..d`` (B, n, s, d + 1), by parts."""
    out = np.zeros((*r.shape, deg + 1))
    a_b = a[:, None]
    prev: npt.NDArray[np.floating] = np.zeros_like(r)
    for j in range(deg + 1):
        rhs = h[None, :, None] ** j * r_end - (r if j == 0 else j * prev)
        prev = np.linalg.solve(a_b, rhs[..., None])[..., 0]
        out[..., j] = prev
    return out


def _refuse_impulses(
    e_out: FloatArray, alpha: FloatArray, h: FloatArray, model: LinearModel
) -> None:
    """With the Dirac part kept, an output that sees a step through ``E`` has no RMS."""
    ends = np.einsum("kmr,kr->km", alpha, h[:, None] ** np.arange(alpha.shape[2]))
    jumps = alpha[:, :, 0] - np.roll(ends, 1, axis=0)  # at each piece start
    size = np.max(np.abs(alpha[:, :, 0])) + 1e-300
    jumps = np.where(np.abs(jumps) > 1e-12 * size, jumps, 0.0)
    scale = np.max(np.abs(e_out)) * np.max(np.abs(jumps)) + 1e-300
    dirac = np.abs(np.einsum("bpm,km->bpk", e_out, jumps)) > 1e-12 * scale
    if np.any(dirac):
        hits = dirac.any(axis=(0, 2))
        names = sorted(
            {
                f"{o.quantity} at {o.location}"
                for o, hit in zip(model.outputs, hits, strict=True)
                if hit
            }
        )
        raise SolverError(
            "with exclude_impulse=False the Dirac part at a step makes the RMS of "
            f"{', '.join(names)} infinite; keep exclude_impulse=True (the study's convention)"
        )
