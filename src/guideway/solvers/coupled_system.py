"""The time-varying system of a coupled run: the operators at time ``t``.

A :class:`CoupledSystem` holds everything fixed for one run (the vehicle's matrices, the
beam modes of every beam of the chain, the static weights, the speed, the train's start)
and evaluates what moves with the train: the pad averages ``P`` of the beam modes and their
slopes ``P'`` under each suspension, the irregularity ``z, v z'`` under the pads
(:meth:`CoupledSystem.operators`), the reduced mass, damping, stiffness and load of the
vehicle with the beam modes under the pads (:meth:`CoupledSystem.reduced`, the equations of
:mod:`guideway.solvers.coupled`), consistent accelerations of a state
(:meth:`CoupledSystem.consistent`) and the outputs of the samples
(:meth:`CoupledSystem.outputs`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from guideway.models.beams import BeamModes, Guideway
from guideway.models.equations import LinearModel
from guideway.solvers.results import displacement_rows
from guideway.solvers.time_domain import pad_gradients, pad_inputs

__all__ = ["CoupledSystem", "Operators", "Samples", "static_reactions"]

FloatArray = npt.NDArray[np.floating[Any]]
IntArray = npt.NDArray[np.intp]


def static_reactions(model: LinearModel, standard_gravity: float) -> FloatArray:
    """Static load ``W_k`` [N, down] of every suspension on a rigid level guideway."""
    gravity = -standard_gravity * np.diag(model.mass[0]) * model.translation
    q_static = np.linalg.solve(model.stiffness[0], gravity)
    return np.asarray(-(model.input_stiffness[0].T @ q_static), dtype=float)


class Operators(NamedTuple):
    """What moves with the train at ``T`` instants: pad averages ``p`` and slopes ``dp`` of
    every beam mode under every suspension ``(T, beam modes, suspensions)``, the irregularity
    ``z`` and its rate ``zd = v z'`` under the pads ``(T, suspensions)``."""

    p: FloatArray
    dp: FloatArray
    z: FloatArray
    zd: FloatArray

    def at(self, index: int | slice) -> Operators:
        """The operators of some instants (a slice) or one (an index, kept as size 1)."""
        sl = slice(index, index + 1) if isinstance(index, int) else index
        return Operators(self.p[sl], self.dp[sl], self.z[sl], self.zd[sl])


class Samples(NamedTuple):
    """Outputs at ``T`` samples: vehicle outputs ``y`` ``(T, outputs)``, midspan deflection
    [m, down] and sagging moment [N m] ``(T, midspans)``, suspension forces on the beams
    [N, down] ``(T, suspensions)`` and absolute body displacements ``(T, points)``."""

    y: FloatArray
    deflection: FloatArray
    force: FloatArray
    displacement: FloatArray
    moment: FloatArray


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CoupledSystem:
    """A train on a chain of beams at ``speed_m_per_s`` (train-axis origin ``origin0_m`` at
    ``t = 0``): the operators of the coupled equations at any time. Build it with
    :meth:`build`; the beam-mode arrays run over every mode of every beam of the chain
    (beam after beam)."""

    model: LinearModel
    guideway: Guideway
    speed_m_per_s: float
    origin0_m: float
    irregularity: Any
    coupling: bool
    #: static load of every suspension [N, down] (:func:`static_reactions`)
    weights_n: FloatArray
    beam_mass: FloatArray
    beam_damping: FloatArray
    beam_stiffness: FloatArray
    #: midspan positions [m], mode shapes and curvatures there ``(midspans, beam modes)``
    midspans_m: FloatArray
    mid_shape: FloatArray
    mid_curvature: FloatArray
    #: rows giving the absolute body displacements from ``q`` (:func:`displacement_rows`)
    displacement_rows: FloatArray

    @classmethod
    def build(
        cls, model: LinearModel, guideway: Guideway, *, speed_m_per_s: float, origin0_m: float,
        irregularity: Any, coupling: bool, standard_gravity: float,
    ) -> CoupledSystem:  # fmt: skip
        modes = guideway.beam.modes()
        starts = guideway.beam_starts_m()
        nb, nm = starts.size, modes.n_modes
        modal_mass = modes.mass_per_length_kg_m * modes.length_m
        midspans = guideway.midspans_m()
        shape = np.zeros((midspans.size, nb * nm))
        curv = np.zeros((midspans.size, nb * nm))
        for j, x0 in enumerate(starts):
            shape[:, j * nm : (j + 1) * nm] = modes.shape(midspans - x0).T
            curv[:, j * nm : (j + 1) * nm] = modes.curvature(midspans - x0).T
        return cls(
            model=model, guideway=guideway, speed_m_per_s=speed_m_per_s, origin0_m=origin0_m,
            irregularity=irregularity, coupling=coupling,
            weights_n=static_reactions(model, standard_gravity),
            beam_mass=np.full(nb * nm, modal_mass),
            beam_damping=np.tile(2 * modes.damping_ratio * modes.omega * modal_mass, nb),
            beam_stiffness=np.tile(modes.omega**2 * modal_mass, nb),
            midspans_m=midspans, mid_shape=shape, mid_curvature=curv,
            displacement_rows=displacement_rows(model),
        )  # fmt: skip

    @property
    def modes(self) -> BeamModes:
        return self.guideway.beam.modes()

    @property
    def n_vehicle(self) -> int:
        return self.model.n_dof

    @property
    def n_beam(self) -> int:
        return self.beam_mass.size

    @property
    def n(self) -> int:
        return self.n_vehicle + self.n_beam

    def operators(self, t: FloatArray) -> Operators:
        """:class:`Operators` at the times ``t`` ``(T,)`` [s]."""
        model, modes = self.model, self.modes
        x_in, pads, nm = model.input_positions_m, model.pad_lengths_m, modes.n_modes
        x = self.origin0_m + self.speed_m_per_s * t[:, None] + x_in[None, :]  # (T, m)
        p = np.zeros((t.size, self.n_beam, x_in.size))
        dp = np.zeros_like(p)
        beam_length = self.guideway.beam.length_m
        for pad in np.unique(pads):
            cols = np.flatnonzero(pads == pad)
            half = 0.5 * pad
            for j, x0 in enumerate(self.guideway.beam_starts_m()):
                xc = x[:, cols] - x0
                if np.all(xc + half <= 0.0) or np.all(xc - half >= beam_length):
                    continue  # no pad on this beam during these times
                sl = slice(j * nm, (j + 1) * nm)
                p[:, sl, cols] = np.moveaxis(modes.pad_average(x[:, cols] - x0, pad), 0, 1)
                dp[:, sl, cols] = np.moveaxis(modes.pad_slope(x[:, cols] - x0, pad), 0, 1)
        return Operators(p, dp, *self.irregularity_inputs(t))

    def irregularity_inputs(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``z, v z'`` under the pads (pad-averaged, as on a rigid guideway) ``(T, m)``."""
        if self.irregularity is None:
            zero = np.zeros((t.size, self.model.input_positions_m.size))
            return zero, zero.copy()
        train_x = np.asarray(self.origin0_m + self.speed_m_per_s * t, dtype=np.float64)
        z = pad_inputs(self.irregularity, self.model, train_x)
        zd = self.speed_m_per_s * pad_gradients(self.irregularity, self.model, train_x)
        return z, zd

    def reduced(
        self, rows: IntArray, ops: Operators
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Mass ``(s, s)``, damping and stiffness ``(T, s, s)`` and load ``(T, s)`` of the
        vehicle and the beam modes ``rows`` under the pads (module docstring of
        :mod:`guideway.solvers.coupled`), at the instants of ``ops``."""
        model, nv, v = self.model, self.n_vehicle, self.speed_m_per_s
        kg, cg = model.input_stiffness[0], model.input_damping[0]
        kgg, cgg = model.input_self_stiffness[0], model.input_self_damping[0]
        steps, na = ops.p.shape[0], rows.size
        size = nv + na
        m_red = np.zeros((size, size))
        m_red[:nv, :nv] = model.mass[0]
        m_red[nv:, nv:] = np.diag(self.beam_mass[rows])
        c_red = np.zeros((steps, size, size))
        k_red = np.zeros((steps, size, size))
        c_red[:, :nv, :nv], k_red[:, :nv, :nv] = model.damping[0], model.stiffness[0]
        f_red = np.empty((steps, size))
        f_red[:, :nv] = ops.z @ kg.T + ops.zd @ cg.T
        if na:
            pa, dpa = ops.p[:, rows], ops.dp[:, rows]  # (T, na, m)
            c_red[:, :nv, nv:] = np.einsum("im,tam->tia", cg, pa)
            k_red[:, :nv, nv:] = np.einsum("im,tam->tia", kg, pa) + v * np.einsum(
                "im,tam->tia", cg, dpa
            )
            c_red[:, nv:, :nv] = np.einsum("tam,im->tai", pa, cg)
            k_red[:, nv:, :nv] = np.einsum("tam,im->tai", pa, kg)
            c_red[:, nv:, nv:] = np.diag(self.beam_damping[rows]) + np.einsum(
                "tam,m,tbm->tab", pa, cgg, pa
            )
            k_red[:, nv:, nv:] = (
                np.diag(self.beam_stiffness[rows])
                + np.einsum("tam,m,tbm->tab", pa, kgg, pa)
                + v * np.einsum("tam,m,tbm->tab", pa, cgg, dpa)
            )
            f_red[:, nv:] = np.einsum("tam,tm->ta", pa, self.weights_n + kgg * ops.z + cgg * ops.zd)
        return m_red, c_red, k_red, f_red

    def active_rows(self, p: FloatArray) -> IntArray:
        """Beam modes under some pad at one instant (``p`` ``(beam modes, suspensions)``);
        none without coupling (the beams then carry the static weights only)."""
        if not self.coupling:
            return np.zeros(0, np.intp)
        return np.flatnonzero(np.any(p != 0.0, axis=1))

    def consistent(
        self, d: FloatArray, v: FloatArray, ops: Operators
    ) -> tuple[FloatArray, FloatArray]:
        """Accelerations ``M a = F - C v - K d`` and the residual ``g = -M a`` of the state
        ``d, v`` under the operators of one instant (leading axis of size 1)."""
        nv, nbm = self.n_vehicle, self.n_beam
        rows0 = self.active_rows(ops.p[0])
        m0, c0, k0, f0 = self.reduced(rows0, ops)
        sel0 = np.concatenate([np.arange(nv), nv + rows0])
        acc = np.zeros(self.n)
        res = np.zeros(self.n)
        f_b0 = ops.p[0] @ self.weights_n if not self.coupling else np.zeros(nbm)
        res[nv:] = self.beam_damping * v[nv:] + self.beam_stiffness * d[nv:] - f_b0
        res[sel0] = c0[0] @ v[sel0] + k0[0] @ d[sel0] - f0[0]
        acc[sel0] = np.linalg.solve(m0, -res[sel0])
        free0 = np.setdiff1d(np.arange(nbm), rows0)
        acc[nv + free0] = -res[nv + free0] / self.beam_mass[free0]
        return acc, res

    def initial_state(self) -> tuple[FloatArray, FloatArray]:
        """Displacements and velocities at ``t = 0``: at rest, the vehicle in static
        equilibrium on the (rigid) irregularity under its pads."""
        d, v = np.zeros(self.n), np.zeros(self.n)
        if self.irregularity is not None:
            z0 = self.operators(np.zeros(1)).z
            model = self.model
            d[: self.n_vehicle] = np.linalg.solve(
                model.stiffness[0], model.input_stiffness[0] @ z0[0]
            )
        return d, v

    def guideway_inputs(
        self, rs: FloatArray, rds: FloatArray, ops: Operators
    ) -> tuple[FloatArray, FloatArray]:
        """What each suspension sees, ``u = z - P eta`` and ``u' = v z' - P eta' - v P' eta``
        ``(T, m)``, at the displacements ``rs`` and velocities ``rds`` ``(T, n)``."""
        nv, z, zd = self.n_vehicle, ops.z, ops.zd
        if not self.coupling:
            return z, zd
        eta, etad = rs[:, nv:], rds[:, nv:]
        u = z - np.einsum("tbm,tb->tm", ops.p, eta)
        ud = zd - np.einsum("tbm,tb->tm", ops.p, etad)
        ud -= self.speed_m_per_s * np.einsum("tbm,tb->tm", ops.dp, eta)
        return u, ud

    def outputs(self, rs: FloatArray, rds: FloatArray, qdds: FloatArray, ops: Operators) -> Samples:
        """:class:`Samples` of the displacements ``rs``, velocities ``rds`` ``(T, n)`` and
        vehicle accelerations ``qdds`` ``(T, vehicle dofs)`` under ``ops``."""
        model, nv = self.model, self.n_vehicle
        q, qd, eta = rs[:, :nv], rds[:, :nv], rs[:, nv:]
        u, ud = self.guideway_inputs(rs, rds, ops)
        y = q @ model.y_q[0].T + qd @ model.y_v[0].T + qdds @ model.y_a[0].T
        y = y + u @ model.w_u.T + ud @ model.w_v.T
        kg, cg = model.input_stiffness[0], model.input_damping[0]
        kgg, cgg = model.input_self_stiffness[0], model.input_self_damping[0]
        force = self.weights_n + (
            u * kgg - q @ kg + ud * cgg - qd @ cg if self.coupling else 0.0 * u
        )
        moment = -self.guideway.beam.span.bending_stiffness_n_m2 * (eta @ self.mid_curvature.T)
        disp = q @ self.displacement_rows.T
        return Samples(y, eta @ self.mid_shape.T, force, disp, moment)
