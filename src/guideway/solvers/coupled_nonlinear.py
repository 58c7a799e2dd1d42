"""Nonlinear force terms of the coupled solver: force elements with internal states between a
vehicle and a flexible guideway, stepped implicitly by the coupled solver's generalised-alpha
method with Newton iterations.

The unknowns are those of :mod:`guideway.solvers.coupled`, ``r = [q, eta]`` (vehicle degrees
of freedom, positive up, and the beam modal coordinates, deflection positive down), plus the
internal states ``e`` of the force elements (an EMS magnet's coil current and gap integral,
an EDS levitation's lagged lift). Their equations ::

    M r'' + C r' + K r = F(r, r', e, t),      e' = phi(r, r', e, t)

with a constant linear part ``M, C, K`` (the vehicle's masses, secondary springs and
dampers; the beams' modal mass, damping and stiffness) and the element forces ``F``. Element
``k`` (a :class:`NonlinearForce`) acts on one vehicle degree of freedom ``q_j(k)`` (its
magnet module) and on the guideway at its contact point ``X_k = x_0 + v t + x_k``, where it
sees ``z_g = z_irr(X_k) - sum P_k eta`` and ``z_g' = v z_irr'(X_k) - sum P_k eta' - v sum
P'_k eta`` (``P_k``, ``P'_k``: the beam modes and their slopes at the contact, as in the
linear coupled equations). It returns the force on its vehicle degree of freedom (up, minus
its static value), the force on the guideway (down, the whole force: ``P_k`` spreads it on
the beam modes) and the rates ``phi_k`` of its states.

Step (the averaged-force generalised-alpha of :mod:`guideway.solvers.coupled`, ``g = C v +
K d - F``; the internal states by the same rule, as first-order unknowns with ``e`` in the
place of a velocity and ``e'`` in that of an acceleration)::

    M ((1 - a_m) a+ + a_m a) + (1 - a_f) g+ + a_f g = 0
    (1 - a_m) e'+ + a_m e' - (1 - a_f) phi+ - a_f phi = 0
    d+ = d + h v + h^2 ((1/2 - beta) a + beta a+),  v+ = v + h ((1 - gamma) a + gamma a+)
    e+ = e + h ((1 - gamma) e' + gamma e'+)

solved for ``(a+, e'+)`` by Newton's method (the element Jacobians by central differences
of their inputs, :func:`element_jacobian`; the Newton matrix kept from step to step while
it converges within a few iterations, else rebuilt at every iterate with damped updates;
iterations until the update is below ``1e-10`` of the unknowns' scale). With ``gamma =
1/2 - a_m + a_f`` both are second order; a linear element makes it the linear
generalised-alpha step (the linear limit: equal to
:class:`~guideway.solvers.coupled.CoupledSolver` to rounding); for a linear first-order
state the rule is A-stable (spectral radius <= 1 for ``Re(h lambda) <= 0``, ``rho_inf`` at
infinity), so the EMS coil's stiff 1 kHz current loop is stable at the
coupled time step (tested at 13 times ``1 / (2 pi f_c)``). Kinks of the inputs (beam
ends, profile breakpoints and jumps under a contact point) end a step and the state
restarts from the right limits there, as in the linear stepper
(:func:`~guideway.solvers.coupled_stepper.input_breaks`).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Callable, Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from guideway.errors import SolverError
from guideway.solvers.coupled_record import StateRecord
from guideway.solvers.coupled_stepper import AlphaMethod

__all__ = [
    "ContactOperators",
    "NewtonMatrix",
    "NonlinearForce",
    "NonlinearState",
    "NonlinearSystem",
    "element_jacobian",
    "nonlinear_step",
    "run_nonlinear",
    "start_state",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]

#: Newton: largest number of iterations per step, and the relative size of the last update
MAX_NEWTON_ITERATIONS = 25
NEWTON_TOLERANCE = 1e-10


@runtime_checkable
class NonlinearForce(Protocol):
    """A force element with ``n_states`` internal states between one vehicle degree of
    freedom and the guideway at one contact point.

    :meth:`evaluate` maps ``x = [z_u, v_u, z_g, v_g, e_1..e_n]`` (the vehicle degree of
    freedom's displacement [m, up] and velocity [m/s], the guideway's elevation and its rate
    under the contact, deviations from the static equilibrium, and the internal states) to
    ``[f_vehicle, f_guideway, e_1'..e_n']``: the force on the vehicle degree of freedom [N,
    up, minus its static value], the whole force on the guideway [N, down] and the rates of
    the states. ``state_scales`` are the central-difference steps of the states (their
    natural size times ~1e-5); :meth:`gap_m` is the gap at ``x`` [m] and
    ``touchdown_clearance_m`` the gap at or below which the element touches down.
    """

    @property
    def n_states(self) -> int: ...

    @property
    def state_scales(self) -> FloatArray: ...

    @property
    def touchdown_clearance_m(self) -> float: ...

    def evaluate(self, x: FloatArray) -> FloatArray: ...

    def gap_m(self, x: FloatArray) -> float: ...


def element_jacobian(element: NonlinearForce, x: FloatArray) -> FloatArray:
    """``d evaluate / d x`` ``(2 + n, 4 + n)`` by central differences (steps 1e-7 m, 1e-6
    m/s for the motions, ``state_scales`` for the states)."""
    steps = np.concatenate([[1e-7, 1e-6, 1e-7, 1e-6], element.state_scales])
    jac = np.empty((2 + element.n_states, steps.size))
    for j, h in enumerate(steps):
        dx = np.zeros(steps.size)
        dx[j] = h
        jac[:, j] = (element.evaluate(x + dx) - element.evaluate(x - dx)) / (2.0 * h)
    return jac


class ContactOperators(NamedTuple):
    """At one instant: the beam modes ``P`` and their slopes ``dP`` at every contact point
    ``(beam modes, contacts)`` and the irregularity ``z`` and its rate ``zd = v z'`` there
    ``(contacts,)`` (precamber included)."""

    p: FloatArray
    dp: FloatArray
    z: FloatArray
    zd: FloatArray


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class NonlinearSystem:
    """A coupled system with nonlinear force elements (module docstring).

    ``mass``, ``damping``, ``stiffness`` ``(n, n)``: the linear part over ``r = [q, eta]``
    (the beam modes last, ``n_beam`` of them); ``elements`` and the vehicle degree of
    freedom ``dofs[k]`` each acts on; ``contacts(t)`` the :class:`ContactOperators` at
    ``t`` [s]; ``speed_m_per_s`` the train's speed (the convective term ``v P'``)."""

    mass: FloatArray
    damping: FloatArray
    stiffness: FloatArray
    n_beam: int
    elements: Sequence[NonlinearForce]
    dofs: IntArray
    contacts: Callable[[float], ContactOperators]
    speed_m_per_s: float

    @property
    def n(self) -> int:
        return int(self.mass.shape[0])

    @property
    def n_vehicle(self) -> int:
        return self.n - self.n_beam

    @functools.cached_property
    def state_slices(self) -> list[slice]:
        """Where each element's states are in the state vector ``e``."""
        bounds = np.cumsum([0, *(el.n_states for el in self.elements)])
        return [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]

    @functools.cached_property
    def n_states(self) -> int:
        return int(sum(el.n_states for el in self.elements))

    @functools.cached_property
    def state_sizes(self) -> FloatArray:
        """The states' natural sizes (``1e5 state_scales``) ``(states,)``."""
        if not self.elements:
            return np.zeros(0)
        return 1e5 * np.concatenate([el.state_scales for el in self.elements])

    def element_inputs(
        self, d: FloatArray, v: FloatArray, e: FloatArray, ops: ContactOperators
    ) -> list[FloatArray]:
        """Each element's ``x = [z_u, v_u, z_g, v_g, e_k]``."""
        nv = self.n_vehicle
        eta, eta_d = d[nv:], v[nv:]
        zg = ops.z - ops.p.T @ eta
        vg = ops.zd - ops.p.T @ eta_d - self.speed_m_per_s * (ops.dp.T @ eta)
        return [
            np.concatenate([[d[j], v[j], zg[k], vg[k]], e[sl]])
            for k, (j, sl) in enumerate(zip(self.dofs, self.state_slices, strict=True))
        ]

    def gaps(self, d: FloatArray, v: FloatArray, e: FloatArray, t: float) -> FloatArray:
        """The gap of every element [m] at ``t``."""
        inputs = self.element_inputs(d, v, e, self.contacts(t))
        return np.array([el.gap_m(x) for el, x in zip(self.elements, inputs, strict=True)])


class _Evaluation(NamedTuple):
    """``g = C v + K d - F`` and the state rates ``phi`` at a state, with (optionally) the
    Jacobians of ``F`` and ``phi`` with respect to ``d, v, e``."""

    g: FloatArray
    phi: FloatArray
    jac: tuple[FloatArray, ...] | None


def _evaluate(
    system: NonlinearSystem, d: FloatArray, v: FloatArray, e: FloatArray, ops: ContactOperators,
    with_jacobian: bool,
) -> _Evaluation:  # fmt: skip
    """``g``, ``phi`` and (``with_jacobian``) ``dF/dd, dF/dv, dF/de, dphi/dd, dphi/dv,
    dphi/de`` at ``(d, v, e)`` under ``ops`` (module docstring)."""
    n, nv, ns = system.n, system.n_vehicle, system.n_states
    force, phi = np.zeros(n), np.zeros(ns)
    jac = [np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, ns)),
           np.zeros((ns, n)), np.zeros((ns, n)), np.zeros((ns, ns))]  # fmt: skip
    inputs = system.element_inputs(d, v, e, ops)
    for k, (el, x, sl) in enumerate(zip(system.elements, inputs, system.state_slices,
                                        strict=True)):  # fmt: skip
        j = int(system.dofs[k])
        out = el.evaluate(x)
        force[j] += out[0]
        force[nv:] += ops.p[:, k] * out[1]
        phi[sl] = out[2:]
        if not with_jacobian:
            continue
        # x's sensitivity to d and v (4, n); where the two forces go (n, 2)
        s_d, s_v, to = np.zeros((4, n)), np.zeros((4, n)), np.zeros((n, 2))
        s_d[0, j], s_v[1, j] = 1.0, 1.0
        s_d[2, nv:], s_v[3, nv:] = -ops.p[:, k], -ops.p[:, k]
        s_d[3, nv:] = -system.speed_m_per_s * ops.dp[:, k]
        to[j, 0], to[nv:, 1] = 1.0, ops.p[:, k]
        jl = element_jacobian(el, x)
        jac[0] += to @ jl[:2, :4] @ s_d
        jac[1] += to @ jl[:2, :4] @ s_v
        jac[2][:, sl] = to @ jl[:2, 4:]
        jac[3][sl] = jl[2:, :4] @ s_d
        jac[4][sl] = jl[2:, :4] @ s_v
        jac[5][sl, sl] = jl[2:, 4:]
    g = system.damping @ v + system.stiffness @ d - force
    return _Evaluation(g, phi, tuple(jac) if with_jacobian else None)


class NonlinearState(NamedTuple):
    """State after a step: displacements ``d``, velocities ``v``, algorithmic accelerations
    ``a`` and the residual ``g`` ``(n,)``; internal states ``e``, their algorithmic rates
    ``ed`` and the element rates ``phi`` ``(states,)``."""

    d: FloatArray
    v: FloatArray
    a: FloatArray
    g: FloatArray
    e: FloatArray
    ed: FloatArray
    phi: FloatArray


def start_state(
    system: NonlinearSystem, d: FloatArray, v: FloatArray, e: FloatArray, t: float
) -> NonlinearState:
    """The state at ``(d, v, e)`` at ``t`` with consistent rates: ``M a = -g``, ``e' = phi``
    (also the restart from the right limits after a kink)."""
    ev = _evaluate(system, d, v, e, system.contacts(t), with_jacobian=False)
    a = np.asarray(np.linalg.solve(system.mass, -ev.g), dtype=np.float64)
    return NonlinearState(d, v, a, ev.g, e, ev.phi.copy(), ev.phi)


def _newton_matrix(
    system: NonlinearSystem, jac: tuple[FloatArray, ...], h: float, method: AlphaMethod
) -> FloatArray:
    """The Jacobian of the step's residuals with respect to ``(a+, e'+)``."""
    alpha_m, alpha_f, gamma, beta = method
    f_d, f_v, f_e, p_d, p_v, p_e = jac
    ns = system.n_states
    k_t, c_t = system.stiffness - f_d, system.damping - f_v
    top = np.hstack([
        (1.0 - alpha_m) * system.mass + (1.0 - alpha_f) * (gamma * h * c_t + beta * h * h * k_t),
        -(1.0 - alpha_f) * gamma * h * f_e,
    ])  # fmt: skip
    bottom = np.hstack([
        -(1.0 - alpha_f) * (beta * h * h * p_d + gamma * h * p_v),
        (1.0 - alpha_m) * np.eye(ns) - (1.0 - alpha_f) * gamma * h * p_e,
    ])  # fmt: skip
    return np.vstack([top, bottom])


class NewtonMatrix:
    """The Newton matrix of the last step, reused while the iterations converge fast (a
    simplified Newton method: the element Jacobians change slowly from step to step); it
    is rebuilt at the next step's state when an iteration needs more than
    ``REUSE_ITERATIONS`` iterations or the step changes. ``last`` is the solution ``(a+,
    e'+)`` of the last step: the next one starts from its linear extrapolation."""

    REUSE_ITERATIONS = 4

    def __init__(self) -> None:
        self.matrix: FloatArray | None = None
        self.h = 0.0
        self.last: FloatArray | None = None


def nonlinear_step(
    system: NonlinearSystem, state: NonlinearState, t_end: float, h: float, method: AlphaMethod,
    t_operators: float | None = None, newton: NewtonMatrix | None = None,
) -> NonlinearState:  # fmt: skip
    """One step ``h`` from ``state`` to ``t_end`` (module docstring); the operators are
    those at ``t_operators`` (default ``t_end``; a kink's left limit when it ends there);
    ``newton`` keeps the Newton matrix between steps (default: rebuilt every step).
    Raises :class:`~guideway.errors.SolverError` when Newton's iterations do not
    converge."""
    newton = NewtonMatrix() if newton is None else newton
    if newton.matrix is not None and abs(newton.h - h) > 1e-12 * h:
        newton.matrix = None
    ops = system.contacts(t_end if t_operators is None else t_operators)
    # the last Newton matrix for a few iterations, then Newton's method proper (the matrix
    # rebuilt at every iterate: the voltage limit makes the force law piecewise smooth)
    if newton.matrix is not None:
        out = _iterate(system, state, ops, h, method, newton, NewtonMatrix.REUSE_ITERATIONS)
        if out is not None:
            return out
    out = _iterate(system, state, ops, h, method, newton, MAX_NEWTON_ITERATIONS, full=True)
    if out is not None:
        return out
    raise SolverError(
        f"the nonlinear coupled step to t = {t_end:.6g} s did not converge in "
        f"{MAX_NEWTON_ITERATIONS} Newton iterations: reduce time_step_s"
    )


def _iterate(
    system: NonlinearSystem, state: NonlinearState, ops: ContactOperators, h: float,
    method: AlphaMethod, newton: NewtonMatrix, iterations: int, full: bool = False,
) -> NonlinearState | None:  # fmt: skip
    """Newton's iterations of one step for ``x = (a+, e'+)``; None if not converged.
    ``full``: the matrix rebuilt at every iterate and the update damped (halved until the
    residual, row-scaled, decreases: a kink of the voltage limit can make undamped iterates
    cycle between its sides); else the kept matrix and full updates."""
    alpha_m, alpha_f, gamma, beta = method
    n = system.n
    d, v, a, g, e, ed, phi = state
    pd, pv = d + h * v + (0.5 - beta) * h * h * a, v + (1.0 - gamma) * h * a
    pe = e + (1.0 - gamma) * h * ed

    def residual(x: FloatArray, jacobian: bool) -> tuple[FloatArray, _Evaluation, FloatArray]:
        d1, v1 = pd + beta * h * h * x[:n], pv + gamma * h * x[:n]
        e1 = pe + gamma * h * x[n:]
        ev = _evaluate(system, d1, v1, e1, ops, with_jacobian=jacobian)
        res = np.concatenate([
            system.mass @ ((1.0 - alpha_m) * x[:n] + alpha_m * a) + (1.0 - alpha_f) * ev.g
            + alpha_f * g,
            (1.0 - alpha_m) * x[n:] + alpha_m * ed - (1.0 - alpha_f) * ev.phi - alpha_f * phi,
        ])  # fmt: skip
        return res, ev, np.concatenate([d1, v1, e1])

    x = np.concatenate([a, ed])
    if newton.last is not None and newton.matrix is not None and not full:
        x = 2.0 * x - newton.last  # linear extrapolation of the last two steps' solutions
    res, ev, _ = residual(x, full or newton.matrix is None)
    size_before = np.inf
    for _ in range(iterations):
        if ev.jac is not None:
            newton.matrix, newton.h = _newton_matrix(system, ev.jac, h, method), h
        assert newton.matrix is not None
        dx = np.linalg.solve(newton.matrix, -res)
        # the update's size in tolerances; with the rate q of the last two, what remains
        # after it is about q / (1 - q) of it [Hairer & Wanner 1996, IV.8]
        size = float(np.max(np.abs(dx) / (NEWTON_TOLERANCE * (np.abs(x) + _scale(system, x)))))
        q = size / size_before
        converged = size <= 1.0 or (0.0 < q < 0.5 and size * q / (1.0 - q) <= 1.0)
        size_before = size
        rows = np.max(np.abs(newton.matrix), axis=1)  # the residuals' scale, row by row
        merit, lam = np.linalg.norm(res / rows), 1.0
        while True:
            res_t, ev_t, dve = residual(x + lam * dx, full and not converged)
            if not full or converged or lam < 1e-3:
                break
            if np.linalg.norm(res_t / rows) < (1 - 1e-4 * lam) * merit:
                break
            lam *= 0.5
        x, res, ev = x + lam * dx, res_t, ev_t
        if converged:
            newton.last = np.concatenate([a, ed])
            return NonlinearState(dve[:n], dve[n : 2 * n], x[:n], ev.g, dve[2 * n :], x[n:],
                                  ev.phi)  # fmt: skip
    return None


def _scale(system: NonlinearSystem, x: FloatArray) -> FloatArray:
    """The unknowns' scale for the convergence test: the largest mechanical acceleration
    (at least 1e-3 m/s^2) and, for each state rate, the state's natural size per second
    (``state_scales`` are 1e-5 of it)."""
    n = system.n
    out = np.empty(x.size)
    out[:n] = max(float(np.max(np.abs(x[:n]), initial=0.0)), 1e-3)
    out[n:] = system.state_sizes
    return out


def run_nonlinear(
    system: NonlinearSystem, d0: FloatArray, v0: FloatArray, e0: FloatArray, *,
    duration_s: float, time_step_s: float, breaks_s: FloatArray, keep_every: int = 1,
    spectral_radius: float = 0.8,
) -> StateRecord:  # fmt: skip
    """Step from rest-consistent ``(d0, v0, e0)`` at ``t = 0`` to ``duration_s`` with steps
    ``time_step_s`` (the last one shortened), ending steps on the kinks ``breaks_s`` [s]
    (left limits there, then a restart from the right limits); every ``keep_every``-th
    step's sample (and the last, and a touchdown's) is kept in the returned
    :class:`~guideway.solvers.coupled_record.StateRecord`, which stops the run at the
    first touchdown."""
    method = AlphaMethod.from_spectral_radius(spectral_radius)
    dt = time_step_s
    n_steps = max(1, int(np.ceil(duration_s / dt - 1e-9)))
    record = StateRecord(np.array([el.touchdown_clearance_m for el in system.elements]))
    state = start_state(system, d0, v0, e0, 0.0)
    if not record.add(0.0, d0, v0, e0, system.gaps(d0, v0, e0, 0.0), keep=True):
        return record
    eps, newton = 1e-9 * dt, NewtonMatrix()
    breaks = np.sort(np.asarray(breaks_s, dtype=float))
    t = 0.0
    for i in range(1, n_steps + 1):
        t_i = duration_s if i == n_steps else min(i * dt, duration_s)
        keep = i % keep_every == 0 or i == n_steps
        inner = breaks[(breaks > t + 1e-6 * dt) & (breaks < t_i + 1e-6 * dt)]
        for t_b in inner:  # step to the kink (left limits), restart from the right ones
            on_sample = abs(t_b - t_i) <= 1e-6 * dt
            t_b = t_i if on_sample else float(t_b)
            state = nonlinear_step(system, state, t_b, t_b - t, method, t_b - eps, newton)
            t = t_b
            gaps = system.gaps(state.d, state.v, state.e, t_b - eps)
            if not record.add(t_b, state.d, state.v, state.e, gaps, False, t_b - eps):
                return record
            state = start_state(system, state.d, state.v, state.e, t_b + eps)
            gaps = system.gaps(state.d, state.v, state.e, t_b + eps)
            if not record.add(t_b, state.d, state.v, state.e, gaps, keep and on_sample, t_b + eps):
                return record
        if t >= t_i:
            continue  # this step ended on a kink
        state = nonlinear_step(system, state, t_i, t_i - t, method, newton=newton)
        t = t_i
        if not record.add(t_i, state.d, state.v, state.e,
                          system.gaps(state.d, state.v, state.e, t_i), keep):  # fmt: skip
            return record
    return record
