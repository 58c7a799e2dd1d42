"""Nonlinear time-domain runs of cars and trains on EMS and EDS magnets, over a rigid or a
flexible guideway.

Each car (:class:`MagnetCar`) is a rigid body (heave, and pitch when
``pitch_inertia_kg_m2`` is given) on its suspensions at positions ``x_i`` (positive toward
the front): :class:`~guideway.models.magnets.EmsSuspension` (magnet module and coil
current as states) or :class:`~guideway.models.magnets.EdsSuspension` (magnet module and
the lagged lift). A train is a tuple of cars at ``offset_m`` along the train (the cars
are not coupled to each other except through a flexible guideway). Suspension ``k`` is at
``X_k = x_0 + v t + offset + x_i`` and sees the guideway
``z_g = z_irr(X_k) + z_pre(X_k) - sum_m Phi_m(X_k) eta_m`` (irregularity ``profile``: any
object with ``elevation(x_m)``; ``dz_g/dt`` from its ``gradient`` when it has one, else a
central difference).

Flexible guideway: a :class:`~guideway.models.beams.Guideway` chain, the same modal
description as :class:`~guideway.solvers.coupled.CoupledSolver` (its ``BeamModes``: shapes,
slopes, modal masses ``rho L_b``, damping ratios; precamber; deflection positive down)::

    rho L_b (eta_m'' + 2 zeta_m omega_m eta_m' + omega_m^2 eta_m) = sum_k Phi_m(X_k) F_k

where ``F_k`` is the whole magnet force (weight plus its dynamic part) of suspension ``k``
at a point, pushing the beam down (EMS: the rail is pulled down by the magnet under it;
EDS: the levitation pushes the guideway down). The gap rate includes the convective term,
``dz_g/dt = v (z_irr' + z_pre') - Phi eta' - v Phi' eta``.

Two integrators (``solver``): ``"coupled"`` runs the magnets as nonlinear force terms of
the coupled solver (:class:`MagnetForce`, :mod:`guideway.solvers.coupled_nonlinear`: its
generalised-alpha step made implicit in them, the magnet states by the same rule, fixed
step :func:`coupled_time_step`, touchdown detected in the run's record); ``"radau"`` below
is the independent reference. ``"auto"`` (default): coupled on a flexible guideway, Radau
on a rigid one (whose adaptive steps and root-found touchdown times the rigid results were
computed with).

Radau integration: :func:`scipy.integrate.solve_ivp` with the implicit ``Radau`` method (the
current loop makes the system stiff: its pole is at ``-2 pi f_c``), ``rtol = 1e-7``, a
maximum step of five output steps (or ``5 / f_c``), a terminal event on
``gap - touchdown_clearance`` of every suspension, and the Jacobian by central differences
(once at the static equilibrium on a rigid guideway -- exact for small motions, a
simplified Newton that the error control still guards at large ones; re-evaluated when
Newton's iterations stall on a flexible guideway, whose coupling moves with the train).

Touchdown policy (documented choice): the run **stops** at the first touchdown (gap at or
below the clearance); the result covers ``[0, t_touchdown]``, its ``touchdown`` attribute
is true and the event (time, position, car, suspension, gap) is in ``events``. Nothing is
continued past contact, which the model does not describe.

``model`` selects the magnet description (stability is checked from the linearisation
before any run: EMS at construction, EDS at the run's speed):

* ``"nonlinear"``: EMS force law, coil, voltage limit; EDS lift ``C/h v^2/(v^2 + w^2)``
  with the eddy-current lag ``tau dF/dt = F_lift - F``;
* ``"linearised"``: the same closed loops linearised about the operating point (EMS force
  ``F_i Delta i + F_g Delta g``, current lag ``L(g_0) di/dt = K_c (i_d - i)``, no voltage
  limit; EDS ``K (z_g - z_u)`` with the same lag);
* ``"equivalent"`` (alias ``"model_iv"``): the equivalent linear elements, Model IV for EMS
  (the ideal-current-loop limit, plus ``F_i k_i int Delta g`` with integral action) and
  Model II/III for EDS (``K``, ``B = B_add - K tau``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
import xarray as xr
from scipy.integrate import solve_ivp

from guideway.errors import GuidewayValueError, SolverError, check_finite, check_positive
from guideway.models.beams import Guideway
from guideway.models.magnets import EdsSuspension, EmsSuspension
from guideway.models.profiles import GuidewayProfile
from guideway.solvers.coupled import default_time_step
from guideway.solvers.coupled_nonlinear import ContactOperators, NonlinearSystem, run_nonlinear
from guideway.solvers.coupled_record import StateRecord
from guideway.solvers.coupled_stepper import input_breaks

__all__ = [
    "EVENT_COLUMNS",
    "MAGNET_MODELS",
    "MAGNET_SOLVERS",
    "MagnetCar",
    "MagnetForce",
    "MagnetRun",
    "coupled_time_step",
    "simulate_ems_car",
    "simulate_magnet_train",
]

#: The magnet descriptions a run can use (see the module docstring).
MAGNET_MODELS = ("nonlinear", "linearised", "equivalent", "model_iv")

#: The integrators of a run (:func:`simulate_magnet_train`'s ``solver``).
MAGNET_SOLVERS = ("auto", "coupled", "radau")

#: Columns of the touchdown event table.
EVENT_COLUMNS = ("time_s", "position_m", "car", "suspension", "event", "gap_m")

FloatArray = npt.NDArray[np.float64]
#: a touchdown is reported this long after the event's root [s]: past a profile jump
_AFTER_S = 1e-9
MagnetSuspension = EmsSuspension | EdsSuspension
#: ``(z_u, v_u, e_0, e_1, z_g, v_g) -> (gap, force - weight, de_0/dt, de_1/dt, voltage,
#: current)``: one suspension's magnet terms (``e_0``: current or lift deviation, ``e_1``:
#: gap integral)
Terms = Callable[
    [float, float, float, float, float, float], tuple[float, float, float, float, float, float]
]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class MagnetCar:
    """One car on magnet suspensions.

    Parameters
    ----------
    suspensions
        :class:`EmsSuspension` or :class:`EdsSuspension` entries; the body mass is the sum
        of their ``sprung_mass_kg``.
    positions_m
        Suspension positions [m from the c.g., + toward the front], one per suspension;
        their static loads must balance about the c.g. (``sum m_si x_i = 0``).
    pitch_inertia_kg_m2
        Body pitch inertia [kg m^2]; None: heave only (one suspension at the c.g.).
    offset_m
        The c.g.'s position along the train [m] (0 for the first car, negative behind).
    name
        Car label in the results and events.
    """

    suspensions: tuple[MagnetSuspension, ...]
    positions_m: tuple[float, ...] = (0.0,)
    pitch_inertia_kg_m2: float | None = None
    offset_m: float = 0.0
    name: str = "car1"

    def __post_init__(self) -> None:
        sus = tuple(self.suspensions)
        object.__setattr__(self, "suspensions", sus)
        if not sus:
            raise GuidewayValueError("suspensions", sus, "at least one suspension is needed")
        for j, s in enumerate(sus):
            if not isinstance(s, EmsSuspension | EdsSuspension):
                raise GuidewayValueError(
                    f"suspensions[{j}]", s, "must be an EmsSuspension or an EdsSuspension"
                )
        x = tuple(float(v) for v in self.positions_m)
        object.__setattr__(self, "positions_m", x)
        if len(x) != len(sus):
            raise GuidewayValueError(
                "positions_m", x, f"must give one position per suspension ({len(sus)})"
            )
        check_finite("offset_m", self.offset_m)
        if self.pitch_inertia_kg_m2 is None:
            if len(sus) > 1 or x[0] != 0.0:
                raise GuidewayValueError(
                    "pitch_inertia_kg_m2", None, "is needed for suspensions away from the c.g."
                )
            return
        check_positive("pitch_inertia_kg_m2", self.pitch_inertia_kg_m2)
        m = np.array([s.sprung_mass_kg for s in sus])
        moment = float(np.sum(m * np.asarray(x)))
        if abs(moment) > 1e-9 * m.sum() * max(1.0, max(abs(v) for v in x)):
            raise GuidewayValueError(
                "positions_m",
                x,
                f"the suspensions' static loads do not balance about the c.g. "
                f"(sum m_s x = {moment:.6g} kg m, must be 0)",
            )

    @property
    def sprung_mass_kg(self) -> float:
        return float(sum(s.sprung_mass_kg for s in self.suspensions))

    @property
    def has_pitch(self) -> bool:
        return self.pitch_inertia_kg_m2 is not None


@dataclasses.dataclass(frozen=True, slots=True)
class MagnetRun:
    """A nonlinear magnet run: the labelled time histories, the events, and whether the run
    stopped at a touchdown.

    ``result`` has dims ``time`` [s], ``suspension`` (``s1``..``sN`` for one car,
    ``<car>.s<j>`` for a train; coordinates ``suspension_car``, ``suspension_in_car``,
    ``suspension_x_m`` on the train axis) and ``car``: ``gap_m``, ``current_a`` (EMS; 0 for
    EDS), ``voltage_demand_v`` (EMS; 0 for EDS), ``magnet_force_n`` (minus the static
    weight), ``drag_n`` (EDS magnetic drag; 0 for EMS), ``body_acceleration_m_s2`` and
    ``body_displacement_m`` at each car's c.g., ``position_m`` (the train origin), and on a
    flexible guideway ``deflection_m`` at every midspan (down). ``events`` has the columns
    :data:`EVENT_COLUMNS`.
    """

    result: xr.Dataset
    events: pd.DataFrame
    touchdown: bool

    def minimum_gap(self) -> pd.DataFrame:
        """Per suspension: the minimum gap [m], when [s] and where [m]."""
        gap = self.result["gap_m"]
        rows = []
        for j, s in enumerate(gap["suspension"].values):
            g = gap.sel(suspension=s).values
            k = int(np.argmin(g))
            x = float(self.result["position_m"].values[k] + gap["suspension_x_m"].values[j])
            rows.append(
                {
                    "car": str(gap["suspension_car"].values[j]),
                    "suspension": str(gap["suspension_in_car"].values[j]),
                    "min_gap_m": float(g[k]),
                    "time_s": float(gap["time"].values[k]),
                    "position_m": x,
                }
            )
        return pd.DataFrame(rows)

    def gap_exceedance(self, thresholds_m: Sequence[float]) -> pd.DataFrame:
        """Fraction of time [-] each suspension's gap deviates from its nominal gap by more
        than each threshold, ``P(|g - g_0| > d)`` (over the output samples), the RMS and
        largest deviation [m]."""
        gap = self.result["gap_m"]
        dev = abs(gap - self.result["nominal_gap_m"])
        rows = []
        for j, s in enumerate(gap["suspension"].values):
            d = dev.sel(suspension=s).values
            row: dict[str, Any] = {
                "car": str(gap["suspension_car"].values[j]),
                "suspension": str(gap["suspension_in_car"].values[j]),
                "nominal_gap_m": float(self.result["nominal_gap_m"].values[j]),
                "rms_deviation_m": float(np.sqrt(np.mean(d**2))),
                "max_deviation_m": float(np.max(d)),
            }
            for th in thresholds_m:
                row[f"p_exceed_{th:g}_m"] = float(np.mean(d > th))
            rows.append(row)
        return pd.DataFrame(rows)


def _ems_terms(s: EmsSuspension, model: str) -> Terms:
    c, g0, i0 = s.controller, s.nominal_gap_m, s.steady_current_a
    f_i, f_g = s.magnet.force_derivatives(i0, g0)
    lag = s.current_loop_gain_v_per_a / float(s.magnet.inductance_h(g0))
    v0, k_c = s.steady_voltage_v, s.current_loop_gain_v_per_a

    def demand(dgap: float, rate: float, v_u: float, e1: float) -> float:
        return (
            c.gap_gain_a_per_m * dgap
            + c.gap_rate_gain_a_s_per_m * rate
            - c.velocity_gain_a_s_per_m * v_u
            + c.integral_gain_a_per_m_s * e1
        )

    def nonlinear(zu: float, vu: float, e0: float, e1: float, zg: float, vg: float) -> Any:
        gap, f, di, volts = s.rhs_terms(zu, vu, i0 + e0, zg, vg, e1)
        return gap, f, di, gap - g0, volts, i0 + e0

    def linearised(zu: float, vu: float, e0: float, e1: float, zg: float, vg: float) -> Any:
        di_d = demand(zg - zu, vg - vu, vu, e1)
        return (g0 + zg - zu, f_i * e0 + f_g * (zg - zu), lag * (di_d - e0), zg - zu,
                v0 + k_c * (di_d - e0), i0 + e0)  # fmt: skip

    def equivalent(zu: float, vu: float, e0: float, e1: float, zg: float, vg: float) -> Any:
        di_d = demand(zg - zu, vg - vu, vu, e1)  # the ideal current loop: i = i_d
        return g0 + zg - zu, f_i * di_d + f_g * (zg - zu), 0.0, zg - zu, v0, i0 + di_d

    return {"nonlinear": nonlinear, "linearised": linearised}.get(model, equivalent)


def _eds_terms(s: EdsSuspension, model: str, speed: float) -> Terms:
    lin = s.linearise(speed)  # refuses an unstable (negatively damped) levitation
    h0, w, k = lin.nominal_gap_m, s.weight_n, lin.stiffness_n_per_m
    tau, b_add = s.levitation.lag_time_constant_s, s.added_damping_n_s_per_m
    c_v = float(s.levitation.lift_n(h0, speed)) * h0  # lift = c_v / h at this speed

    def lifted(quasi_static: float, e0: float, rate: float) -> tuple[float, float]:
        """(force - weight, de0/dt) with the eddy-current lag on the lift."""
        if tau == 0.0:
            return quasi_static + b_add * rate, 0.0
        return e0 + b_add * rate, (quasi_static - e0) / tau

    def nonlinear(zu: float, vu: float, e0: float, e1: float, zg: float, vg: float) -> Any:
        gap = h0 + zu - zg
        # held at its 5 % value below 5 % of h_0: the run stops at touchdown
        f, de = lifted(c_v / max(gap, 0.05 * h0) - w, e0, vg - vu)
        return gap, f, de, 0.0, 0.0, 0.0

    def linearised(zu: float, vu: float, e0: float, e1: float, zg: float, vg: float) -> Any:
        f, de = lifted(k * (zg - zu), e0, vg - vu)
        return h0 + zu - zg, f, de, 0.0, 0.0, 0.0

    def equivalent(zu: float, vu: float, e0: float, e1: float, zg: float, vg: float) -> Any:
        f = k * (zg - zu) + lin.damping_n_s_per_m * (vg - vu)
        return h0 + zu - zg, f, 0.0, 0.0, 0.0, 0.0

    return {"nonlinear": nonlinear, "linearised": linearised}.get(model, equivalent)


def _gradient(profile: GuidewayProfile, x: FloatArray) -> FloatArray:
    grad = getattr(profile, "gradient", None)
    if grad is not None:
        return np.asarray(grad(x), dtype=float) * np.ones_like(x)
    h = 1e-4
    up = np.asarray(profile.elevation(x + h), dtype=float)
    return (up - np.asarray(profile.elevation(x - h), dtype=float)) / (2 * h)


class _TrainSystem:
    """The equations of a magnet train: state ``[q, q', e]`` with ``q = [body dofs of every
    car, module heaves, beam modal coordinates]`` and ``e`` two magnet states per
    suspension (see :data:`Terms`)."""

    def __init__(
        self, cars: Sequence[MagnetCar], profile: GuidewayProfile | None, guideway: Guideway | None,
        speed: float, start_m: float, model: str,
    ) -> None:  # fmt: skip
        self.cars, self.profile, self.guideway = tuple(cars), profile, guideway
        self.speed, self.start_m = speed, start_m
        self.sus = [s for c in self.cars for s in c.suspensions]
        n = self.n = len(self.sus)
        self.owner = np.concatenate([[i] * len(c.suspensions) for i, c in enumerate(self.cars)])
        self.x_rel = np.concatenate([np.asarray(c.positions_m) + c.offset_m for c in self.cars])
        self._body_layout()
        self.terms = [
            _ems_terms(s, model) if isinstance(s, EmsSuspension) else _eds_terms(s, model, speed)
            for s in self.sus
        ]
        self.k_s = np.array([s.secondary_stiffness_n_per_m for s in self.sus])
        self.b_s = np.array([s.secondary_damping_n_s_per_m for s in self.sus])
        self.m_u = np.array([s.magnet_mass_kg for s in self.sus])
        self.weight = np.array([s.weight_n for s in self.sus])
        self.clearance = np.array([s.touchdown_clearance_m for s in self.sus])
        self.is_ems = np.array([isinstance(s, EmsSuspension) for s in self.sus])
        self.nominal_gap = np.array(
            [s.nominal_gap_m if isinstance(s, EmsSuspension) else s.nominal_gap_m(speed)
             for s in self.sus]
        )  # fmt: skip
        self._beam_layout()
        self.nq = self.nb + n + self.nbm

    def _body_layout(self) -> None:
        dof_mass: list[float] = []
        first: list[int] = []
        for c in self.cars:
            first.append(len(dof_mass))
            dof_mass.append(c.sprung_mass_kg)
            if c.has_pitch:
                assert c.pitch_inertia_kg_m2 is not None
                dof_mass.append(c.pitch_inertia_kg_m2)
        self.nb, self.car_dof = len(dof_mass), np.array(first)
        self.body_mass = np.array(dof_mass)
        # attachment: body displacement under suspension k = (T q_body)_k
        self.attach = np.zeros((self.n, self.nb))
        k = 0
        for c, d in zip(self.cars, first, strict=True):
            for x in c.positions_m:
                self.attach[k, d] = 1.0
                if c.has_pitch:
                    self.attach[k, d + 1] = x
                k += 1

    def _beam_layout(self) -> None:
        g = self.guideway
        self.nbm = 0
        self._shape_cache: tuple[float, FloatArray, FloatArray] | None = None
        if g is None:
            return
        self.modes = g.beam.modes()
        self.beam_starts = g.beam_starts_m()
        nm = self.modes.n_modes
        self.nbm = nm * self.beam_starts.size
        modal_mass = self.modes.mass_per_length_kg_m * self.modes.length_m
        self.beam_mass = np.full(self.nbm, modal_mass)
        self.beam_c = np.tile(2 * self.modes.damping_ratio * self.modes.omega * modal_mass,
                              self.beam_starts.size)  # fmt: skip
        self.beam_k = np.tile(self.modes.omega**2 * modal_mass, self.beam_starts.size)
        self.midspans = g.midspans_m()
        self.mid_shape = np.concatenate(
            [self.modes.shape(self.midspans - x0) for x0 in self.beam_starts], axis=0
        ).T

    def positions(self, t: float) -> FloatArray:
        return np.asarray(self.start_m + self.speed * t + self.x_rel, dtype=float)

    def shapes(self, t: float) -> tuple[FloatArray, FloatArray]:
        """``Phi`` and ``Phi'`` of every beam mode under every suspension at ``t``
        (nbm, n); the last time's are kept (the Jacobian evaluates one time many times)."""
        if self._shape_cache is not None and self._shape_cache[0] == t:
            return self._shape_cache[1], self._shape_cache[2]
        x = self.positions(t)
        shape = np.concatenate([self.modes.shape(x - x0) for x0 in self.beam_starts], axis=0)
        slope = np.concatenate([self.modes.slope(x - x0) for x0 in self.beam_starts], axis=0)
        self._shape_cache = (t, shape, slope)
        return shape, slope

    def guideway_inputs(
        self, t: float, eta: FloatArray, eta_d: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """Guideway elevation and its rate under every suspension, and ``Phi``."""
        x = self.positions(t)
        v = self.speed
        zg, vg = np.zeros(self.n), np.zeros(self.n)
        if self.profile is not None:
            zg = zg + np.asarray(self.profile.elevation(x), dtype=float)
            vg = vg + v * _gradient(self.profile, x)
        if self.guideway is None:
            return zg, vg, None
        shape, slope = self.shapes(t)
        zg = zg + self.guideway.precamber(x) - shape.T @ eta
        vg = vg + v * self.guideway.precamber_gradient(x) - shape.T @ eta_d - v * slope.T @ eta
        return zg, vg, shape

    def evaluate(self, t: float, y: FloatArray) -> dict[str, Any]:
        """Every force and magnet term at ``(t, y)``."""
        nb, n, nq = self.nb, self.n, self.nq
        q, qd, e = y[:nq], y[nq : 2 * nq], y[2 * nq :].reshape(n, 2)
        zg, vg, shape = self.guideway_inputs(t, q[nb + n :], qd[nb + n :])
        zu, vu = q[nb : nb + n], qd[nb : nb + n]
        f_sec = self.k_s * (zu - self.attach @ q[:nb]) + self.b_s * (vu - self.attach @ qd[:nb])
        out = np.array(
            [term(zu[k], vu[k], e[k, 0], e[k, 1], zg[k], vg[k])
             for k, term in enumerate(self.terms)]
        )  # fmt: skip
        return {"gap": out[:, 0], "f_mag": out[:, 1], "de": out[:, 2:4], "volts": out[:, 4],
                "current": out[:, 5], "f_sec": f_sec, "shape": shape, "zg": zg}  # fmt: skip

    def rhs(self, t: float, y: FloatArray) -> FloatArray:
        nb, n, nq = self.nb, self.n, self.nq
        ev = self.evaluate(t, y)
        out = np.empty_like(y)
        out[:nq] = y[nq : 2 * nq]
        out[nq : nq + nb] = (self.attach.T @ ev["f_sec"]) / self.body_mass
        out[nq + nb : nq + nb + n] = (ev["f_mag"] - ev["f_sec"]) / self.m_u
        if self.nbm:
            eta, eta_d = y[nb + n : nq], y[nq + nb + n : 2 * nq]
            load = ev["shape"] @ (self.weight + ev["f_mag"])
            out[nq + nb + n : 2 * nq] = (
                load - self.beam_c * eta_d - self.beam_k * eta
            ) / self.beam_mass
        out[2 * nq :] = ev["de"].ravel()
        return out

    def gaps(self, t: float, y: FloatArray) -> FloatArray:
        nb, n, nq = self.nb, self.n, self.nq
        zg, _, _ = self.guideway_inputs(t, y[nb + n : nq], y[nq + nb + n : 2 * nq])
        sign = np.where(self.is_ems, 1.0, -1.0)  # EMS hangs below the rail, EDS rides above
        return self.nominal_gap + sign * (zg - y[nb : nb + n])

    def initial_state(self) -> FloatArray:
        """Static equilibrium on the guideway as it is at ``t = 0`` (beams undeflected)."""
        y0 = np.zeros(2 * self.nq + 2 * self.n)
        zg, _, _ = self.guideway_inputs(0.0, np.zeros(self.nbm), np.zeros(self.nbm))
        y0[self.nb : self.nb + self.n] = zg
        for i, c in enumerate(self.cars):
            rows = self.owner == i
            d = self.car_dof[i]
            if c.has_pitch:  # body on the mean line of its magnets (exact for two)
                a = np.column_stack([np.ones(rows.sum()), np.asarray(c.positions_m)])
                y0[d : d + 2] = np.linalg.lstsq(a, zg[rows], rcond=None)[0]
            else:
                y0[d] = zg[rows][0]
        return y0

    def jacobian_scales(self) -> FloatArray:
        e_scale = [
            (1e-5 * max(s.steady_current_a, 1.0) if isinstance(s, EmsSuspension)
             else 1e-5 * s.weight_n, 1e-8)
            for s in self.sus
        ]  # fmt: skip
        return np.concatenate([np.full(2 * self.nq, 1e-7), np.ravel(e_scale)])


@dataclasses.dataclass(frozen=True, eq=False)
class MagnetForce:
    """One magnet suspension's :data:`Terms` as a
    :class:`~guideway.solvers.coupled_nonlinear.NonlinearForce` of the coupled solver: the
    force on the magnet module (minus its static value), the whole force ``W + f`` on the
    guideway and the two magnet states' rates."""

    terms: Terms
    weight_n: float
    touchdown_clearance_m: float
    state_scales: FloatArray
    n_states: int = 2

    def evaluate(self, x: FloatArray) -> FloatArray:
        _, f, de0, de1, _, _ = self.terms(x[0], x[1], x[4], x[5], x[2], x[3])
        return np.array([f, self.weight_n + f, de0, de1])

    def gap_m(self, x: FloatArray) -> float:
        return float(self.terms(x[0], x[1], x[4], x[5], x[2], x[3])[0])


def _linear_part(system: _TrainSystem) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Mass, damping and stiffness of ``q = [body dofs, module heaves, beam modes]``
    without the magnets: the secondary springs and dampers, the beams' modal terms."""
    nb, n, nq = system.nb, system.n, system.nq
    mats = [np.zeros((nq, nq)) for _ in range(3)]
    mats[0][np.diag_indices(nq)] = np.concatenate(
        [system.body_mass, system.m_u, system.beam_mass if system.nbm else np.zeros(0)]
    )
    for mat, coef, beam in ((mats[1], system.b_s, "beam_c"), (mats[2], system.k_s, "beam_k")):
        a = system.attach
        mat[:nb, :nb] = a.T @ (coef[:, None] * a)
        mat[:nb, nb : nb + n] = -a.T * coef[None, :]
        mat[nb : nb + n, :nb] = -coef[:, None] * a
        mat[nb : nb + n, nb : nb + n] = np.diag(coef)
        if system.nbm:
            mat[nb + n :, nb + n :] = np.diag(getattr(system, beam))
    return mats[0], mats[1], mats[2]


def _contacts(system: _TrainSystem, t: float) -> ContactOperators:
    zero = np.zeros(system.nbm)
    z, zd, _ = system.guideway_inputs(t, zero, zero)
    if not system.nbm:
        return ContactOperators(np.zeros((0, system.n)), np.zeros((0, system.n)), z, zd)
    shape, slope = system.shapes(t)
    return ContactOperators(shape, slope, z, zd)


def _nonlinear_system(system: _TrainSystem) -> NonlinearSystem:
    """The train's magnets as nonlinear force terms of the coupled solver."""
    mass, damping, stiffness = _linear_part(system)
    scales = system.jacobian_scales()[2 * system.nq :].reshape(system.n, 2)
    elements = [
        MagnetForce(term, float(w), float(c), scales[k])
        for k, (term, w, c) in enumerate(zip(system.terms, system.weight, system.clearance,
                                             strict=True))
    ]  # fmt: skip
    return NonlinearSystem(
        mass=mass, damping=damping, stiffness=stiffness, n_beam=system.nbm, elements=elements,
        dofs=system.nb + np.arange(system.n), contacts=lambda t: _contacts(system, t),
        speed_m_per_s=system.speed,
    )  # fmt: skip


def coupled_time_step(system: _TrainSystem, speed: float) -> float:
    """The default step of a coupled magnet run [s]: :func:`~guideway.solvers.coupled.
    default_time_step` of the train with its magnets' equivalent stiffness (EMS: Model IV
    ``K_u``; EDS: ``K`` at the speed) and of the beams, and at most ``1 / (2 pi f_c)`` of
    the fastest EMS current loop (stable at any step; this keeps it accurate)."""
    mass, _, stiffness = _linear_part(system)
    nv = system.nb + system.n
    k_mag = [
        s.equivalent_suspension().magnetic_stiffness if isinstance(s, EmsSuspension)
        else s.linearise(speed).stiffness_n_per_m
        for s in system.sus
    ]  # fmt: skip
    k_v = stiffness[:nv, :nv] + np.diag(np.concatenate([np.zeros(system.nb), k_mag]))
    omega2 = np.linalg.eigvals(np.linalg.solve(mass[:nv, :nv], k_v)).real
    f_vehicle = float(np.sqrt(max(float(omega2.max()), 1e-12))) / (2 * np.pi)
    dt = 1.0 / (40.0 * f_vehicle)
    bandwidths = [s.controller.current_bandwidth_hz for s in system.sus
                  if isinstance(s, EmsSuspension)]  # fmt: skip
    if bandwidths:
        dt = min(dt, 1.0 / (2 * np.pi * max(bandwidths)))
    if system.guideway is None:
        return dt
    hz = system.modes.omega / (2 * np.pi)
    return min(dt, default_time_step(
        f_vehicle_hz=f_vehicle, f_beam2_hz=float(hz[min(1, hz.size - 1)]),
        f_beam_max_hz=float(hz[-1]), damped_to_guideway=True,
        span_crossing_s=system.guideway.beam.span.span_length_m / speed,
    ))  # fmt: skip


def _fd_jacobian(system: _TrainSystem, t: float, y: FloatArray) -> FloatArray:
    """Central-difference Jacobian of the right-hand side."""
    scales = system.jacobian_scales()
    jac = np.empty((y.size, y.size))
    for j, h in enumerate(scales):
        d = np.zeros(y.size)
        d[j] = h
        jac[:, j] = (system.rhs(t, y + d) - system.rhs(t, y - d)) / (2 * h)
    return jac


def _integrate(system: _TrainSystem, t_end: float, dt_out: float, max_step_s: float | None) -> Any:
    y0 = system.initial_state()
    t_eval = np.arange(0.0, t_end + 0.5 * dt_out, dt_out)
    t_eval = t_eval[t_eval <= t_end]
    bandwidths = [
        s.controller.current_bandwidth_hz for s in system.sus if isinstance(s, EmsSuspension)
    ]
    f_top = max([*bandwidths, 1.0])
    step = max_step_s if max_step_s is not None else max(dt_out, 1.0 / f_top) * 5.0

    def make_event(k: int) -> Any:
        def ev(t: float, y: FloatArray) -> float:
            return float(system.gaps(t, y)[k] - system.clearance[k])

        ev.terminal = True  # type: ignore[attr-defined]
        ev.direction = -1.0  # type: ignore[attr-defined]
        return ev

    jac: Any = _fd_jacobian(system, 0.0, y0)
    if system.guideway is not None:  # the coupling moves with the train
        jac = lambda t, y: _fd_jacobian(system, t, y)  # noqa: E731
    sol = solve_ivp(
        system.rhs, (0.0, t_end), y0, method="Radau", t_eval=t_eval,
        events=[make_event(k) for k in range(system.n)], rtol=1e-7, atol=1e-11,
        max_step=step, jac=jac,
    )  # fmt: skip
    if sol.status == -1:
        raise SolverError(f"the magnet run failed: {sol.message}")
    return sol


class _Kinks:
    """Where the guideway under a magnet has kinks or jumps: the profile's breakpoints (if
    it has ``breakpoints_m``) and, on a flexible guideway, every pier (precamber)."""

    def __init__(self, profile: GuidewayProfile | None, guideway: Guideway) -> None:
        self.profile, self.guideway = profile, guideway

    def breakpoints_m(self, lo: float, hi: float) -> FloatArray:
        g = self.guideway
        piers = g.start_m + g.beam.span.span_length_m * np.arange(g.beam.n_spans * g.n_beams + 1)
        finder = getattr(self.profile, "breakpoints_m", None)
        inner = np.asarray(finder(lo, hi), dtype=float) if callable(finder) else np.zeros(0)
        return np.concatenate([piers[(piers >= lo) & (piers <= hi)], inner])


def _breaks(system: _TrainSystem, t_end: float) -> FloatArray:
    """Kinks of the magnets' inputs in ``(0, t_end)`` [s]: profile breakpoints and jumps,
    and on a flexible guideway beam ends and piers (precamber)."""
    x_rel, v, x0 = system.x_rel, system.speed, system.start_m
    if system.guideway is not None:
        kinks = _Kinks(system.profile, system.guideway)
        breaks = input_breaks(kinks, system.guideway, x_rel, np.zeros(x_rel.size), x0, v, t_end)
        return np.asarray(breaks, dtype=np.float64)
    finder = getattr(system.profile, "breakpoints_m", None)
    if not callable(finder):
        return np.zeros(0)
    where = np.asarray(finder(x0 + float(x_rel.min()), x0 + v * t_end + float(x_rel.max())))
    times = ((where[:, None] - x0 - x_rel[None, :]) / v).ravel()
    return np.unique(times[(times > 0.0) & (times < t_end)])


def _run_coupled(
    system: _TrainSystem, t_end: float, dt_out: float, time_step_s: float | None,
    spectral_radius: float,
) -> tuple[StateRecord, float]:  # fmt: skip
    """The run by the coupled solver's nonlinear stepper: the record and the step [s]
    (``time_step_s``, or :func:`coupled_time_step`, made a divisor of ``dt_out``)."""
    dt = time_step_s if time_step_s is not None else coupled_time_step(system, system.speed)
    keep = max(1, int(np.ceil(dt_out / dt - 1e-9)))
    dt = dt_out / keep
    y0 = system.initial_state()
    nq = system.nq
    record = run_nonlinear(
        _nonlinear_system(system), y0[:nq], y0[nq : 2 * nq], y0[2 * nq :], duration_s=t_end,
        time_step_s=dt, breaks_s=_breaks(system, t_end), keep_every=keep,
        spectral_radius=spectral_radius,
    )  # fmt: skip
    return record, dt


def _event_row(system: _TrainSystem, k: int, t_hit: float, gap: float) -> dict[str, Any]:
    car = system.cars[int(system.owner[k])]
    j = k - int(np.flatnonzero(system.owner == system.owner[k])[0])
    return {"time_s": t_hit, "position_m": float(system.positions(t_hit)[k]), "car": car.name,
            "suspension": f"s{j + 1}", "event": "touchdown", "gap_m": gap}  # fmt: skip


def _coupled_events(
    system: _TrainSystem, record: StateRecord
) -> tuple[pd.DataFrame, FloatArray, FloatArray]:
    """The touchdown event (if any) and the kept samples ``(times, [q, q', e] columns)``."""
    times, d, v, e = record.arrays()
    hit = record.touchdown
    rows = [] if hit is None else [_event_row(system, hit.contact, hit.time_s, hit.gap_m)]
    ys = np.asarray(np.hstack([d, v, e]).T, dtype=np.float64)
    events = pd.DataFrame(rows, columns=list(EVENT_COLUMNS))
    return events, np.asarray(times, dtype=np.float64), ys


def _events(system: _TrainSystem, sol: Any) -> tuple[pd.DataFrame, FloatArray, FloatArray]:
    """The touchdown events and the samples with the touchdown appended (if any)."""
    rows = []
    for k, te in enumerate(sol.t_events):
        for t_hit, y_hit in zip(te, sol.y_events[k], strict=True):
            # at a jump of the profile (a step) the gap is the one just after it
            gap = min(system.gaps(float(t_hit), y_hit)[k],
                      system.gaps(float(t_hit) + _AFTER_S, y_hit)[k])  # fmt: skip
            rows.append(_event_row(system, k, float(t_hit), float(gap)))
    events = pd.DataFrame(rows, columns=list(EVENT_COLUMNS))
    times, ys = sol.t, sol.y
    if sol.status == 1:  # the last sample is the touchdown itself (just after a jump)
        k_hit = next(k for k, te in enumerate(sol.t_events) if len(te))
        times = np.append(times, sol.t_events[k_hit][0] + _AFTER_S)
        ys = np.column_stack([ys, sol.y_events[k_hit][0]])
    return events, times, ys


def _histories(system: _TrainSystem, times: FloatArray, ys: FloatArray) -> dict[str, FloatArray]:
    nt, n = times.size, system.n
    keys = ("gap", "f_mag", "volts", "current")
    out = {key: np.empty((nt, n)) for key in keys}
    out["acc"] = np.empty((nt, len(system.cars)))
    out["drag"] = np.zeros((nt, n))
    for j in range(nt):
        ev = system.evaluate(float(times[j]), ys[:, j])
        for key in keys:
            out[key][j] = ev[key]
        out["acc"][j] = (system.attach.T @ ev["f_sec"])[system.car_dof] / system.body_mass[
            system.car_dof
        ]
        for k, s in enumerate(system.sus):
            if isinstance(s, EdsSuspension):
                gap = max(float(ev["gap"][k]), 0.05 * float(system.nominal_gap[k]))
                out["drag"][j, k] = float(s.levitation.drag_n(gap, system.speed))
    if system.nbm:
        nb, n_, nq = system.nb, system.n, system.nq
        out["deflection"] = ys[nb + n_ : nq].T @ system.mid_shape.T
    return out


def _dataset(
    system: _TrainSystem, times: FloatArray, ys: FloatArray, model: str, t_end: float,
    touchdown: bool,
) -> xr.Dataset:  # fmt: skip
    h = _histories(system, times, ys)
    one = len(system.cars) == 1
    in_car = [f"s{k - int(np.flatnonzero(system.owner == o)[0]) + 1}"
              for k, o in enumerate(system.owner)]  # fmt: skip
    cars = [system.cars[int(o)].name for o in system.owner]
    names = in_car if one else [f"{c}.{s}" for c, s in zip(cars, in_car, strict=True)]
    ts = ("time", "suspension")
    data: dict[str, Any] = {
        "gap_m": (ts, h["gap"], {"units": "m", "long_name": "magnet gap"}),
        "current_a": (ts, h["current"], {"units": "A", "long_name": "coil current (EMS)"}),
        "voltage_demand_v": (
            ts,
            h["volts"],
            {"units": "V", "long_name": "voltage demand (EMS, before the limit)"},
        ),
        "magnet_force_n": (
            ts,
            h["f_mag"],
            {"units": "N", "long_name": "magnet force minus static weight"},
        ),
        "drag_n": (ts, h["drag"], {"units": "N", "long_name": "magnetic drag (EDS)"}),
        "body_acceleration_m_s2": (
            ("time", "car"),
            h["acc"],
            {"units": "m/s^2", "long_name": "body acceleration at the c.g."},
        ),
        "body_displacement_m": (
            ("time", "car"),
            ys[system.car_dof].T,
            {"units": "m", "long_name": "body heave"},
        ),
        "position_m": (("time",), system.start_m + system.speed * times, {"units": "m"}),
        "nominal_gap_m": (("suspension",), system.nominal_gap, {"units": "m"}),
    }
    coords: dict[str, Any] = {
        "time": ("time", times, {"units": "s"}), "suspension": names,
        "car": ("car", [c.name for c in system.cars]),
        "suspension_car": ("suspension", cars), "suspension_in_car": ("suspension", in_car),
        "suspension_x_m": ("suspension", system.x_rel),
    }  # fmt: skip
    if system.nbm:
        data["deflection_m"] = (
            ("time", "midspan"),
            h["deflection"],
            {"units": "m", "sign": "down"},
        )
        coords["midspan_x_m"] = ("midspan", system.midspans)
    attrs = {"touchdown": int(touchdown), "end_time_s": float(times[-1]),
             "requested_duration_s": t_end, "magnet_model": model,
             "speed_m_per_s": system.speed, "flexible_guideway": int(system.nbm > 0)}  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _check_choices(model: str, solver: str, time_step_s: float | None) -> None:
    if model not in MAGNET_MODELS:
        raise GuidewayValueError("model", model, f"must be one of {', '.join(MAGNET_MODELS)}")
    if solver not in MAGNET_SOLVERS:
        raise GuidewayValueError("solver", solver, f"must be one of {', '.join(MAGNET_SOLVERS)}")
    if time_step_s is not None:
        check_positive("time_step_s", time_step_s)


def simulate_magnet_train(
    cars: Sequence[MagnetCar],
    profile: GuidewayProfile | None = None,
    *,
    speed_m_per_s: float,
    duration_s: float | None = None,
    guideway: Guideway | None = None,
    start_position_m: float | None = None,
    output_step_s: float = 1e-3,
    max_step_s: float | None = None,
    model: str = "nonlinear",
    solver: str = "auto",
    time_step_s: float | None = None,
) -> MagnetRun:
    """Run a train of :class:`MagnetCar` s over ``profile`` (None: none) on a rigid
    guideway, or on the flexible ``guideway`` (see the module docstring).

    ``start_position_m`` is the train origin at ``t = 0`` (default 0 on a rigid guideway;
    on a flexible one, 1 m before the first suspension reaches the first beam).
    ``duration_s`` is required on a rigid guideway; on a flexible one it defaults to the
    time until the last suspension has left the last beam. ``solver``: ``"coupled"`` (the
    magnets as nonlinear force terms of the coupled solver, fixed step ``time_step_s``,
    default :func:`coupled_time_step`), ``"radau"`` (scipy's Radau, ``max_step_s``, the
    independent reference) or ``"auto"``: coupled on a flexible guideway, Radau on a rigid
    one (see the module docstring).
    """
    _check_choices(model, solver, time_step_s)
    cars = tuple(cars)
    if not cars or not all(isinstance(c, MagnetCar) for c in cars):
        raise GuidewayValueError("cars", cars, "must be one or more MagnetCar")
    names = [c.name for c in cars]
    if len(set(names)) != len(names):
        raise GuidewayValueError("cars", names, "each car needs its own name")
    v = check_positive("speed_m_per_s", speed_m_per_s)
    dt_out = check_positive("output_step_s", output_step_s)
    if profile is not None and not callable(getattr(profile, "elevation", None)):
        raise GuidewayValueError("profile", profile, "must have an elevation(x_m) method")
    x_rel = np.concatenate([np.asarray(c.positions_m) + c.offset_m for c in cars])
    if guideway is None:
        start = (
            0.0 if start_position_m is None else check_finite("start_position_m", start_position_m)
        )
        if duration_s is None:
            raise GuidewayValueError("duration_s", None, "is required on a rigid guideway")
    else:
        start = (guideway.start_m - 1.0 - float(x_rel.max()) if start_position_m is None
                 else check_finite("start_position_m", start_position_m))  # fmt: skip
        if duration_s is None:
            duration_s = (guideway.end_m - (start + float(x_rel.min()))) / v
    t_end = check_positive("duration_s", duration_s)
    kind = "equivalent" if model == "model_iv" else model
    system = _TrainSystem(cars, profile, guideway, v, start, kind)
    coupled = solver == "coupled" or (solver == "auto" and guideway is not None)
    return _solve(system, model, t_end, dt_out, max_step_s if not coupled else None,
                  time_step_s, coupled)  # fmt: skip


def _solve(
    system: _TrainSystem, model: str, t_end: float, dt_out: float, max_step_s: float | None,
    time_step_s: float | None, coupled: bool,
) -> MagnetRun:  # fmt: skip
    """The run by the coupled solver (``coupled``) or by Radau, as a :class:`MagnetRun`."""
    attrs: dict[str, Any]
    if not coupled:
        sol = _integrate(system, t_end, dt_out, max_step_s)
        events, times, ys = _events(system, sol)
        touchdown, attrs = sol.status == 1, {"solver": "radau"}
    else:
        record, dt = _run_coupled(system, t_end, dt_out, time_step_s, 0.8)
        events, times, ys = _coupled_events(system, record)
        touchdown, attrs = record.touchdown is not None, {"solver": "coupled", "time_step_s": dt}
    ds = _dataset(system, times, ys, model, t_end, touchdown)
    ds.attrs.update(attrs)
    return MagnetRun(result=ds, events=events, touchdown=touchdown)


def simulate_ems_car(
    suspensions: Sequence[MagnetSuspension],
    profile: GuidewayProfile | None,
    *,
    speed_m_per_s: float,
    duration_s: float,
    positions_m: Sequence[float] = (0.0,),
    pitch_inertia_kg_m2: float | None = None,
    start_position_m: float = 0.0,
    output_step_s: float = 1e-3,
    max_step_s: float | None = None,
    model: str = "nonlinear",
    car: str = "car1",
) -> MagnetRun:
    """Run one car on magnets over ``profile`` on a rigid guideway: a one-car
    :func:`simulate_magnet_train` (kept for its simpler call)."""
    sus = tuple(suspensions)
    magnet_car = MagnetCar(
        suspensions=sus,
        positions_m=tuple(positions_m),
        pitch_inertia_kg_m2=pitch_inertia_kg_m2,
        name=car,
    )
    return simulate_magnet_train(
        [magnet_car], profile, speed_m_per_s=speed_m_per_s, duration_s=duration_s,
        start_position_m=start_position_m, output_step_s=output_step_s,
        max_step_s=max_step_s, model=model,
    )  # fmt: skip
