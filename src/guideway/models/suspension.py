"""Suspensions as parameter objects: the design view and the physical view [NMI92 §2.2].

Two views of the same suspension:

* :class:`SuspensionDesign` — the study's design variables: frequencies [Hz], damping
  ratios [-] and the unsprung mass ratio. Independent of the vehicle's mass.
* :class:`Suspension` — physical SI values (stiffness [N/m], damping [N s/m], magnet
  module mass [kg]) for one suspension or for a car's total.

``SuspensionDesign.to_physical(m_s)`` and ``Suspension.to_design(m_s)`` convert between
them (exact inverses). What a model has, how it is checked and converted, and what it adds
to the equations of motion is its *topology* (:mod:`guideway.models.topologies`): Models
I-IV of [NMI92 Table 2.1] are built in, others are registered with
:func:`guideway.models.topologies.register`. For Models I-IV, with ``m_s`` the sprung
(body) mass carried (docs/models.md §2, established)::

    omega_s^2 = K_s / m_s                zeta_s = B_s / (2 sqrt(K_s m_s))
    omega_u^2 = K_u / (m_u + m_s)        zeta_u = B_u / (2 sqrt(K_u m_u))
    zeta_a    = B_a / (2 sqrt(K_u m_u))  (Models II-IV)
    zeta_a    = B_a / (2 sqrt(K_s m_s))  (Model I)
    mass_ratio = m_u / (m_s + m_u)

Note the unusual ``omega_u`` (total mass, not ``m_u``): it is the convention of the
study's tables.

Topologies
----------
Model I (EDS, magnets on the body): body --(K_s, B_s)-- guideway, absolute damper B_a
on the body. Models II-IV: body --(K_s, B_s)-- magnet module m_u --(K_u, B_u)-- guideway,
absolute damper B_a on the module. Model II: B_u = B_a = 0; Model III: B_a = 0;
Model IV: all present.

The named fields are those of Models I-IV; a registered topology's other parameters are
carried in ``extra`` (name -> value).
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Iterator, Mapping
from typing import Any, NamedTuple

from guideway.errors import GuidewayValueError, check_positive
from guideway.models.topologies import MAX_DAMPING_RATIO, Parameter, Topology, lookup

__all__ = [
    "MAX_DAMPING_RATIO",
    "Suspension",
    "SuspensionDesign",
    "SuspensionModel",
]


class SuspensionModel(enum.StrEnum):
    """The four suspension models of [NMI92 Table 2.1]."""

    I = "I"  # noqa: E741 - the study's name
    II = "II"
    III = "III"
    IV = "IV"

    @property
    def has_magnet_module(self) -> bool:
        """Models II-IV carry an unsprung magnet module; Model I does not."""
        return self._value_ != "I"  # (faster than an attribute look-up on the enum class)

    @classmethod
    def parse(cls, value: object, field: str = "model") -> SuspensionModel:
        """Accept ``SuspensionModel``, "I".."IV" (any case) or 1..4."""
        if isinstance(value, SuspensionModel):
            return value
        if isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 4:
            return list(cls)[value - 1]
        if isinstance(value, str) and value.strip().upper() in cls.__members__:
            return cls[value.strip().upper()]
        raise GuidewayValueError(field, value, "must be one of 'I', 'II', 'III', 'IV'")


class Extra(Mapping[str, float]):
    """An immutable, hashable name -> value mapping (a topology's further parameters)."""

    __slots__ = ("_items",)

    def __init__(self, items: Mapping[str, float] | None = None) -> None:
        if items is not None and not isinstance(items, Mapping):
            raise GuidewayValueError("extra", items, "must be a mapping of name -> value")
        self._items = dict(items or {})

    def __getitem__(self, key: str) -> float:
        return self._items[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(frozenset(self._items.items()))

    def __repr__(self) -> str:
        return repr(self._items)

    def __reduce__(self) -> tuple[Any, ...]:
        return (Extra, (self._items,))


_NO_EXTRA = Extra()

_DESIGN_FIELDS = ("f_s_hz", "zeta_s", "zeta_a", "f_u_hz", "zeta_u", "mass_ratio")
_ELEMENT_FIELDS = (
    "secondary_stiffness",
    "secondary_damping",
    "absolute_damping",
    "magnet_mass",
    "magnetic_stiffness",
    "magnetic_damping",
)
_DESIGN_SET, _ELEMENT_SET = frozenset(_DESIGN_FIELDS), frozenset(_ELEMENT_FIELDS)


class _Plan(NamedTuple):
    """What validating and reading an object of one class and topology needs (computed once):
    the model's value, the named fields it lacks (with their defaults), its parameters that
    are named fields and those carried in ``extra``."""

    model: SuspensionModel | str
    absent: tuple[tuple[str, Any], ...]
    named: tuple[Parameter, ...]
    further: dict[str, Parameter]


_PLANS: dict[tuple[type, Topology], _Plan] = {}


def _plan(cls: type, topology: Topology) -> _Plan:
    plan = _PLANS.get((cls, topology))
    if plan is None:
        design = cls is SuspensionDesign
        params = topology.design_parameters if design else topology.element_parameters
        fields = _DESIGN_FIELDS if design else _ELEMENT_FIELDS
        own = {p.name for p in params}
        defaults = {f.name: f.default for f in dataclasses.fields(cls)}
        name = topology.name
        plan = _Plan(
            SuspensionModel(name) if name in SuspensionModel.__members__ else name,
            tuple((f, defaults[f]) for f in fields if f not in own),
            tuple(p for p in params if p.name in fields),
            {p.name: p for p in params if p.name not in fields},
        )
        _PLANS[(cls, topology)] = plan
    return plan


def _parameters(obj: Any, topology: Topology) -> dict[str, Any]:
    plan = _plan(type(obj), topology)
    values = {p.name: getattr(obj, p.name) for p in plan.named}
    if plan.further:
        values.update(obj.extra)
    return values


def _validate(obj: Any, fields: tuple[str, ...]) -> Topology:
    """Set ``obj``'s model, fields and extra from its topology: named fields the model does
    not have must keep their default, the others are checked by their kind; ``extra``
    holds exactly the model's further parameters."""
    topology = lookup(obj.model)
    model, absent, named, further = _plan(type(obj), topology)
    object.__setattr__(obj, "model", model)
    for name, default in absent:
        value = getattr(obj, name)
        if value != default:
            raise topology.absent(name, value)
    for p in named:
        object.__setattr__(obj, p.name, p.check(getattr(obj, p.name), topology.name))
    given = obj.extra
    if not given and not further:
        object.__setattr__(obj, "extra", _NO_EXTRA)
        return topology
    if not isinstance(given, Mapping):
        raise GuidewayValueError("extra", given, "must be a mapping of name -> value")
    for name in given:
        if name not in further:
            raise GuidewayValueError(
                name, given[name],
                f"is not a parameter of Model {model}; its parameters: "
                + ", ".join([*(p.name for p in named), *further]),
            )  # fmt: skip
    checked = {n: p.check(given.get(n, p.default), topology.name) for n, p in further.items()}
    object.__setattr__(obj, "extra", Extra({n: v for n, v in checked.items() if v is not None}))
    return topology


def _split(values: Mapping[str, Any], fields: frozenset[str]) -> dict[str, Any]:
    """Keyword arguments from a flat mapping: the named fields, the rest as ``extra``."""
    if fields.issuperset(values):
        return {k: v for k, v in values.items() if v is not None}
    named = {k: v for k, v in values.items() if k in fields and v is not None}
    return {**named, "extra": {k: v for k, v in values.items() if k not in fields}}


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class SuspensionDesign:
    """A suspension described by frequencies and damping ratios [NMI92 Table 2.1].

    Parameters
    ----------
    model
        Suspension model: I-IV, or the name of a registered topology.
    f_s_hz
        Secondary (Model I: the only) suspension frequency ``omega_s/2pi`` [Hz].
    zeta_s
        Secondary damping ratio ``B_s/(2 sqrt(K_s m_s))`` [-].
    zeta_a
        Absolute ("sky") damping ratio [-]; on the body for Model I, on the module
        for II-IV. Must be 0 for Models II and III.
    f_u_hz
        Magnetic suspension frequency ``sqrt(K_u/(m_u+m_s))/2pi`` [Hz]; Models II-IV only.
    zeta_u
        Magnetic damping ratio ``B_u/(2 sqrt(K_u m_u))`` [-]; must be 0 for Model II.
    mass_ratio
        Unsprung mass ratio ``m_u/(m_s+m_u)`` [-], in (0, 1); Models II-IV only.
    extra
        Further design parameters of a registered topology (name -> value).
    """

    model: SuspensionModel | str
    f_s_hz: float
    zeta_s: float = 0.0
    zeta_a: float = 0.0
    f_u_hz: float | None = None
    zeta_u: float = 0.0
    mass_ratio: float | None = None
    extra: Mapping[str, float] = dataclasses.field(default_factory=Extra)

    def __post_init__(self) -> None:
        topology = _validate(self, _DESIGN_FIELDS)
        if type(topology).check_design is not Topology.check_design:
            topology.check_design(self.parameters())

    @classmethod
    def from_parameters(
        cls, model: SuspensionModel | str, values: Mapping[str, float | None]
    ) -> SuspensionDesign:
        """A design from a flat name -> value mapping (named fields and extra ones)."""
        return cls(model=model, **_split(values, _DESIGN_SET))

    @property
    def topology(self) -> Topology:
        """The model's topology (:mod:`guideway.models.topologies`)."""
        return lookup(self.model)

    def parameters(self) -> dict[str, float | None]:
        """Every design parameter of the model by name (named fields and extra)."""
        return _parameters(self, lookup(self.model))

    def sprung_mass_from_total(self, total_mass_kg: float) -> float:
        """The body mass ``m_s`` [kg] of a car of ``total_mass_kg`` (body + unsprung)."""
        total = check_positive("total_mass_kg", total_mass_kg)
        return total * self.topology.sprung_fraction(self.parameters())

    def to_physical(self, sprung_mass: float) -> Suspension:
        """Physical values for a body of ``sprung_mass`` [kg] carried by this suspension."""
        m_s = check_positive("sprung_mass", sprung_mass)
        topology = lookup(self.model)
        elements = topology.to_physical(_parameters(self, topology), m_s)
        return Suspension.from_parameters(self.model, elements)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class Suspension:
    """Physical suspension elements in SI (one suspension, or a car's total).

    Parameters
    ----------
    model
        Suspension model: I-IV (fixes the topology; see the module docstring), or the name
        of a registered topology.
    secondary_stiffness
        ``K_s`` [N/m]: body to module (Model I: body to guideway).
    secondary_damping
        ``B_s`` [N s/m], in parallel with ``K_s``.
    absolute_damping
        ``B_a`` [N s/m], to an inertial reference (Model I: on the body; else the module).
    magnet_mass
        ``m_u`` [kg], the magnet module (0 for Model I).
    magnetic_stiffness
        ``K_u`` [N/m], module to guideway (0 for Model I).
    magnetic_damping
        ``B_u`` [N s/m], module to guideway (0 for Models I and II).
    extra
        Further elements of a registered topology (name -> SI value).
    """

    model: SuspensionModel | str
    secondary_stiffness: float = 0.0
    secondary_damping: float = 0.0
    absolute_damping: float = 0.0
    magnet_mass: float = 0.0
    magnetic_stiffness: float = 0.0
    magnetic_damping: float = 0.0
    extra: Mapping[str, float] = dataclasses.field(default_factory=Extra)

    def __post_init__(self) -> None:
        topology = _validate(self, _ELEMENT_FIELDS)
        if type(topology).check_elements is not Topology.check_elements:
            topology.check_elements(self.parameters())

    @classmethod
    def from_parameters(
        cls, model: SuspensionModel | str, values: Mapping[str, float]
    ) -> Suspension:
        """A suspension from a flat name -> SI value mapping (named fields and extra)."""
        return cls(model=model, **_split(values, _ELEMENT_SET))

    @property
    def topology(self) -> Topology:
        """The model's topology (:mod:`guideway.models.topologies`)."""
        return lookup(self.model)

    def element(self, name: str) -> float:
        """One element [SI] by name (0 for an element the model does not have)."""
        if name in _ELEMENT_FIELDS:
            return float(getattr(self, name))
        return float(self.extra.get(name, 0.0))

    def parameters(self) -> dict[str, float]:
        """Every element of the model by name (named fields and extra)."""
        return _parameters(self, lookup(self.model))

    @property
    def unsprung_mass(self) -> float:
        """Mass [kg] carried besides the body (Models II-IV: the magnet module)."""
        topology = lookup(self.model)
        if type(topology).unsprung_mass is Topology.unsprung_mass:
            return self.magnet_mass  # (the default, without building the mapping)
        return topology.unsprung_mass(self.parameters())

    def share(self, n: int) -> Suspension:
        """One of ``n`` equal shares of this total (docs/models.md §3: every element / n,
        except the topology's :attr:`~guideway.models.topologies.Topology.intensive_elements`)."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise GuidewayValueError("n_suspensions", n, "must be an integer >= 1")
        named = {f: getattr(self, f) / n for f in _ELEMENT_FIELDS}
        keep = self.topology.intensive_elements  # (a magnet's own gap, resistance...)
        extra = {k: v if k in keep else v / n for k, v in self.extra.items()}
        return Suspension(model=self.model, **named, extra=extra)

    def to_design(self, sprung_mass: float) -> SuspensionDesign:
        """Frequencies and damping ratios for a body of ``sprung_mass`` [kg] (inverse of
        :meth:`SuspensionDesign.to_physical`)."""
        m_s = check_positive("sprung_mass", sprung_mass)
        values = self.topology.to_design(self.parameters(), m_s)
        own = {p.name for p in self.topology.design_parameters}
        return SuspensionDesign.from_parameters(
            self.model, {k: v for k, v in values.items() if k in own}
        )
