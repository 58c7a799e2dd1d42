"""The linear-system core: first-order (state-space) realisations of an assembled car.

A :class:`StateSpace` is a frozen batch of ``B`` linear time-invariant systems ::

    x' = A x + B u,        y = C x + D u + E u'_reg                          (1)

with labelled states, inputs and outputs (``E`` is zero except for the impulse-free
realisation of the time-domain solver, below). It gives the poles (the eigenvalues of
``A``), the stability check every solver applies, the frequency response
``H(s) = C (sI - A)^-1 B + D + s E`` and the series connection with a filter (a frequency
weighting after an output). Every array has a leading ``design`` axis.

Three realisations of the second-order model ``M q'' + C q' + K q = K_g u + C_g u'``
(:mod:`guideway.models.equations`) are built here, one per use:

* :func:`vehicle_state_space` — states ``[q, q']``, inputs ``[u, u']`` (the guideway
  elevation and its rate under every suspension). Its ``A`` is
  :meth:`~guideway.models.equations.LinearModel.state_matrix`: the poles of the vehicle with
  the guideway held still (:func:`vehicle_poles`).
* :func:`momentum_state_space` — states ``[q, p]`` with ``p = M q' - C_g u``, input ``u``
  only, ``E`` the feedthrough of the regular input rate (the Dirac of ``u'`` at a step
  excluded); used by the exact time integration (:mod:`guideway.solvers.time_domain`).
* :func:`velocity_state_space` — relative coordinates ``q_r = q - T z_g``, input the common
  guideway velocity ``w = z_g'`` (every suspension at one position); its transfer is
  rational, so band integrals of white velocity input are closed-form
  (:mod:`guideway.solvers.random`).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterator, Sequence

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError, SolverError
from guideway.models.equations import LinearModel

__all__ = [
    "StateSpace",
    "check_stable",
    "held_still_matrix",
    "modal_state_space",
    "momentum_state_space",
    "vehicle_poles",
    "vehicle_state_space",
    "velocity_state_space",
]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]


def _batched(name: str, value: npt.ArrayLike, ndim: int) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == ndim - 1:
        arr = arr[None]
    if arr.ndim != ndim:
        raise GuidewayValueError(
            name, f"array of shape {arr.shape}", f"needs {ndim - 1} or {ndim} dimensions"
        )
    return arr


def _to_batch(arr: FloatArray, batch: int) -> FloatArray:
    return np.broadcast_to(arr, (batch, *arr.shape[1:]))


def _labels(given: Sequence[str] | None, prefix: str, n: int, field: str) -> tuple[str, ...]:
    labels = tuple(f"{prefix}{i}" for i in range(n)) if given is None else tuple(given)
    if len(labels) != n:
        raise GuidewayValueError(field, labels, f"needs {n} labels")
    return labels


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class StateSpace:
    """A batch of state-space systems (1): ``a`` (B, n, n), ``b`` (B, n, m), ``c`` (B, p, n),
    ``d`` (B, p, m), ``e`` (B, p, m); labels of states, inputs and outputs.

    Build it with :meth:`from_arrays` (which checks the shapes and adds the batch axis to
    2-D arrays) or from an assembled model with the functions of this module.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    e: FloatArray
    state_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    output_labels: tuple[str, ...]

    @classmethod
    def from_arrays(
        cls,
        a: npt.ArrayLike,
        b: npt.ArrayLike,
        c: npt.ArrayLike,
        d: npt.ArrayLike | None = None,
        e: npt.ArrayLike | None = None,
        *,
        state_labels: Sequence[str] | None = None,
        input_labels: Sequence[str] | None = None,
        output_labels: Sequence[str] | None = None,
    ) -> StateSpace:
        """A validated system; arrays with or without the leading batch axis (broadcast
        to a common batch size), ``d``/``e`` zero when omitted."""
        a3, b3, c3 = _batched("a", a, 3), _batched("b", b, 3), _batched("c", c, 3)
        n, m, p = a3.shape[1], b3.shape[2], c3.shape[1]
        d3 = np.zeros((1, p, m)) if d is None else _batched("d", d, 3)
        e3 = np.zeros((1, p, m)) if e is None else _batched("e", e, 3)
        expected = {"a": (n, n), "b": (n, m), "c": (p, n), "d": (p, m), "e": (p, m)}
        arrays = {"a": a3, "b": b3, "c": c3, "d": d3, "e": e3}
        for name, arr in arrays.items():
            if arr.shape[1:] != expected[name]:
                raise GuidewayValueError(
                    name, f"array of shape {arr.shape}", f"needs (B, {expected[name]}) shapes"
                )
            if not np.all(np.isfinite(arr)):
                raise GuidewayValueError(name, "non-finite entries", "must be finite")
        try:
            batch = np.broadcast_shapes(*((arr.shape[0],) for arr in arrays.values()))[0]
        except ValueError:
            sizes = {k: v.shape[0] for k, v in arrays.items()}
            raise GuidewayValueError("batch", sizes, "needs equal batch sizes or 1") from None
        full = {k: np.broadcast_to(v, (batch, *v.shape[1:])) for k, v in arrays.items()}
        return cls(
            **full,
            state_labels=_labels(state_labels, "x", n, "state_labels"),
            input_labels=_labels(input_labels, "u", m, "input_labels"),
            output_labels=_labels(output_labels, "y", p, "output_labels"),
        )

    @staticmethod
    def concatenate(systems: Sequence[StateSpace]) -> StateSpace:
        """One batch of every design of ``systems`` (same sizes), in order."""
        first = systems[0]
        sizes = {(s.n_states, s.n_inputs, s.n_outputs) for s in systems}
        if len(sizes) != 1:
            raise GuidewayValueError("systems", sorted(sizes), "need equal (n, m, p) sizes")
        return dataclasses.replace(
            first,
            a=np.concatenate([s.a for s in systems]),
            b=np.concatenate([s.b for s in systems]),
            c=np.concatenate([s.c for s in systems]),
            d=np.concatenate([s.d for s in systems]),
            e=np.concatenate([s.e for s in systems]),
        )

    @property
    def batch_size(self) -> int:
        return int(self.a.shape[0])

    @property
    def n_states(self) -> int:
        return int(self.a.shape[1])

    @property
    def n_inputs(self) -> int:
        return int(self.b.shape[2])

    @property
    def n_outputs(self) -> int:
        return int(self.c.shape[1])

    def poles(self) -> ComplexArray:
        """Eigenvalues of ``A`` (B, n) [rad/s], unsorted."""
        return np.asarray(np.linalg.eigvals(self.a), dtype=complex)

    def check_stable(self, *, finite_run: bool = False) -> ComplexArray:
        """The poles, after :func:`check_stable` (raises for undamped or unstable designs)."""
        poles = self.poles()
        check_stable(poles, finite_run=finite_run)
        return poles

    def modal_residues(self) -> tuple[ComplexArray, ComplexArray, FloatArray]:
        """Poles (B, n), residues (B, p, m, n) and the 1-norm condition number (B,) of the
        eigenvector matrix ``V``: ``C (sI - A)^-1 B = sum_k R_k / (s - p_k)`` with
        ``R_k = (C V)_k (V^-1 B)_k`` (exact for simple poles; trust it only for a
        well-conditioned ``V``)."""
        poles, vecs = np.linalg.eig(self.a)
        vinv = np.linalg.inv(vecs)
        cond = np.abs(vecs).sum(axis=1).max(axis=1) * np.abs(vinv).sum(axis=1).max(axis=1)
        vinv_b = vinv @ self.b  # (B, n, m)
        residues = (self.c @ vecs)[:, :, None, :] * vinv_b.transpose(0, 2, 1)[:, None]
        return np.asarray(poles, dtype=complex), residues, np.asarray(cond, dtype=float)

    def frequency_response(self, frequency_hz: npt.ArrayLike) -> ComplexArray:
        """``H(j 2 pi f) = C (j w I - A)^-1 B + D + j w E`` (B, F, p, m)."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        if f.ndim != 1 or not np.all(np.isfinite(f)):
            raise GuidewayValueError("frequency_hz", frequency_hz, "must be finite frequencies")
        s = 2j * np.pi * f
        eye = np.eye(self.n_states)
        pencil = s[None, :, None, None] * eye - self.a[:, None]  # (B, F, n, n)
        rhs = np.broadcast_to(self.b[:, None], (*pencil.shape[:2], *self.b.shape[1:]))
        x = np.linalg.solve(pencil, rhs)
        h = self.c[:, None] @ x + self.d[:, None] + s[None, :, None, None] * self.e[:, None]
        return np.asarray(h, dtype=complex)

    def select_designs(self, designs: npt.ArrayLike) -> StateSpace:
        """The designs ``designs`` (indices into the batch axis) of this batch."""
        idx = np.atleast_1d(np.asarray(designs, dtype=np.intp))
        return dataclasses.replace(
            self, a=self.a[idx], b=self.b[idx], c=self.c[idx], d=self.d[idx], e=self.e[idx]
        )

    def select_outputs(self, rows: Sequence[int]) -> StateSpace:
        """The same system reporting only the output ``rows``."""
        idx = list(rows)
        return dataclasses.replace(
            self,
            c=self.c[:, idx],
            d=self.d[:, idx],
            e=self.e[:, idx],
            output_labels=tuple(self.output_labels[i] for i in idx),
        )

    def series(self, then: StateSpace) -> StateSpace:
        """``then`` driven by this system's outputs: ``H = H_then H_self`` (states of this
        system first). ``then`` must have as many inputs as this system has outputs; a
        batch of one broadcasts. This system's ``E`` must be zero (a rate feedthrough has no
        proper series realisation)."""
        if then.n_inputs != self.n_outputs:
            raise GuidewayValueError(
                "then", f"{then.n_inputs} inputs", f"needs {self.n_outputs} (one per output)"
            )
        if np.any(self.e) or np.any(then.e):
            raise GuidewayValueError("e", "non-zero", "series needs systems without E terms")
        batch = max(self.batch_size, then.batch_size)
        n1, n2 = self.n_states, then.n_states
        a = np.zeros((batch, n1 + n2, n1 + n2))
        a[:, :n1, :n1] = self.a
        a[:, n1:, :n1] = then.b @ self.c
        a[:, n1:, n1:] = then.a
        b = np.concatenate([_to_batch(self.b, batch), _to_batch(then.b @ self.d, batch)], 1)
        c = np.concatenate([_to_batch(then.d @ self.c, batch), _to_batch(then.c, batch)], 2)
        return StateSpace.from_arrays(
            a,
            b,
            c,
            then.d @ self.d,
            state_labels=self.state_labels + then.state_labels,
            input_labels=self.input_labels,
            output_labels=then.output_labels,
        )

    def __iter__(self) -> Iterator[FloatArray | float]:
        """Deprecated tuple form ``a, b, c, d = weighting.state_space()`` of a single SISO
        system (``A`` (n, n), ``B`` (n,), ``C`` (n,), ``D`` float), as returned before."""
        warnings.warn(
            "unpacking a StateSpace into (A, B, C, D) is deprecated: use its a/b/c/d fields",
            DeprecationWarning,
            stacklevel=2,
        )
        if self.batch_size != 1 or self.n_inputs != 1 or self.n_outputs != 1:
            raise GuidewayValueError(
                "StateSpace", "a batch or MIMO system", "unpacks only as one SISO system"
            )
        yield from (self.a[0], self.b[0, :, 0], self.c[0, 0], float(self.d[0, 0, 0]))


def check_stable(poles: npt.ArrayLike, *, finite_run: bool = False) -> None:
    """Refuse a design (B, n poles) with an undamped or unstable mode.

    Random and periodic steady states need every mode damped (``Re p < 0``). With
    ``finite_run=True`` (time-domain and coupled runs over a finite time) undamped modes
    are allowed and only growing ones (``Re p > 0``) refused.
    """
    poles = np.atleast_2d(np.asarray(poles, dtype=complex))
    scale = np.maximum(np.abs(poles), 1e-300)
    if finite_run:
        bad = np.argwhere(poles.real > 1e-8 * scale)
        if bad.size:
            d, k = bad[0]
            raise SolverError(
                f"design {d} has an unstable mode (pole {poles[d, k]:.4g} rad/s): its response "
                "grows without bound even over a finite run. Check the stiffness and damping "
                "signs."
            )
        return
    bad = np.argwhere(poles.real >= -1e-10 * scale)
    if bad.size:
        d, k = bad[0]
        f = abs(poles[d, k].imag) / (2 * np.pi)
        raise SolverError(
            f"design {d} has an undamped or unstable mode (pole {poles[d, k]:.4g} rad/s, "
            f"about {f:.4g} Hz): its random or periodic steady-state response is unbounded "
            "(an undamped mode never settles, so it has no steady state). Add damping "
            "(zeta_s > 0, or zeta_a/zeta_u > 0 for Model I/III-IV); a finite time-domain or "
            "coupled run of an undamped vehicle is allowed."
        )


def _output_labels(model: LinearModel) -> tuple[str, ...]:
    return tuple(f"{o.quantity}[car{o.car}.{o.location}]" for o in model.outputs)


def _input_labels(model: LinearModel) -> tuple[str, ...]:
    return tuple(f"u{j}" for j in range(model.n_inputs))


def vehicle_state_space(model: LinearModel) -> StateSpace:
    """States ``[q, q']``, inputs ``[u, u']`` (elevation and rate under every suspension),
    outputs the model's rows: ``q'' = M^-1 (K_g u + C_g u' - K q - C q')`` and
    ``y = Y_q q + Y_v q' + Y_a q'' + W_u u + W_v u'``."""
    n = model.n_dof
    a = model.state_matrix()
    minv_in = np.linalg.solve(
        model.mass, np.concatenate([model.input_stiffness, model.input_damping], axis=2)
    )
    b = np.concatenate([np.zeros_like(minv_in), minv_in], axis=1)
    ya = model.y_a
    c = np.concatenate([model.y_q, model.y_v], axis=2) + ya @ a[:, n:]
    d = np.concatenate([model.w_u, model.w_v], axis=1)[None] + ya @ minv_in
    labels = model.dof_labels
    inputs = _input_labels(model)
    return StateSpace.from_arrays(
        a,
        b,
        c,
        d,
        state_labels=(*labels, *(f"{lab}.rate" for lab in labels)),
        input_labels=(*inputs, *(f"{u}.rate" for u in inputs)),
        output_labels=_output_labels(model),
    )


def held_still_matrix(model: LinearModel, designs: npt.ArrayLike | None = None) -> FloatArray:
    """``A`` (B, 2n, 2n) of ``[q, q']`` with the guideway held still, for the designs
    ``designs`` (default all): :meth:`~guideway.models.equations.LinearModel.state_matrix`
    without assembling the designs not asked for."""
    if designs is None:
        return model.state_matrix()
    idx = np.atleast_1d(np.asarray(designs, dtype=np.intp))
    mass = model.mass[idx]
    n = model.n_dof
    a = np.zeros((idx.size, 2 * n, 2 * n))
    a[:, :n, n:] = np.eye(n)
    a[:, n:, :n] = -np.linalg.solve(mass, model.stiffness[idx])
    a[:, n:, n:] = -np.linalg.solve(mass, model.damping[idx])
    return a


def vehicle_poles(
    model: LinearModel, *, finite_run: bool = False, designs: npt.ArrayLike | None = None
) -> ComplexArray:
    """Poles (B, 2n) of the vehicle with the guideway held still (eigenvalues of
    :func:`held_still_matrix`), after :func:`check_stable` (``finite_run`` as there)."""
    poles = np.asarray(np.linalg.eigvals(held_still_matrix(model, designs)), dtype=complex)
    check_stable(poles, finite_run=finite_run)
    return poles


def momentum_state_space(model: LinearModel, design: int = 0) -> StateSpace:
    """States ``[q, p]`` (``p = M q' - C_g u``), input ``u``, of design ``design`` ::

        q' = M^-1 p + M^-1 C_g u,   p' = -K q - C M^-1 p + (K_g - C M^-1 C_g) u
        y = C_y x + D_y u + E_y u'_reg

    ``E_y u'_reg`` is the feedthrough of the regular input rate (the impulse of ``u'`` at a
    jump excluded: ``p`` is continuous across a step of ``u``)."""
    m = model.mass[design]
    c, k = model.damping[design], model.stiffness[design]
    kg, cg = model.input_stiffness[design], model.input_damping[design]
    n = m.shape[0]
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), minv], [-k, -c @ minv]])
    b = np.vstack([minv @ cg, kg - c @ minv @ cg])
    # q' = minv p + minv cg u ; q''_reg = minv(-c q' - k q + kg u)
    qd_x = np.hstack([np.zeros((n, n)), minv])
    qd_u = minv @ cg
    qdd_x = minv @ (-c @ qd_x - np.hstack([k, np.zeros((n, n))]))
    qdd_u = minv @ (-c @ qd_u + kg)
    yq, yv, ya = model.y_q[design], model.y_v[design], model.y_a[design]
    c_out = yq @ np.hstack([np.eye(n), np.zeros((n, n))]) + yv @ qd_x + ya @ qdd_x
    d_out = yv @ qd_u + ya @ qdd_u + model.w_u
    e_out = ya @ minv @ cg + model.w_v
    labels = model.dof_labels
    return StateSpace.from_arrays(
        a,
        b,
        c_out,
        d_out,
        e_out,
        state_labels=(*labels, *(f"{lab}.momentum" for lab in labels)),
        input_labels=_input_labels(model),
        output_labels=_output_labels(model),
    )


def velocity_state_space(model: LinearModel, designs: npt.ArrayLike | None = None) -> StateSpace:
    """Relative coordinates ``q_r = q - T z_g`` driven by the common guideway velocity
    ``w = z_g'`` (every suspension at one position) ::

        q_r' = v_q - T w,   M v_q' = -K q_r - C v_q + (C_g 1) w

    for the designs ``designs`` (default all). Exact only where every suspension sees the
    same input (see :func:`guideway.solvers.random.exact_applies`)."""
    sel: npt.NDArray[np.intp] | slice = slice(None)  # every design: views, not copies
    if designs is not None:
        picked = np.asarray(designs, dtype=np.intp)
        if not np.array_equal(picked, np.arange(model.batch_size)):
            sel = picked
    m, c, k = model.mass[sel], model.damping[sel], model.stiffness[sel]
    n = m.shape[1]
    t = model.translation
    cg = model.input_damping[sel].sum(axis=2)  # (B, n)
    diag = np.diagonal(m, axis1=1, axis2=2)
    if not np.any(m[:, ~np.eye(n, dtype=bool)]):  # lumped masses: M^-1 is a division
        minv_k, minv_c, minv_cg = k / diag[:, :, None], c / diag[:, :, None], cg / diag
    else:
        minv_k = np.asarray(np.linalg.solve(m, k), dtype=float)
        minv_c = np.asarray(np.linalg.solve(m, c), dtype=float)
        minv_cg = np.asarray(np.linalg.solve(m, cg[..., None])[..., 0], dtype=float)
    b = m.shape[0]
    a_mat = np.zeros((b, 2 * n, 2 * n))
    a_mat[:, :n, n:] = np.eye(n)
    a_mat[:, n:, :n] = -minv_k
    a_mat[:, n:, n:] = -minv_c
    b_vec = np.concatenate([np.broadcast_to(-t, (b, n)), minv_cg], axis=1)
    ya = model.y_a[sel]
    c_mat = np.empty((b, ya.shape[1], 2 * n))
    np.subtract(model.y_q[sel], ya @ minv_k, out=c_mat[:, :, :n])
    np.subtract(model.y_v[sel], ya @ minv_c, out=c_mat[:, :, n:])
    d_vec = np.einsum("bpn,bn->bp", ya, minv_cg) + model.w_v.sum(axis=1)[None]
    labels = model.dof_labels
    return StateSpace.from_arrays(
        a_mat,
        b_vec[..., None],
        c_mat,
        d_vec[..., None],
        state_labels=(*(f"{lab}.relative" for lab in labels), *(f"{lab}.rate" for lab in labels)),
        input_labels=("guideway_velocity",),
        output_labels=_output_labels(model),
    )


def modal_state_space(
    omega_rad_s: npt.ArrayLike, damping_ratio: npt.ArrayLike, modal_mass_kg: float
) -> StateSpace:
    """One SISO system per beam mode (the batch axis): ``m (eta'' + 2 zeta w eta' + w^2 eta)
    = Q``, states ``[eta, eta']``, input the generalised force ``Q`` [N], output ``eta``."""
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    z = np.broadcast_to(np.asarray(damping_ratio, dtype=float), w.shape)
    a = np.zeros((w.size, 2, 2))
    a[:, 0, 1] = 1.0
    a[:, 1, 0] = -(w**2)
    a[:, 1, 1] = -2 * z * w
    b = np.zeros((w.size, 2, 1))
    b[:, 1, 0] = 1.0 / modal_mass_kg
    return StateSpace.from_arrays(
        a,
        b,
        [[1.0, 0.0]],
        state_labels=("modal_displacement", "modal_velocity"),
        input_labels=("generalised_force",),
        output_labels=("modal_displacement",),
    )
