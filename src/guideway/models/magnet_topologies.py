"""EMS and EDS magnet suspensions as registered topologies (``model = "EMS"`` / ``"EDS"``).

Their parameters are the magnets' physics (:mod:`guideway.models.magnets`); their stamp is
the magnets' *linearisation about the operating point*, which has the structure of the
study's magnet module (body --(K_s, B_s)-- module ``m_u`` --(K_u, B_u)-- guideway, ``B_a``
on the module), so every linear solver (random, periodic, time-domain, coupled, moving
load) and every scenario command takes them:

* **EMS**: an electromagnet ``F = k (i/g)^2`` with its gap controller, tuned to the target
  ``f_u_hz``, ``zeta_u``, ``zeta_a``
  (:meth:`~guideway.models.magnets.EmsSuspension.from_design`) or given by its gains
  (:data:`EMS_GAINS`), and checked for the weight it carries: the steady voltage
  ``R i_0`` within ``voltage_limit_v`` (else refused with the minimum), the closed loop
  with its finite current loop stable (else refused with its eigenvalues), a saturated
  magnet able to carry the weight. Linearised with an ideal current loop this is
  Model IV: ``K_u = F_i k_p + F_g``, ``B_u = F_i k_d``, ``B_a = F_i k_v``
  (:meth:`~guideway.models.magnets.EmsSuspension.equivalent_suspension`).
* **EDS**: image-force levitation ``F = (C/h) v^2/(v^2 + w^2)`` at ``design_speed_m_per_s``:
  nominal gap ``h_0 = C v^2/((v^2 + w^2) W)``, heave stiffness ``K_u = W/h_0`` (so
  ``f_u = (1/2 pi) sqrt(g/h_0)`` [NMI92 eq. 2.1]) and damping ``B_u = -K_u tau + B_add``
  (eddy-current lag ``tau = lambda/(2 pi w)``): Model II when ``B_u = 0``, else Model III
  (:meth:`~guideway.models.magnets.EdsSuspension.linearise`). A speed at which the car
  does not lift off (``h_0`` at or below ``touchdown_clearance_m``) or at which the
  levitation is negatively damped is refused.

Which values are totals. Like the springs and dampers of Models I-IV, a design describes
*all* the suspensions of a car together: the force constant ``k`` and leakage inductance
of EMS, and the lift constant ``C`` and added damping of EDS, are the sums over the car's
magnets (``n`` identical magnets: ``n`` times one magnet's); the gap, resistance, voltage
limit, current bandwidth, saturation, gains, characteristic speed, field wavelength, speed
and clearance are each magnet's (:attr:`Topology.intensive_elements`: a share keeps them).
With ``n`` magnets each carrying ``1/n`` of the weight at the same current this is exact:
``i_0 = g_0 sqrt(W/k)`` and ``h_0`` are those of one magnet, and the linearised elements
are ``n`` times one magnet's -- so the checks made for the total are each magnet's checks,
and :meth:`~guideway.models.vehicle.Car.with_equal_shares` gives every suspension one
magnet's linearisation. For a one-suspension (heave) car the values are the magnet's own.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from types import MappingProxyType

from guideway.errors import GuidewayValueError
from guideway.models.magnets import (
    GRAVITY_M_S2,
    EdsLevitation,
    EdsSuspension,
    EmsGapController,
    EmsMagnet,
    EmsSuspension,
)
from guideway.models.suspension import SuspensionDesign
from guideway.models.topologies import (
    B_A,
    B_S,
    B_U,
    F_S,
    F_U,
    K_S,
    K_U,
    M_U,
    MASS_RATIO,
    ZETA_A,
    ZETA_S,
    ZETA_U,
    FloatArray,
    MountNodes,
    Parameter,
    Stamp,
    Topology,
    lookup,
    register,
)

__all__ = ["EDS_PARAMETERS", "EMS_GAINS", "EMS_PARAMETERS", "EdsTopology", "EmsTopology"]

# ---- EMS: the electromagnet and its amplifier (docs/magnets.md) ------------------------------

EMS_PARAMETERS = (
    Parameter(
        "force_constant_n_m2_per_a2", "N m^2/A^2",
        "k of F = k (i/g)^2 (the car's magnets together: the sum of their k)", required=True,
        high=1e6, typical=(0.01, 0.1),
    ),
    Parameter(
        "resistance_ohm", "ohm", "coil resistance R of each magnet", required=True, high=1e6,
        typical=(0.1, 1.0),
    ),
    Parameter(
        "nominal_gap_m", "m", "operating gap g_0 of each magnet", required=True, high=1.0,
        typical=(0.008, 0.015),
    ),
    Parameter(
        "voltage_limit_v", "V", "amplifier limit |V| <= V_max of each magnet", required=True,
        high=1e6, typical=(1000.0, 2000.0),
    ),
    Parameter(
        "current_bandwidth_hz", "Hz", "bandwidth f_c of the inner current loop",
        default=1000.0, high=1e5, typical=(3000.0, 10000.0),
    ),
    Parameter(
        "leakage_inductance_h", "H", "gap-independent inductance (the car's magnets together)",
        "nonnegative", default=0.0, high=1e3, typical=(0.0, 0.01),
    ),
    Parameter(
        "saturation_current_per_gap_a_per_m", "A/m",
        "x_sat of F = k x_sat^2 tanh^2((i/g)/x_sat) (0: no saturation)", "nonnegative",
        default=0.0, high=1e9, typical=(1e5, 1e6),
    ),
)  # fmt: skip
_EMS_TOTALS = frozenset({"force_constant_n_m2_per_a2", "leakage_inductance_h"})
#: the gap controller given by its gains instead of its targets (``gap_gain_a_per_m`` > 0);
#: each magnet's (the same current in every magnet). The typical designs are tuned to
#: targets (typical range 0).
EMS_GAINS = (
    Parameter(
        "gap_gain_a_per_m", "A/m", "k_p of i_d = i_0 + k_p (g - g_0) + ... (0: tuned to f_u_hz)",
        "nonnegative", default=0.0, high=1e9, typical=(0.0, 0.0),
    ),
    Parameter(
        "gap_rate_gain_a_s_per_m", "A s/m", "k_d, on the gap rate (with gap_gain_a_per_m)",
        "nonnegative", default=0.0, high=1e9, typical=(0.0, 0.0),
    ),
    Parameter(
        "velocity_gain_a_s_per_m", "A s/m",
        "k_v, on the magnet's absolute velocity (with gap_gain_a_per_m)", "nonnegative",
        default=0.0, high=1e9, typical=(0.0, 0.0),
    ),
)  # fmt: skip

# ---- EDS: coil over a conducting guideway ----------------------------------------------------

EDS_PARAMETERS = (
    Parameter(
        "lift_constant_n_m", "N m",
        "C of F_lift = (C/h) v^2/(v^2 + w^2) (the car's magnets together)", required=True,
        high=1e9, typical=(7e3, 4e4),
    ),
    Parameter(
        "characteristic_speed_m_per_s", "m/s", "w = 2/(mu0 sigma d) of the conducting sheet",
        required=True, high=1000.0, typical=(5.0, 20.0),
    ),
    Parameter(
        "design_speed_m_per_s", "m/s",
        "speed v of the linearisation (a scenario file: the operation speed)", required=True,
        high=1000.0, typical=(80.0, 150.0),
    ),
    Parameter(
        "field_wavelength_m", "m",
        "field wavelength lambda of the eddy-current lag tau = lambda/(2 pi w) (0: no lag)",
        "nonnegative", default=0.0, high=100.0, typical=(0.0, 0.01),
    ),
    Parameter(
        "added_damping_ratio", "-",
        "added damper B_add (module to guideway) / (2 sqrt(K_u m_u)) at the design speed",
        "ratio", default=0.0, typical=(0.1, 1.0),
    ),
    Parameter(
        "touchdown_clearance_m", "m", "a nominal gap at or below it does not lift off",
        "nonnegative", default=0.0, high=1.0, typical=(0.0, 1e-4),
    ),
)  # fmt: skip
_EDS_TOTALS = frozenset({"lift_constant_n_m"})

#: the model's field names in EDS errors -> this design's parameters
_EDS_FIELDS = MappingProxyType(
    {"speed_m_per_s": "design_speed_m_per_s", "added_damping_n_s_per_m": "added_damping_ratio"}
)

_MODULE_ELEMENTS = (K_S, B_S, B_A, M_U, K_U, B_U)


def _renamed(exc: GuidewayValueError, names: Mapping[str, str]) -> GuidewayValueError:
    """``exc`` with its field named as this topology's parameter."""
    return GuidewayValueError(names.get(exc.field, exc.field), exc.value, exc.allowed, exc.hint)


class _MagnetTopology(Topology):
    """What EMS and EDS share: the magnet-module stamp of their linearised elements (the
    physics parameters ride along as elements, so a physical suspension converts back)."""

    dofs = ("module",)
    _physics: tuple[Parameter, ...]

    @property
    def structure(self) -> object:
        return "magnet module"  # the stamp of Models II-IV: a batch may mix them

    @property
    def stamp_elements(self) -> tuple[str, ...]:
        return tuple(p.name for p in (*_MODULE_ELEMENTS, *self._physics))

    def _physics_values(self, values: Mapping[str, float | None]) -> dict[str, float]:
        return {p.name: float(values.get(p.name) or 0.0) for p in self._physics}

    def stamp(self, s: Stamp, nodes: MountNodes, e: Mapping[str, FloatArray]) -> None:
        # the linearisation is the magnet module's: stamped by Model IV's own stamp
        lookup("IV").stamp(s, nodes, e)


def _secondary(design: Mapping[str, float | None], sprung_mass: float) -> dict[str, float]:
    """``K_s``, ``B_s`` and ``m_u`` of the magnet module's design values (as Models II-IV)."""
    ratio = float(design["mass_ratio"] or 0.0)
    k_s = (2.0 * math.pi * float(design["f_s_hz"] or 0.0)) ** 2 * sprung_mass
    zeta_s = float(design.get("zeta_s") or 0.0)
    return {
        "magnet_mass": ratio / (1.0 - ratio) * sprung_mass,
        "secondary_stiffness": k_s,
        "secondary_damping": 2.0 * zeta_s * math.sqrt(k_s * sprung_mass),
    }


#: EMS's ``f_u_hz``: the target of the tuning, unset when the gains are given
_F_U_TARGET = dataclasses.replace(
    F_U, required=False, doc="target magnetic frequency (unset when gap_gain_a_per_m is given)"
)
_GAINS = EMS_GAINS[0].name


class EmsTopology(_MagnetTopology):
    """EMS electromagnet with gap control, linearised to Model IV (see the module doc).

    The controller is given either by the targets it is tuned to (``f_u_hz``, ``zeta_u``,
    ``zeta_a``; :meth:`~guideway.models.magnets.EmsSuspension.from_design`) or by its
    gains (``gap_gain_a_per_m`` > 0, with ``gap_rate_gain_a_s_per_m`` and
    ``velocity_gain_a_s_per_m``; then ``f_u_hz`` is unset and the ratios 0): the
    linearisation ``K_u = F_i k_p + F_g`` then depends on the magnet and its gap.
    """

    name = "EMS"
    _physics = (*EMS_PARAMETERS, *EMS_GAINS)
    design_parameters = (
        F_S, ZETA_S, ZETA_A, _F_U_TARGET, ZETA_U, MASS_RATIO, *EMS_PARAMETERS, *EMS_GAINS,
    )  # fmt: skip
    element_parameters = (*_MODULE_ELEMENTS, *EMS_PARAMETERS, *EMS_GAINS)
    intensive_elements = frozenset(p.name for p in (*EMS_PARAMETERS, *EMS_GAINS)) - _EMS_TOTALS

    def check_design(self, values: Mapping[str, float | None]) -> None:
        """Targets or gains, not both (and one of them)."""
        if float(values.get(_GAINS) or 0.0) > 0.0:
            if values.get("f_u_hz") is not None:
                raise GuidewayValueError(
                    "f_u_hz", values["f_u_hz"],
                    f"must be unset when the gains are given ({_GAINS} > 0): they set it",
                )  # fmt: skip
            for name, gain in (("zeta_u", EMS_GAINS[1]), ("zeta_a", EMS_GAINS[2])):
                if values.get(name):
                    raise GuidewayValueError(
                        name, values[name], f"must be 0 when the gains are given (use {gain.name})"
                    )
            return
        if values.get("f_u_hz") is None:
            raise GuidewayValueError(
                "f_u_hz", None, f"is required for Model EMS (the target), unless {_GAINS} is given"
            )
        for gain in EMS_GAINS[1:]:
            if values.get(gain.name):
                raise GuidewayValueError(
                    gain.name, values[gain.name], f"is used with {_GAINS} (> 0) only"
                )

    def magnet_suspension(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> EmsSuspension:
        """The :class:`~guideway.models.magnets.EmsSuspension` of ``design`` carrying a
        body of ``sprung_mass`` [kg], tuned (or with the given gains) and checked (errors
        name this design's parameters)."""
        p = self._physics_values(design)
        try:
            magnet = EmsMagnet(
                force_constant_n_m2_per_a2=p["force_constant_n_m2_per_a2"],
                resistance_ohm=p["resistance_ohm"],
                leakage_inductance_h=p["leakage_inductance_h"],
                saturation_current_per_gap_a_per_m=p["saturation_current_per_gap_a_per_m"] or None,
            )
            if p[_GAINS] > 0.0:
                return self._with_gains(p, magnet, design, sprung_mass)
            target = SuspensionDesign.from_parameters(
                "IV", {q.name: design.get(q.name) for q in lookup("IV").design_parameters}
            )
            return EmsSuspension.from_design(
                target, sprung_mass_kg=sprung_mass, magnet=magnet,
                nominal_gap_m=p["nominal_gap_m"], current_bandwidth_hz=p["current_bandwidth_hz"],
                voltage_limit_v=p["voltage_limit_v"],
            )  # fmt: skip
        except GuidewayValueError as exc:
            names = {"controller": "current_bandwidth_hz", "gap_gain_a_per_m": "f_u_hz"}
            raise _renamed(exc, {} if p[_GAINS] > 0.0 else names) from None

    @staticmethod
    def _with_gains(
        p: Mapping[str, float],
        magnet: EmsMagnet,
        design: Mapping[str, float | None],
        sprung_mass: float,
    ) -> EmsSuspension:
        secondary = _secondary(design, sprung_mass)
        controller = EmsGapController(
            gap_gain_a_per_m=p["gap_gain_a_per_m"],
            gap_rate_gain_a_s_per_m=p["gap_rate_gain_a_s_per_m"],
            velocity_gain_a_s_per_m=p["velocity_gain_a_s_per_m"],
            current_bandwidth_hz=p["current_bandwidth_hz"],
            voltage_limit_v=p["voltage_limit_v"],
        )
        return EmsSuspension(
            magnet=magnet, controller=controller, nominal_gap_m=p["nominal_gap_m"],
            sprung_mass_kg=sprung_mass, magnet_mass_kg=secondary["magnet_mass"],
            secondary_stiffness_n_per_m=secondary["secondary_stiffness"],
            secondary_damping_n_s_per_m=secondary["secondary_damping"],
        )  # fmt: skip

    def to_physical(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> dict[str, float]:
        linear = self.magnet_suspension(design, sprung_mass).equivalent_suspension()
        return {**linear.parameters(), **self._physics_values(design)}

    def to_design(self, elements: Mapping[str, float], sprung_mass: float) -> dict[str, float]:
        module = lookup("IV").to_design(elements, sprung_mass)
        if elements.get(_GAINS, 0.0) > 0.0:  # the gains set f_u, zeta_u, zeta_a
            module = {k: v for k, v in module.items() if k != "f_u_hz"}
            module.update(zeta_u=0.0, zeta_a=0.0)
        return {**module, **self._physics_values(elements)}


class EdsTopology(_MagnetTopology):
    """EDS levitation at a design speed, linearised to Model II/III (see the module doc)."""

    name = "EDS"
    _physics = EDS_PARAMETERS
    design_parameters = (F_S, ZETA_S, MASS_RATIO, *EDS_PARAMETERS)
    element_parameters = (K_S, B_S, M_U, K_U, B_U, *EDS_PARAMETERS)
    intensive_elements = frozenset(p.name for p in EDS_PARAMETERS) - _EDS_TOTALS
    speed_parameter = "design_speed_m_per_s"
    absent_reasons: Mapping[str, str] = MappingProxyType(
        {
            "f_u_hz": " (the levitation sets it: f_u = sqrt(g/h_0)/(2 pi))",
            "zeta_u": " (the levitation sets it: lag and added_damping_n_s_per_m)",
            "zeta_a": " (EDS has no absolute damper)",
            "absolute_damping": " (EDS has no absolute damper)",
        }
    )

    def magnet_suspension(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> EdsSuspension:
        """The :class:`~guideway.models.magnets.EdsSuspension` of ``design`` carrying a
        body of ``sprung_mass`` [kg] (errors name this design's parameters)."""
        p = self._physics_values(design)
        secondary = _secondary(design, sprung_mass)
        try:
            levitation = EdsLevitation(
                lift_constant_n_m=p["lift_constant_n_m"],
                characteristic_speed_m_per_s=p["characteristic_speed_m_per_s"],
                field_wavelength_m=p["field_wavelength_m"] or None,
            )
            weight = (sprung_mass + secondary["magnet_mass"]) * GRAVITY_M_S2
            h0 = levitation.nominal_gap_m(weight, p["design_speed_m_per_s"])
            added = (
                2.0 * p["added_damping_ratio"] * math.sqrt(weight / h0 * secondary["magnet_mass"])
            )
            return EdsSuspension(
                levitation=levitation, sprung_mass_kg=sprung_mass,
                magnet_mass_kg=secondary["magnet_mass"],
                secondary_stiffness_n_per_m=secondary["secondary_stiffness"],
                secondary_damping_n_s_per_m=secondary["secondary_damping"],
                added_damping_n_s_per_m=added, touchdown_clearance_m=p["touchdown_clearance_m"],
            )  # fmt: skip
        except GuidewayValueError as exc:
            raise _renamed(exc, _EDS_FIELDS) from None

    def to_physical(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> dict[str, float]:
        eds = self.magnet_suspension(design, sprung_mass)
        p = self._physics_values(design)
        speed = p["design_speed_m_per_s"]
        k_u = eds.weight_n / eds.nominal_gap_m(speed)
        lag = k_u * eds.levitation.lag_time_constant_s  # the lag's negative damping K_u tau
        needed = lag / (2.0 * math.sqrt(k_u * eds.magnet_mass_kg))
        if eds.added_damping_n_s_per_m < lag:
            raise GuidewayValueError(
                "design_speed_m_per_s", speed,
                f"the EDS levitation is negatively damped at this speed (the eddy-current lag "
                f"gives -K_u tau = {-lag:.6g} N s/m): need added_damping_ratio >= "
                f"{needed:.6g} (it is {p['added_damping_ratio']:g}), or a higher speed",
            )  # fmt: skip
        try:
            linear = eds.linearise(speed).suspension
        except GuidewayValueError as exc:
            raise _renamed(exc, _EDS_FIELDS) from None
        own = {p.name for p in self.element_parameters}
        elements = {k: v for k, v in linear.parameters().items() if k in own}
        elements["magnetic_damping"] = linear.magnetic_damping  # (0 for a Model II equivalent)
        return {**elements, **self._physics_values(design)}

    def to_design(self, elements: Mapping[str, float], sprung_mass: float) -> dict[str, float]:
        module = lookup("III").to_design(elements, sprung_mass)
        return {
            **{k: module[k] for k in ("f_s_hz", "zeta_s", "mass_ratio")},
            **self._physics_values(elements),
        }


EMS = register(EmsTopology())
EDS = register(EdsTopology())
