"""Suspension topologies as units, and their registry.

A :class:`Topology` is everything that is particular to one suspension model: the
parameters it has (in the design view of frequencies and ratios, and the physical view of
SI elements), their validation, the conversion between the two views, its *stamp* (the
elements it adds to the mass, damping, stiffness and input matrices of
:func:`guideway.models.equations.assemble`) and the nodes its output rows are read at.
Models I-IV of [NMI92 Table 2.1] are the four built-in topologies; a new one is a subclass
of :class:`Topology` given to :func:`register` -- the scenario schema, the property tests
and every solver then take it without further changes (docs/architecture.md, "How to add
a suspension model").

Stamps work on *nodes*: a point of the car body, an internal degree of freedom of the
suspension (such as a magnet module), the guideway under the suspension, or the inertial
frame. Two-terminal elements connect two nodes; with ``d = x_a - x_b`` their relative
displacement (a linear form in the car's coordinates ``q`` and the guideway input ``u``)::

    spring   k:  V = k d^2 / 2          damper   c:  D = c d'^2 / 2
    inerter  b:  T = b d'^2 / 2         mass     m:  T = m x_a'^2 / 2

which gives ``M q'' + C q' + K q = K_g u + C_g u'`` (docs/models.md §3). An inerter or a
mass may not touch the guideway (that would need the guideway's acceleration as input).
Every value is an array over the batch of designs (leading ``design`` axis).
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Literal

import numpy as np
import numpy.typing as npt

from guideway.errors import (
    GuidewayValueError,
    check_in_range,
    check_nonnegative,
    check_positive,
)

__all__ = [
    "INERTIAL",
    "MAX_DAMPING_RATIO",
    "SUSPENSION_OUTPUTS",
    "MountNodes",
    "Node",
    "OutputRow",
    "Parameter",
    "Stamp",
    "Topology",
    "lookup",
    "register",
    "registered",
    "unregister",
]

FloatArray = npt.NDArray[np.float64]

#: Largest damping ratio accepted (beyond it the "ratio" no longer describes a design).
MAX_DAMPING_RATIO = 10.0

Kind = Literal["positive", "nonnegative", "ratio", "fraction"]


@dataclasses.dataclass(frozen=True, slots=True)
class Parameter:
    """One parameter of a topology.

    ``kind`` fixes the check: ``positive`` (> 0), ``nonnegative`` (>= 0), ``ratio`` (a
    damping ratio, in [0, :data:`MAX_DAMPING_RATIO`]) or ``fraction`` (in (0, 1)).
    ``default`` is the value when not given (None: unset); a ``required`` parameter must
    be given. ``high`` is the largest plausible value a scenario file may give (None: no
    bound beyond the kind's). ``typical`` is a range of usual designs (examples and the
    property tests draw from it; None: by kind, see :meth:`typical_range`).
    """

    name: str
    unit: str
    doc: str
    kind: Kind = "positive"
    default: float | None = 0.0
    required: bool = False
    high: float | None = None
    typical: tuple[float, float] | None = None

    def typical_range(self) -> tuple[float, float]:
        """:attr:`typical`, else by kind: ratios 0.05-1, fractions 0.05-0.5, others 0.1-10."""
        if self.typical is not None:
            return self.typical
        return {"ratio": (0.05, 1.0), "fraction": (0.05, 0.5)}.get(self.kind, (0.1, 10.0))

    def check(self, value: float | None, model: str) -> float | None:
        """The value checked by its kind (``value`` None: required or unset)."""
        if value is None:
            if self.required:
                raise GuidewayValueError(self.name, None, f"is required for Model {model}")
            return None
        checked = _CHECKS[self.kind](self.name, value)
        if self.kind == "fraction" and checked >= 1.0:
            raise GuidewayValueError(self.name, value, "must be in (0, 1)")
        return checked


_CHECKS = {
    "positive": check_positive,
    "nonnegative": check_nonnegative,
    "ratio": lambda name, v: check_in_range(name, v, 0.0, MAX_DAMPING_RATIO),
    "fraction": lambda name, v: check_in_range(name, v, 0.0, 1.0, low_open=True),
}


@dataclasses.dataclass(frozen=True, slots=True)
class Node:
    """A node of a stamp: ``q`` (n,) the car coordinates' weights of its displacement,
    ``input`` the guideway input it sits on (None: not on the guideway)."""

    q: FloatArray | None = None
    input: int | None = None


#: the inertial frame (absolute, "sky-hook" elements)
INERTIAL = Node()


@dataclasses.dataclass(frozen=True, slots=True)
class MountNodes:
    """The nodes of one suspension: the body point above it, the guideway under it, its
    internal degrees of freedom by name (the topology's :attr:`Topology.dofs`)."""

    body: Node
    guideway: Node
    dofs: Mapping[str, Node]


class Stamp:
    """The matrices of equations (1) of :mod:`guideway.models.equations` being built for a
    batch of ``batch`` designs with ``n`` coordinates and ``m`` guideway inputs."""

    def __init__(self, batch: int, n: int, m: int) -> None:
        self.mass = np.zeros((batch, n, n))
        self.damping = np.zeros((batch, n, n))
        self.stiffness = np.zeros((batch, n, n))
        self.absolute_damping = np.zeros((batch, n, n))
        self.input_stiffness = np.zeros((batch, n, m))
        self.input_damping = np.zeros((batch, n, m))
        self.input_self_stiffness = np.zeros((batch, m))
        self.input_self_damping = np.zeros((batch, m))
        self.translation = np.zeros(n)
        self._n = n

    def _vector(self, node: Node) -> FloatArray:
        return np.zeros(self._n) if node.q is None else node.q

    def connect(
        self, kind: Literal["stiffness", "damping", "mass"], a: Node, b: Node, value: FloatArray
    ) -> None:
        """A two-terminal element of ``value`` (B,) between nodes ``a`` and ``b``."""
        r = self._vector(a) - self._vector(b)
        v = np.asarray(value, dtype=float)
        getattr(self, kind)[...] += v[:, None, None] * np.outer(r, r)[None]
        if _inertial(a) or _inertial(b):
            if kind != "damping":
                raise GuidewayValueError(kind, "inertial", "only a damper may act on the frame")
            self.absolute_damping += v[:, None, None] * np.outer(r, r)[None]
        inputs = [(node.input, sign) for node, sign in ((a, 1.0), (b, -1.0))]
        inputs = [(j, s) for j, s in inputs if j is not None]
        if not inputs:
            return
        if kind == "mass" or len(inputs) > 1:
            raise GuidewayValueError(
                kind, "guideway", "an inerter or mass cannot act on the guideway, and an "
                "element cannot join two guideway points",
            )  # fmt: skip
        j, s = inputs[0]
        to_input, to_self = (
            (self.input_stiffness, self.input_self_stiffness)
            if kind == "stiffness"
            else (self.input_damping, self.input_self_damping)
        )
        to_input[:, :, j] -= s * v[:, None] * r[None]
        to_self[:, j] += v

    def spring(self, a: Node, b: Node, k: FloatArray) -> None:
        """A spring of stiffness ``k`` [N/m] between ``a`` and ``b``."""
        self.connect("stiffness", a, b, k)

    def damper(self, a: Node, b: Node, c: FloatArray) -> None:
        """A damper ``c`` [N s/m] between ``a`` and ``b`` (``b`` :data:`INERTIAL`: absolute)."""
        self.connect("damping", a, b, c)

    def inerter(self, a: Node, b: Node, inertance: FloatArray) -> None:
        """An inerter of ``inertance`` [kg] between two nodes off the guideway."""
        self.connect("mass", a, b, inertance)

    def point_mass(self, a: Node, m: FloatArray) -> None:
        """A mass ``m`` [kg] moving with node ``a`` (off the guideway)."""
        if a.input is not None or a.q is None:
            raise GuidewayValueError("mass", "guideway", "a mass must move with the car")
        v = np.asarray(m, dtype=float)
        self.mass += v[:, None, None] * np.outer(a.q, a.q)[None]


def _inertial(node: Node) -> bool:
    return node.q is None and node.input is None


class Topology(abc.ABC):
    """One suspension model: parameters, validation, conversions, stamp, output nodes.

    Subclasses set :attr:`name`, :attr:`design_parameters`, :attr:`element_parameters`
    and :attr:`dofs`, and implement :meth:`to_physical`, :meth:`to_design` and
    :meth:`stamp`. Parameters named like the fields of
    :class:`~guideway.models.suspension.SuspensionDesign` / ``Suspension`` are those
    fields; others are carried in their ``extra`` mapping.
    """

    #: the model's name (``model = "..."`` in a scenario file)
    name: str
    #: frequency / ratio parameters (:class:`~guideway.models.suspension.SuspensionDesign`)
    design_parameters: tuple[Parameter, ...]
    #: physical SI elements (:class:`~guideway.models.suspension.Suspension`), per suspension
    element_parameters: tuple[Parameter, ...]
    #: internal degrees of freedom of one suspension (labels ``car0.<dof>.s1``)
    dofs: tuple[str, ...] = ()
    #: True if the magnets ride on the car body (Model I): the point output quirk applies
    magnets_on_body: bool = False
    #: why a parameter of the family's fields is absent (completes "must be 0 for Model X")
    absent_reasons: Mapping[str, str] = MappingProxyType({})
    #: elements that are each suspension's own, not a share of a total (a magnet's gap,
    #: resistance...): :meth:`Suspension.share` and :class:`CarBatch` keep them undivided
    intensive_elements: frozenset[str] = frozenset()
    #: the design parameter that is the speed of a speed-dependent linearisation (EDS); a
    #: scenario file sets it to the operation speed (None: the model does not depend on it)
    speed_parameter: str | None = None

    @property
    def structure(self) -> object:
        """Topologies with equal structure share one stamp, so a batch may mix them."""
        return self.name

    @property
    def stamp_elements(self) -> tuple[str, ...]:
        """The elements :meth:`stamp` reads, in order."""
        return tuple(p.name for p in self.element_parameters)

    def check_design(self, values: Mapping[str, float | None]) -> None:  # noqa: B027
        """Rules across design parameters (raise ``GuidewayValueError``); each parameter's
        own check (by its kind, required or not) is done before. None by default."""

    def check_elements(self, values: Mapping[str, float]) -> None:  # noqa: B027
        """Rules across physical elements, as :meth:`check_design`. None by default."""

    def absent(self, name: str, value: object) -> GuidewayValueError:
        """The error for a parameter this model does not have, given a value."""
        unset = "unset" if value is not None and name in ("f_u_hz", "mass_ratio") else "0"
        return GuidewayValueError(
            name, value, f"must be {unset} for Model {self.name}{self.absent_reasons.get(name, '')}"
        )

    @abc.abstractmethod
    def to_physical(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> dict[str, float]:
        """Elements of the whole suspension for a body of ``sprung_mass`` [kg]."""

    @abc.abstractmethod
    def to_design(self, elements: Mapping[str, float], sprung_mass: float) -> dict[str, float]:
        """Design values (the inverse of :meth:`to_physical`)."""

    def sprung_fraction(self, design: Mapping[str, float | None]) -> float:
        """``m_s / (m_s + unsprung)``: the body's share of a total mass."""
        return 1.0 - (design.get("mass_ratio") or 0.0)

    def unsprung_mass(self, elements: Mapping[str, float]) -> float:
        """Mass [kg] the suspension carries besides the body (counted in a car's weight)."""
        return float(elements.get("magnet_mass", 0.0))

    @abc.abstractmethod
    def stamp(self, s: Stamp, nodes: MountNodes, e: Mapping[str, FloatArray]) -> None:
        """Add the elements ``e`` (name -> (B,) values) of one suspension to ``s``."""

    def contact(self, nodes: MountNodes) -> Node:
        """The node facing the guideway (its gap and ``module_acceleration`` outputs)."""
        return nodes.dofs[self.dofs[-1]] if self.dofs else nodes.body

    def below_body(self, nodes: MountNodes) -> Node:
        """The node under the body (the ``stroke`` output is body minus this node)."""
        return nodes.dofs[self.dofs[0]] if self.dofs else nodes.guideway

    def outputs(self, nodes: MountNodes) -> dict[str, OutputRow]:
        """This suspension's output rows, one per :data:`SUSPENSION_OUTPUTS` quantity: by
        default ``gap`` = contact - guideway, ``stroke`` = body - the node under it,
        ``module_acceleration`` = the contact node's acceleration."""
        contact = self.contact(nodes)
        return {
            "gap": OutputRow(contact, nodes.guideway),
            "stroke": OutputRow(nodes.body, self.below_body(nodes)),
            "module_acceleration": OutputRow(contact, INERTIAL, derivative=2),
        }


#: the per-suspension output quantities every topology reports (rows in this order)
SUSPENSION_OUTPUTS = ("gap", "stroke", "module_acceleration")


@dataclasses.dataclass(frozen=True, slots=True)
class OutputRow:
    """An output ``d^k/dt^k (x_a - x_b)``, ``k`` = ``derivative`` (0: displacement, 2:
    acceleration; an acceleration may not involve the guideway)."""

    a: Node
    b: Node
    derivative: Literal[0, 2] = 0


_REGISTRY: dict[str, Topology] = {}


def register(topology: Topology, *, replace: bool = False) -> Topology:
    """Make ``topology`` available by its name (to cars, assembly, scenario files)."""
    if not isinstance(topology, Topology):
        raise GuidewayValueError("topology", topology, "must be a guideway Topology instance")
    name = topology.name
    if not isinstance(name, str) or not name.strip():
        raise GuidewayValueError("topology.name", name, "must be a non-empty string")
    if name in _REGISTRY and not replace:
        raise GuidewayValueError(
            "topology.name", name, "is already registered (pass replace=True to replace it)"
        )
    _check_consistent(topology)
    _REGISTRY[name] = topology
    return topology


def _check_consistent(topology: Topology) -> None:
    """Parameters of the same name must mean the same in every topology (one schema)."""
    for other in _REGISTRY.values():
        if other.name == topology.name:
            continue
        mine = {p.name: p for p in (*topology.design_parameters, *topology.element_parameters)}
        for p in (*other.design_parameters, *other.element_parameters):
            q = mine.get(p.name)
            if q is not None and (q.unit, q.kind, q.high) != (p.unit, p.kind, p.high):
                raise GuidewayValueError(
                    f"{topology.name}.{p.name}",
                    (q.unit, q.kind, q.high),
                    f"must have the unit, kind and bound of Model {other.name}'s {p.name} "
                    f"{(p.unit, p.kind, p.high)}",
                )


def unregister(name: str) -> None:
    """Remove a registered topology (the built-in Models I-IV cannot be removed)."""
    if name in _BUILT_IN:
        raise GuidewayValueError("name", name, "is a built-in model and cannot be removed")
    if name not in _REGISTRY:
        raise GuidewayValueError("name", name, f"is not registered; registered: {registered()}")
    del _REGISTRY[name]


def registered() -> tuple[str, ...]:
    """Names of the registered topologies, in registration order."""
    return tuple(_REGISTRY)


def lookup(name: object, field: str = "model") -> Topology:
    """The topology registered as ``name`` (Models I-IV: also 1..4, any case)."""
    if isinstance(name, str) and name in _REGISTRY:
        return _REGISTRY[name]
    if isinstance(name, int) and not isinstance(name, bool) and 1 <= name <= len(_BUILT_IN):
        return _REGISTRY[_BUILT_IN[name - 1]]
    if isinstance(name, str) and name.strip().upper() in _BUILT_IN:
        return _REGISTRY[name.strip().upper()]
    if isinstance(name, str) and name.strip() in _REGISTRY:
        return _REGISTRY[name.strip()]
    listed = ", ".join(repr(n) for n in _REGISTRY)
    raise GuidewayValueError(field, name, f"must be one of {listed}")


# ---- Models I-IV [NMI92 Table 2.1] ---------------------------------------------------------

F_S = Parameter(
    "f_s_hz", "Hz", "secondary frequency omega_s/2pi", required=True, high=100.0,
    typical=(0.3, 2.0),
)  # fmt: skip
ZETA_S = Parameter("zeta_s", "-", "secondary damping ratio B_s/(2 sqrt(K_s m_s))", "ratio")
ZETA_A = Parameter("zeta_a", "-", "absolute damping ratio", "ratio")
F_U = Parameter(
    "f_u_hz", "Hz", "magnetic frequency sqrt(K_u/(m_u+m_s))/2pi", default=None, required=True,
    high=1000.0, typical=(1.0, 8.0),
)  # fmt: skip
ZETA_U = Parameter("zeta_u", "-", "magnetic damping ratio B_u/(2 sqrt(K_u m_u))", "ratio")
MASS_RATIO = Parameter(
    "mass_ratio", "-", "unsprung mass ratio m_u/(m_s+m_u)", "fraction", None, required=True
)
K_S = Parameter(
    "secondary_stiffness", "N/m", "K_s, body to module (Model I: to guideway)", required=True
)
B_S = Parameter("secondary_damping", "N s/m", "B_s, parallel to K_s", "nonnegative")
B_A = Parameter("absolute_damping", "N s/m", "B_a, to the inertial frame", "nonnegative")
M_U = Parameter("magnet_mass", "kg", "m_u, the magnet module", required=True)
K_U = Parameter("magnetic_stiffness", "N/m", "K_u, module to guideway", required=True)
B_U = Parameter("magnetic_damping", "N s/m", "B_u, module to guideway", "nonnegative")


def _ratio(damping: float, stiffness: float, mass: float) -> float:
    """``zeta = B / (2 sqrt(K m))``."""
    return damping / (2.0 * math.sqrt(stiffness * mass))


class ModelI(Topology):
    """Model I (EDS, magnets on the body): body --(K_s, B_s)-- guideway, ``B_a`` on the body.

    ``omega_s^2 = K_s/m_s``, ``zeta_s = B_s/(2 sqrt(K_s m_s))``, ``zeta_a = B_a/(2 sqrt(K_s m_s))``.
    """

    name = "I"
    design_parameters = (F_S, ZETA_S, ZETA_A)
    element_parameters = (K_S, B_S, B_A)
    magnets_on_body = True
    absent_reasons: Mapping[str, str] = MappingProxyType(
        dict.fromkeys(
            ("f_u_hz", "mass_ratio", "magnet_mass", "magnetic_stiffness", "magnetic_damping"),
            " (no magnet module)",
        )
    )

    def to_physical(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> dict[str, float]:
        f_s, zeta_s, zeta_a = (float(design[p.name] or 0.0) for p in self.design_parameters)
        k_s = (2.0 * math.pi * f_s) ** 2 * sprung_mass
        root = 2.0 * math.sqrt(k_s * sprung_mass)
        return {
            "secondary_stiffness": k_s,
            "secondary_damping": zeta_s * root,
            "absolute_damping": zeta_a * root,
        }

    def to_design(self, elements: Mapping[str, float], sprung_mass: float) -> dict[str, float]:
        k_s = elements["secondary_stiffness"]
        return {
            "f_s_hz": math.sqrt(k_s / sprung_mass) / (2.0 * math.pi),
            "zeta_s": _ratio(elements["secondary_damping"], k_s, sprung_mass),
            "zeta_a": _ratio(elements["absolute_damping"], k_s, sprung_mass),
        }

    def stamp(self, s: Stamp, nodes: MountNodes, e: Mapping[str, FloatArray]) -> None:
        s.spring(nodes.body, nodes.guideway, e["secondary_stiffness"])
        s.damper(nodes.body, nodes.guideway, e["secondary_damping"])
        s.damper(nodes.body, INERTIAL, e["absolute_damping"])


class MagnetModule(Topology):
    """Models II-IV: body --(K_s, B_s)-- module ``m_u`` --(K_u, B_u)-- guideway, ``B_a`` on
    the module. Model II: ``B_u = B_a = 0``; Model III: ``B_a = 0``; Model IV: all.

    ``omega_u^2 = K_u/(m_u + m_s)`` (the total mass: the study's convention),
    ``zeta_u = B_u/(2 sqrt(K_u m_u))``, ``zeta_a = B_a/(2 sqrt(K_u m_u))``,
    ``mass_ratio = m_u/(m_s + m_u)``.
    """

    dofs = ("module",)

    def __init__(self, name: str, *, magnetic_damping: bool, absolute_damping: bool) -> None:
        self.name = name
        self.design_parameters = (
            (F_S, ZETA_S) + ((ZETA_A,) if absolute_damping else ()) + (F_U,)
            + ((ZETA_U,) if magnetic_damping else ()) + (MASS_RATIO,)
        )  # fmt: skip
        self.element_parameters = (
            (K_S, B_S) + ((B_A,) if absolute_damping else ()) + (M_U, K_U)
            + ((B_U,) if magnetic_damping else ())
        )  # fmt: skip
        self.absent_reasons = {
            "zeta_u": " (no magnetic damping); use Model III",
            "zeta_a": " (no absolute damper); use Model IV",
        }

    @property
    def structure(self) -> object:
        return "magnet module"  # II-IV share one stamp: a batch may mix them

    @property
    def stamp_elements(self) -> tuple[str, ...]:
        return tuple(p.name for p in (K_S, B_S, B_A, M_U, K_U, B_U))

    def to_physical(
        self, design: Mapping[str, float | None], sprung_mass: float
    ) -> dict[str, float]:
        m_s = sprung_mass
        k_s = (2.0 * math.pi * float(design["f_s_hz"] or 0.0)) ** 2 * m_s
        ratio = float(design["mass_ratio"] or 0.0)
        m_u = ratio / (1.0 - ratio) * m_s
        k_u = (2.0 * math.pi * float(design["f_u_hz"] or 0.0)) ** 2 * (m_u + m_s)
        root = math.sqrt(k_u * m_u)
        return {
            "secondary_stiffness": k_s,
            "secondary_damping": 2.0 * float(design.get("zeta_s") or 0.0) * math.sqrt(k_s * m_s),
            "absolute_damping": 2.0 * float(design.get("zeta_a") or 0.0) * root,
            "magnet_mass": m_u,
            "magnetic_stiffness": k_u,
            "magnetic_damping": 2.0 * float(design.get("zeta_u") or 0.0) * root,
        }

    def to_design(self, elements: Mapping[str, float], sprung_mass: float) -> dict[str, float]:
        m_s, k_s = sprung_mass, elements["secondary_stiffness"]
        m_u, k_u = elements["magnet_mass"], elements["magnetic_stiffness"]
        return {
            "f_s_hz": math.sqrt(k_s / m_s) / (2.0 * math.pi),
            "zeta_s": _ratio(elements["secondary_damping"], k_s, m_s),
            "zeta_a": _ratio(elements.get("absolute_damping", 0.0), k_u, m_u),
            "f_u_hz": math.sqrt(k_u / (m_u + m_s)) / (2.0 * math.pi),
            "zeta_u": _ratio(elements.get("magnetic_damping", 0.0), k_u, m_u),
            "mass_ratio": m_u / (m_u + m_s),
        }

    def stamp(self, s: Stamp, nodes: MountNodes, e: Mapping[str, FloatArray]) -> None:
        module = nodes.dofs["module"]
        s.spring(nodes.body, module, e["secondary_stiffness"])
        s.point_mass(module, e["magnet_mass"])
        s.spring(module, nodes.guideway, e["magnetic_stiffness"])
        # (the module's damping sums B_u + B_a before B_s, as the matrices always were)
        s.damper(module, nodes.guideway, e["magnetic_damping"])
        s.damper(module, INERTIAL, e["absolute_damping"])
        s.damper(nodes.body, module, e["secondary_damping"])


_BUILT_IN = ("I", "II", "III", "IV")
for _topology in (
    ModelI(),
    MagnetModule("II", magnetic_damping=False, absolute_damping=False),
    MagnetModule("III", magnetic_damping=True, absolute_damping=False),
    MagnetModule("IV", magnetic_damping=True, absolute_damping=True),
):
    register(_topology)
