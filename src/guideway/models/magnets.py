"""Magnet suspensions as they are: the EMS electromagnet with gap control and EDS levitation.

The study represents the magnets by equivalent linear springs and dampers (Models I-IV,
:mod:`guideway.models.suspension`). This module gives the physical models behind them and
their linearisations, which reproduce those equivalent parameters.

EMS (attractive, open-loop unstable)
------------------------------------
Force of a U-core electromagnet with ``N`` turns, pole area ``A`` and gap ``g`` (iron
reluctance neglected) [Sinha 1987, *Electromagnetic Suspension: Dynamics and Control*,
ch. 2; Jayawant 1981]::

    F(i, g) = k (i / g)^2,      k = mu0 N^2 A / 4          [N]
    L(g)    = L_leak + 2 k / g                              [H]  (= mu0 N^2 A / (2 g))

``L(g)`` is the inductance consistent with the force law (``F = (i^2/2) |dL/dg|``). With
saturation (optional) the flux density saturates smoothly,
``F = k x_sat^2 tanh^2((i/g)/x_sat)``, so the largest force at a gap is ``k x_sat^2``.
Coil: ``V = R i + d(L(g) i)/dt``; the voltage is limited to ``|V| <= V_max``.

Gap controller (:class:`EmsGapController`): the current demand is PD on the gap plus
feedback of the magnet's absolute vertical velocity (the integrated accelerometer signal,
ideal integrator)::

    i_d = i_0 + k_p (g - g_0) + k_d dg/dt - k_v dz_u/dt

and an inner current loop of bandwidth ``f_c``: ``V = R i + K_c (i_d - i) + i L'(g) dg/dt``
with ``K_c = 2 pi f_c L(g_0)`` (back-EMF fed forward), so ``L di/dt = K_c (i_d - i)`` while
the voltage is within its limits. Linearised about ``(i_0, g_0)`` with an ideal current
loop, the magnet force is exactly Model IV's (``Delta g = z_g - z_u``)::

    Delta F = K_u (z_g - z_u) + B_u (dz_g/dt - dz_u/dt) - B_a dz_u/dt,
    K_u = F_i k_p + F_g,   B_u = F_i k_d,   B_a = F_i k_v,
    F_i = dF/di = 2 F_0 / i_0,   F_g = dF/dg = -2 F_0 / g_0 (unsaturated)

``-F_g`` is the open-loop negative stiffness that the gap gain must overcome.

EDS (repulsive, speed dependent)
--------------------------------
Image-force model of a coil (current ``I``) at height ``h`` above a thin conducting sheet
[Reitz 1970, "Forces on moving magnets due to eddy currents", J. Appl. Phys. 41, 2067;
Reitz & Davis 1972, J. Appl. Phys. 43, 1547]::

    F_lift(h, v) = (C / h) v^2 / (v^2 + w^2),   C = mu0 I^2 l / (4 pi)   [N m]
    F_drag(h, v) = F_lift w / v,                w = 2 / (mu0 sigma d)    [m/s]

The nominal gap at speed ``v`` for a weight ``W`` is ``h_0 = C v^2 / ((v^2 + w^2) W)``;
the heave stiffness ``K = -dF/dh = F/h`` so ``omega_u^2 = K/(m_u + m_s) = g / h_0``: the
study's eq. 2.1, ``f_u = (1/2 pi) sqrt(g / h_0)`` [NMI92 eq. 2.1], at every speed and in
the high-speed limit ``h_0 -> C / W``. The eddy currents lag with the sheet's time
constant ``tau = lambda / (2 pi w)`` for a field wavelength ``lambda`` (the circuit form
``w = lambda R / (2 pi L)``); as a first-order-lag estimate (valid for
``2 pi f_u tau << 1``) this gives the negative heave damping ``B = -K tau``, plus any added
damper.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError, check_nonnegative, check_positive
from guideway.models.suspension import Suspension, SuspensionDesign, SuspensionModel

__all__ = [
    "GRAVITY_M_S2",
    "EdsLevitation",
    "EdsLinearisation",
    "EdsSuspension",
    "EmsGapController",
    "EmsLinearisation",
    "EmsMagnet",
    "EmsSuspension",
]

#: Standard gravity [m/s^2] used for magnet weights.
GRAVITY_M_S2 = 9.80665


def _gap(field: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise GuidewayValueError(field, value, "must be a finite positive gap in metres")
    if value <= 0.0:
        raise GuidewayValueError(field, value, "must be a positive gap in metres (> 0)")
    return float(value)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class EmsMagnet:
    """An EMS electromagnet: ``F = k (i/g)^2``, ``L(g) = L_leak + 2k/g``, resistance ``R``.

    Parameters
    ----------
    force_constant_n_m2_per_a2
        ``k = mu0 N^2 A / 4`` [N m^2/A^2].
    resistance_ohm
        Coil resistance ``R`` [ohm].
    leakage_inductance_h
        Gap-independent leakage inductance [H] (default 0).
    saturation_current_per_gap_a_per_m
        ``x_sat`` [A/m] of the smooth saturation ``F = k x_sat^2 tanh^2((i/g)/x_sat)``, or
        None (no saturation).
    """

    force_constant_n_m2_per_a2: float
    resistance_ohm: float
    leakage_inductance_h: float = 0.0
    saturation_current_per_gap_a_per_m: float | None = None

    def __post_init__(self) -> None:
        check_positive("force_constant_n_m2_per_a2", self.force_constant_n_m2_per_a2)
        check_positive("resistance_ohm", self.resistance_ohm)
        check_nonnegative("leakage_inductance_h", self.leakage_inductance_h)
        if self.saturation_current_per_gap_a_per_m is not None:
            check_positive(
                "saturation_current_per_gap_a_per_m", self.saturation_current_per_gap_a_per_m
            )

    def force(self, current_a: npt.ArrayLike, gap_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Attractive force [N] at current ``i`` [A] and gap ``g`` [m]."""
        x = np.asarray(current_a, dtype=float) / np.asarray(gap_m, dtype=float)
        k = self.force_constant_n_m2_per_a2
        xs = self.saturation_current_per_gap_a_per_m
        if xs is None:
            return np.asarray(k * x**2)
        return np.asarray(k * xs**2 * np.tanh(x / xs) ** 2)

    def max_force_n(self) -> float:
        """The largest force at any current (``inf`` without saturation)."""
        xs = self.saturation_current_per_gap_a_per_m
        return math.inf if xs is None else self.force_constant_n_m2_per_a2 * xs**2

    def current_for_force(self, force_n: float, gap_m: float) -> float:
        """The steady current [A] giving ``force_n`` at ``gap_m`` (inverse force law)."""
        g = _gap("nominal_gap_m", gap_m)
        k = self.force_constant_n_m2_per_a2
        if force_n >= self.max_force_n():
            raise GuidewayValueError(
                "saturation_current_per_gap_a_per_m",
                self.saturation_current_per_gap_a_per_m,
                f"the saturated magnet cannot carry {force_n:.6g} N (its maximum is "
                f"{self.max_force_n():.6g} N); need more than "
                f"{math.sqrt(force_n / k):.6g} A/m",
            )
        xs = self.saturation_current_per_gap_a_per_m
        if xs is None:
            return g * math.sqrt(force_n / k)
        return g * xs * math.atanh(math.sqrt(force_n / k) / xs)

    def inductance_h(self, gap_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``L(g) = L_leak + 2 k / g`` [H]."""
        return np.asarray(
            self.leakage_inductance_h + 2.0 * self.force_constant_n_m2_per_a2 / np.asarray(gap_m)
        )

    def force_derivatives(self, current_a: float, gap_m: float) -> tuple[float, float]:
        """``(dF/di [N/A], dF/dg [N/m])`` at ``(i, g)`` (analytic)."""
        k = self.force_constant_n_m2_per_a2
        x = current_a / gap_m
        xs = self.saturation_current_per_gap_a_per_m
        if xs is None:
            df_dx = 2.0 * k * x
        else:
            t = math.tanh(x / xs)
            df_dx = 2.0 * k * xs * t * (1.0 - t * t)
        return df_dx / gap_m, -df_dx * x / gap_m


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class EmsGapController:
    """Gap controller: ``i_d = i_0 + k_p (g - g_0) + k_d dg/dt - k_v dz_u/dt`` and a current
    loop of bandwidth ``f_c`` with the voltage limited to ``|V| <= V_max``.

    Parameters
    ----------
    gap_gain_a_per_m
        ``k_p`` [A/m].
    gap_rate_gain_a_s_per_m
        ``k_d`` [A s/m].
    velocity_gain_a_s_per_m
        ``k_v`` [A s/m], on the magnet's absolute velocity (integrated acceleration).
    current_bandwidth_hz
        ``f_c`` [Hz] of the inner current loop.
    voltage_limit_v
        ``V_max`` [V] of the amplifier.
    integral_gain_a_per_m_s
        ``k_i`` [A/(m s)] of the optional integral action ``+ k_i int (g - g_0) dt``
        (default 0: PD). It removes the steady gap offset under a constant disturbance
        (a grade, a payload change); the equivalent Model IV has no such term, so with
        ``k_i != 0`` the linearisation is Model IV plus an integrator.
    """

    gap_gain_a_per_m: float
    gap_rate_gain_a_s_per_m: float
    velocity_gain_a_s_per_m: float
    current_bandwidth_hz: float = 1000.0
    voltage_limit_v: float = 1000.0
    integral_gain_a_per_m_s: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "gap_gain_a_per_m",
            "gap_rate_gain_a_s_per_m",
            "velocity_gain_a_s_per_m",
            "integral_gain_a_per_m_s",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise GuidewayValueError(name, v, "must be a finite number")
        check_positive("current_bandwidth_hz", self.current_bandwidth_hz)
        check_positive("voltage_limit_v", self.voltage_limit_v)


@dataclasses.dataclass(frozen=True, slots=True)
class EmsLinearisation:
    """The EMS suspension (body + magnet + coil) linearised about its operating point.

    ``state_matrix`` acts on ``[z_s, z_u, v_s, v_u, i - i_0]`` (and ``int (g - g_0) dt``
    with integral action); ``input_matrix`` on ``[z_g, dz_g/dt]``. ``suspension`` is the
    equivalent Model IV (ideal current loop).
    """

    state_matrix: npt.NDArray[np.float64]
    input_matrix: npt.NDArray[np.float64]
    eigenvalues: npt.NDArray[np.complex128]
    suspension: Suspension
    design: SuspensionDesign

    @property
    def is_stable(self) -> bool:
        """All eigenvalues strictly in the left half-plane."""
        return bool(np.all(self.eigenvalues.real < 0.0))

    def body_transfer(self, frequency_hz: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """``z_s / z_g`` at ``frequency_hz`` (guideway motion as input)."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        out = np.empty(f.shape, dtype=complex)
        a, b = self.state_matrix, self.input_matrix
        for j, fj in enumerate(f):
            s = 2j * math.pi * fj
            x = np.linalg.solve(s * np.eye(a.shape[0]) - a, b @ np.array([1.0, s]))
            out[j] = x[0]
        return out


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class EmsSuspension:
    """One EMS suspension: body share ``m_s`` on a secondary spring/damper, a magnet module
    ``m_u`` with its electromagnet and gap controller, at a nominal gap.

    Built objects are checked: the voltage limit holds the weight (``R i_0 <= V_max``) and
    the closed loop, linearised, is stable; otherwise a :class:`GuidewayValueError` names
    the field (with the minimum needed, or the eigenvalues).

    Parameters
    ----------
    magnet, controller
        :class:`EmsMagnet`, :class:`EmsGapController`.
    nominal_gap_m
        ``g_0`` [m] (> 0).
    sprung_mass_kg, magnet_mass_kg
        ``m_s`` (the body mass this suspension carries) and ``m_u`` [kg].
    secondary_stiffness_n_per_m, secondary_damping_n_s_per_m
        ``K_s`` [N/m], ``B_s`` [N s/m].
    touchdown_clearance_m
        A gap at or below this [m] is a touchdown (default 0: contact).
    """

    magnet: EmsMagnet
    controller: EmsGapController
    nominal_gap_m: float
    sprung_mass_kg: float
    magnet_mass_kg: float
    secondary_stiffness_n_per_m: float
    secondary_damping_n_s_per_m: float
    touchdown_clearance_m: float = 0.0

    def __post_init__(self) -> None:
        _gap("nominal_gap_m", self.nominal_gap_m)
        check_positive("sprung_mass_kg", self.sprung_mass_kg)
        check_positive("magnet_mass_kg", self.magnet_mass_kg)
        check_positive("secondary_stiffness_n_per_m", self.secondary_stiffness_n_per_m)
        check_nonnegative("secondary_damping_n_s_per_m", self.secondary_damping_n_s_per_m)
        check_nonnegative("touchdown_clearance_m", self.touchdown_clearance_m)
        if self.touchdown_clearance_m >= self.nominal_gap_m:
            raise GuidewayValueError(
                "touchdown_clearance_m",
                self.touchdown_clearance_m,
                f"must be below nominal_gap_m = {self.nominal_gap_m:g} m",
            )
        v0 = self.steady_voltage_v
        if v0 > self.controller.voltage_limit_v:
            raise GuidewayValueError(
                "voltage_limit_v",
                self.controller.voltage_limit_v,
                f"cannot hold the weight: the steady voltage R i_0 = {v0:.6g} V is needed "
                f"(voltage_limit_v >= {v0:.6g} V)",
            )
        f_i, f_g = self.magnet.force_derivatives(self.steady_current_a, self.nominal_gap_m)
        k_min = -f_g / f_i
        if self.controller.gap_gain_a_per_m <= k_min:
            lin = self._linearise()
            raise GuidewayValueError(
                "gap_gain_a_per_m",
                self.controller.gap_gain_a_per_m,
                f"makes the loop unstable (the magnet's negative stiffness is not overcome): "
                f"must exceed {k_min:.6g} A/m; closed-loop eigenvalues "
                f"{_fmt_eigs(lin[2])}",
            )
        lin = self._linearise()
        if not np.all(lin[2].real < 0.0):
            raise GuidewayValueError(
                "controller",
                _fmt_gains(self.controller),
                "the gains make the closed loop unstable: eigenvalues "
                f"{_fmt_eigs(lin[2])} (all real parts must be negative)",
            )

    @property
    def weight_n(self) -> float:
        """``(m_s + m_u) g`` [N], the force the magnet carries."""
        return (self.sprung_mass_kg + self.magnet_mass_kg) * GRAVITY_M_S2

    @property
    def steady_current_a(self) -> float:
        """``i_0`` [A] with ``F(i_0, g_0)`` equal to the weight."""
        return self.magnet.current_for_force(self.weight_n, self.nominal_gap_m)

    @property
    def steady_voltage_v(self) -> float:
        """``R i_0`` [V]."""
        return self.magnet.resistance_ohm * self.steady_current_a

    @property
    def current_loop_gain_v_per_a(self) -> float:
        """``K_c = 2 pi f_c L(g_0)`` [V/A]."""
        return (
            2.0
            * math.pi
            * self.controller.current_bandwidth_hz
            * float(self.magnet.inductance_h(self.nominal_gap_m))
        )

    @classmethod
    def from_design(
        cls,
        design: SuspensionDesign,
        *,
        sprung_mass_kg: float,
        magnet: EmsMagnet,
        nominal_gap_m: float,
        current_bandwidth_hz: float = 1000.0,
        voltage_limit_v: float = 1000.0,
        touchdown_clearance_m: float = 0.0,
        integral_gain_a_per_m_s: float = 0.0,
    ) -> EmsSuspension:
        """Tune the gains so that the linearisation is the Model IV ``design`` (target
        ``f_u``, ``zeta_u``, ``zeta_a``; secondary ``f_s``, ``zeta_s`` as given); an
        integral gain, if given, is added unchanged (and checked for stability)."""
        if design.model is not SuspensionModel.IV:
            raise GuidewayValueError("model", str(design.model), "an EMS design is Model IV")
        phys = design.to_physical(sprung_mass_kg)
        g0 = _gap("nominal_gap_m", nominal_gap_m)
        weight = (sprung_mass_kg + phys.magnet_mass) * GRAVITY_M_S2
        i0 = magnet.current_for_force(weight, g0)
        f_i, f_g = magnet.force_derivatives(i0, g0)
        controller = EmsGapController(
            gap_gain_a_per_m=(phys.magnetic_stiffness - f_g) / f_i,
            gap_rate_gain_a_s_per_m=phys.magnetic_damping / f_i,
            velocity_gain_a_s_per_m=phys.absolute_damping / f_i,
            current_bandwidth_hz=current_bandwidth_hz,
            voltage_limit_v=voltage_limit_v,
            integral_gain_a_per_m_s=integral_gain_a_per_m_s,
        )
        return cls(
            magnet=magnet,
            controller=controller,
            nominal_gap_m=g0,
            sprung_mass_kg=sprung_mass_kg,
            magnet_mass_kg=phys.magnet_mass,
            secondary_stiffness_n_per_m=phys.secondary_stiffness,
            secondary_damping_n_s_per_m=phys.secondary_damping,
            touchdown_clearance_m=touchdown_clearance_m,
        )

    def equivalent_suspension(self) -> Suspension:
        """The equivalent Model IV elements (ideal current loop), SI values."""
        f_i, f_g = self.magnet.force_derivatives(self.steady_current_a, self.nominal_gap_m)
        c = self.controller
        return Suspension(
            model=SuspensionModel.IV,
            secondary_stiffness=self.secondary_stiffness_n_per_m,
            secondary_damping=self.secondary_damping_n_s_per_m,
            absolute_damping=f_i * c.velocity_gain_a_s_per_m,
            magnet_mass=self.magnet_mass_kg,
            magnetic_stiffness=f_i * c.gap_gain_a_per_m + f_g,
            magnetic_damping=f_i * c.gap_rate_gain_a_s_per_m,
        )

    def rhs_terms(
        self,
        z_u: float,
        v_u: float,
        current_a: float,
        z_g: float,
        v_g: float,
        gap_integral_m_s: float = 0.0,
        *,
        limit_voltage: bool = True,
    ) -> tuple[float, float, float, float]:
        """Nonlinear magnet terms: ``(gap [m], magnet force - weight [N], di/dt [A/s],
        voltage demand [V])`` at module deviation ``z_u``, velocity ``v_u``, current and
        guideway ``z_g``, ``dz_g/dt`` (deviations from the static equilibrium) and, with
        integral action, ``int (g - g_0) dt`` [m s]. ``limit_voltage=False`` applies the
        demand unclipped (the linearisation: the steady voltage is within the limit)."""
        g0 = self.nominal_gap_m
        gap = g0 + z_g - z_u
        gap_rate = v_g - v_u
        c = self.controller
        i0 = self.steady_current_a
        i_d = (
            i0
            + c.gap_gain_a_per_m * (gap - g0)
            + c.gap_rate_gain_a_s_per_m * gap_rate
            - c.velocity_gain_a_s_per_m * v_u
            + c.integral_gain_a_per_m_s * gap_integral_m_s
        )
        k = self.magnet.force_constant_n_m2_per_a2
        # below 5 % of g_0 the force is held at its 5 % value: the run stops at touchdown,
        # and a guideway step can put the gap past contact within one step
        g_safe = max(gap, 0.05 * g0)
        dl_dg = -2.0 * k / g_safe**2
        volts = (
            self.magnet.resistance_ohm * current_a
            + self.current_loop_gain_v_per_a * (i_d - current_a)
            + current_a * dl_dg * gap_rate
        )
        applied = min(max(volts, -c.voltage_limit_v), c.voltage_limit_v) if limit_voltage else volts
        di = (
            applied - self.magnet.resistance_ohm * current_a - current_a * dl_dg * gap_rate
        ) / float(self.magnet.inductance_h(g_safe))
        force = float(self.magnet.force(current_a, g_safe)) - self.weight_n
        return gap, force, di, volts

    def _rhs(
        self, x: npt.NDArray[np.float64], u: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        z_s, z_u, v_s, v_u, di0 = x[:5]
        integral = x[5] if x.size > 5 else 0.0
        i = self.steady_current_a + di0
        # unclipped: a finite-difference step must not reach the amplifier's limit (its
        # current-loop gain K_c can be large), the operating point is within it
        gap, f_mag, di, _ = self.rhs_terms(z_u, v_u, i, u[0], u[1], integral, limit_voltage=False)
        f_sec = self.secondary_stiffness_n_per_m * (
            z_u - z_s
        ) + self.secondary_damping_n_s_per_m * (v_u - v_s)
        out = [v_s, v_u, f_sec / self.sprung_mass_kg, (f_mag - f_sec) / self.magnet_mass_kg, di]
        if x.size > 5:
            out.append(gap - self.nominal_gap_m)
        return np.array(out)

    def _linearise(
        self,
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.complex128]]:
        # central differences of the nonlinear right-hand side: the linearisation *of the
        # model that is simulated*, not of the formulas above
        n = 6 if self.controller.integral_gain_a_per_m_s != 0.0 else 5
        x0, u0 = np.zeros(n), np.zeros(2)
        scales = np.array(
            [1e-7, 1e-7, 1e-6, 1e-6, 1e-5 * max(self.steady_current_a, 1.0), 1e-8][:n]
        )
        a = np.empty((n, n))
        for j in range(n):
            d = np.zeros(n)
            d[j] = scales[j]
            a[:, j] = (self._rhs(x0 + d, u0) - self._rhs(x0 - d, u0)) / (2 * scales[j])
        b = np.empty((n, 2))
        for j, h in enumerate((1e-7, 1e-6)):
            d = np.zeros(2)
            d[j] = h
            b[:, j] = (self._rhs(x0, u0 + d) - self._rhs(x0, u0 - d)) / (2 * h)
        return a, b, np.asarray(np.linalg.eigvals(a), dtype=complex)

    def linearise(self) -> EmsLinearisation:
        """The closed loop linearised about ``(g_0, i_0)`` with its equivalent Model IV."""
        a, b, eig = self._linearise()
        sus = self.equivalent_suspension()
        return EmsLinearisation(
            state_matrix=a,
            input_matrix=b,
            eigenvalues=eig,
            suspension=sus,
            design=sus.to_design(self.sprung_mass_kg),
        )


def _fmt_eigs(eig: npt.NDArray[np.complex128]) -> str:
    return "[" + ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in eig) + "] 1/s"


def _fmt_gains(c: EmsGapController) -> str:
    return (
        f"k_p={c.gap_gain_a_per_m:.6g} A/m, k_d={c.gap_rate_gain_a_s_per_m:.6g} A s/m, "
        f"k_v={c.velocity_gain_a_s_per_m:.6g} A s/m, f_c={c.current_bandwidth_hz:g} Hz"
        + (f", k_i={c.integral_gain_a_per_m_s:.6g} A/(m s)" if c.integral_gain_a_per_m_s else "")
    )


@dataclasses.dataclass(frozen=True, slots=True)
class EdsLinearisation:
    """EDS heave linearised at one speed: nominal gap, stiffness, damping, drag, and the
    equivalent Model II (no damping) or III suspension."""

    speed_m_per_s: float
    nominal_gap_m: float
    stiffness_n_per_m: float
    damping_n_s_per_m: float
    drag_n: float
    suspension: Suspension
    design: SuspensionDesign


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class EdsLevitation:
    """EDS lift and drag, image-force form [Reitz 1970]:
    ``F_lift = (C/h) v^2/(v^2 + w^2)``, ``F_drag = F_lift w / v``.

    Parameters
    ----------
    lift_constant_n_m
        ``C = mu0 I^2 l / (4 pi)`` [N m] (lift times height at high speed).
    characteristic_speed_m_per_s
        ``w = 2/(mu0 sigma d)`` [m/s] of the conducting sheet.
    field_wavelength_m
        ``lambda`` [m] of the coil's field along the track, for the eddy-current lag
        ``tau = lambda/(2 pi w)``; None: no lag (zero magnetic damping).
    """

    lift_constant_n_m: float
    characteristic_speed_m_per_s: float
    field_wavelength_m: float | None = None

    def __post_init__(self) -> None:
        check_positive("lift_constant_n_m", self.lift_constant_n_m)
        check_positive("characteristic_speed_m_per_s", self.characteristic_speed_m_per_s)
        if self.field_wavelength_m is not None:
            check_positive("field_wavelength_m", self.field_wavelength_m)

    @classmethod
    def for_gap(
        cls,
        *,
        weight_n: float,
        high_speed_gap_m: float,
        characteristic_speed_m_per_s: float,
        field_wavelength_m: float | None = None,
    ) -> EdsLevitation:
        """The levitation whose high-speed gap under ``weight_n`` is ``high_speed_gap_m``."""
        check_positive("weight_n", weight_n)
        h = _gap("high_speed_gap_m", high_speed_gap_m)
        return cls(
            lift_constant_n_m=weight_n * h,
            characteristic_speed_m_per_s=characteristic_speed_m_per_s,
            field_wavelength_m=field_wavelength_m,
        )

    def _speed_factor(self, v: npt.ArrayLike) -> npt.NDArray[np.float64]:
        v2 = np.asarray(v, dtype=float) ** 2
        return np.asarray(v2 / (v2 + self.characteristic_speed_m_per_s**2))

    def lift_n(self, gap_m: npt.ArrayLike, speed_m_per_s: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``F_lift`` [N] at height ``h`` [m] (> 0) and speed ``v``."""
        h = np.asarray(gap_m, dtype=float)
        if np.any(h <= 0.0):
            raise GuidewayValueError("gap_m", float(np.min(h)), "must be a positive gap (> 0)")
        return np.asarray(self.lift_constant_n_m / h * self._speed_factor(speed_m_per_s))

    def drag_n(self, gap_m: npt.ArrayLike, speed_m_per_s: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``F_drag = F_lift w / v`` [N] (speed > 0)."""
        v = np.asarray(speed_m_per_s, dtype=float)
        if np.any(v <= 0.0):
            raise GuidewayValueError("speed_m_per_s", float(np.min(v)), "must be positive")
        return np.asarray(self.lift_n(gap_m, v) * self.characteristic_speed_m_per_s / v)

    def nominal_gap_m(self, weight_n: float, speed_m_per_s: float) -> float:
        """``h_0 = C v^2 / ((v^2 + w^2) W)``: the height where the lift carries ``W``."""
        check_positive("weight_n", weight_n)
        check_positive("speed_m_per_s", speed_m_per_s)
        return float(self.lift_constant_n_m * self._speed_factor(speed_m_per_s) / weight_n)

    @property
    def lag_time_constant_s(self) -> float:
        """``tau = lambda / (2 pi w)`` [s] (0 without a wavelength)."""
        if self.field_wavelength_m is None:
            return 0.0
        return self.field_wavelength_m / (2.0 * math.pi * self.characteristic_speed_m_per_s)

    def linearise(
        self,
        *,
        speed_m_per_s: float,
        sprung_mass_kg: float,
        magnet_mass_kg: float,
        secondary_stiffness_n_per_m: float,
        secondary_damping_n_s_per_m: float,
        added_damping_n_s_per_m: float = 0.0,
    ) -> EdsLinearisation:
        """Heave stiffness ``K = F/h_0 = W/h_0`` and damping ``B = -K tau + B_added`` at
        ``speed``; the equivalent suspension is Model II when ``B = 0`` and Model III when
        ``B > 0``. Negative net damping (an unstable levitation) is refused, naming the
        speed and the added damping needed."""
        check_positive("sprung_mass_kg", sprung_mass_kg)
        check_positive("magnet_mass_kg", magnet_mass_kg)
        check_nonnegative("added_damping_n_s_per_m", added_damping_n_s_per_m)
        weight = (sprung_mass_kg + magnet_mass_kg) * GRAVITY_M_S2
        h0 = self.nominal_gap_m(weight, speed_m_per_s)
        k = weight / h0
        b = -k * self.lag_time_constant_s + added_damping_n_s_per_m
        if b < 0.0:
            raise GuidewayValueError(
                "added_damping_n_s_per_m",
                added_damping_n_s_per_m,
                f"the EDS damping at {speed_m_per_s:g} m/s is negative ({b:.6g} N s/m): "
                f"need added_damping_n_s_per_m >= {k * self.lag_time_constant_s:.6g}",
            )
        model = SuspensionModel.II if b == 0.0 else SuspensionModel.III
        sus = Suspension(
            model=model,
            secondary_stiffness=secondary_stiffness_n_per_m,
            secondary_damping=secondary_damping_n_s_per_m,
            absolute_damping=0.0,
            magnet_mass=magnet_mass_kg,
            magnetic_stiffness=k,
            magnetic_damping=b,
        )
        return EdsLinearisation(
            speed_m_per_s=float(speed_m_per_s),
            nominal_gap_m=h0,
            stiffness_n_per_m=k,
            damping_n_s_per_m=b,
            drag_n=float(self.drag_n(h0, speed_m_per_s)),
            suspension=sus,
            design=sus.to_design(sprung_mass_kg),
        )


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class EdsSuspension:
    """One EDS suspension: body share ``m_s`` on a secondary spring/damper and a magnet
    module ``m_u`` levitated by :class:`EdsLevitation` over the guideway, with an optional
    added (passive or active) damper ``B_add`` between module and guideway.

    The gap ``h`` is the module's height above the guideway (``h = h_0 + z_u - z_g``); the
    nominal gap ``h_0(v)`` depends on the speed. In time-domain runs the lift follows its
    quasi-static value with the eddy-current lag ``tau``:
    ``tau dF/dt = F_lift(h, v) - F`` (``F = F_lift`` when ``tau = 0``), and the module also
    feels ``B_add (dz_g/dt - dz_u/dt)``; linearised this is :meth:`EdsLevitation.linearise`.
    """

    levitation: EdsLevitation
    sprung_mass_kg: float
    magnet_mass_kg: float
    secondary_stiffness_n_per_m: float
    secondary_damping_n_s_per_m: float
    added_damping_n_s_per_m: float = 0.0
    touchdown_clearance_m: float = 0.0

    def __post_init__(self) -> None:
        check_positive("sprung_mass_kg", self.sprung_mass_kg)
        check_positive("magnet_mass_kg", self.magnet_mass_kg)
        check_positive("secondary_stiffness_n_per_m", self.secondary_stiffness_n_per_m)
        check_nonnegative("secondary_damping_n_s_per_m", self.secondary_damping_n_s_per_m)
        check_nonnegative("added_damping_n_s_per_m", self.added_damping_n_s_per_m)
        check_nonnegative("touchdown_clearance_m", self.touchdown_clearance_m)

    @property
    def weight_n(self) -> float:
        """``(m_s + m_u) g`` [N]."""
        return (self.sprung_mass_kg + self.magnet_mass_kg) * GRAVITY_M_S2

    def nominal_gap_m(self, speed_m_per_s: float) -> float:
        """``h_0(v)`` [m] where the lift carries the weight."""
        return self.levitation.nominal_gap_m(self.weight_n, speed_m_per_s)

    def linearise(self, speed_m_per_s: float) -> EdsLinearisation:
        """Model II/III equivalent at ``speed``; refuses a net negative damping (unstable)
        and a nominal gap at or below the touchdown clearance."""
        lin = self.levitation.linearise(
            speed_m_per_s=speed_m_per_s,
            sprung_mass_kg=self.sprung_mass_kg,
            magnet_mass_kg=self.magnet_mass_kg,
            secondary_stiffness_n_per_m=self.secondary_stiffness_n_per_m,
            secondary_damping_n_s_per_m=self.secondary_damping_n_s_per_m,
            added_damping_n_s_per_m=self.added_damping_n_s_per_m,
        )
        if lin.nominal_gap_m <= self.touchdown_clearance_m:
            raise GuidewayValueError(
                "speed_m_per_s",
                speed_m_per_s,
                f"the EDS gap at this speed ({lin.nominal_gap_m:.6g} m) is at or below the "
                f"touchdown clearance ({self.touchdown_clearance_m:g} m): the car does not "
                "lift off; run faster",
            )
        return lin

    @classmethod
    def from_design(
        cls,
        design: SuspensionDesign,
        *,
        sprung_mass_kg: float,
        characteristic_speed_m_per_s: float,
        field_wavelength_m: float | None = None,
        touchdown_clearance_m: float = 0.0,
    ) -> EdsSuspension:
        """The EDS suspension whose high-speed limit is the Model II/III ``design``: the
        high-speed gap ``h_inf = g / (2 pi f_u)^2`` [NMI92 eq. 2.1] sets the lift constant
        ``C = W h_inf``; Model III's ``zeta_u`` becomes the added damper (plus the lag's
        negative damping ``K tau`` at high speed, so the net high-speed damping is the
        design's)."""
        if design.model not in (SuspensionModel.II, SuspensionModel.III):
            raise GuidewayValueError("model", str(design.model), "an EDS design is Model II or III")
        phys = design.to_physical(sprung_mass_kg)
        weight = (sprung_mass_kg + phys.magnet_mass) * GRAVITY_M_S2
        assert design.f_u_hz is not None
        h_inf = GRAVITY_M_S2 / (2.0 * math.pi * design.f_u_hz) ** 2
        lev = EdsLevitation.for_gap(
            weight_n=weight,
            high_speed_gap_m=h_inf,
            characteristic_speed_m_per_s=characteristic_speed_m_per_s,
            field_wavelength_m=field_wavelength_m,
        )
        added = phys.magnetic_damping + (weight / h_inf) * lev.lag_time_constant_s
        return cls(
            levitation=lev,
            sprung_mass_kg=sprung_mass_kg,
            magnet_mass_kg=phys.magnet_mass,
            secondary_stiffness_n_per_m=phys.secondary_stiffness,
            secondary_damping_n_s_per_m=phys.secondary_damping,
            added_damping_n_s_per_m=added,
            touchdown_clearance_m=touchdown_clearance_m,
        )
