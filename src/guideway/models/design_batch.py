"""A batch of cars of one structure given by arrays: a template car and per-design values.

:class:`CarBatch` describes ``B`` cars that share the template's structure (suspension
positions, topology, pads, pitch or not) and differ in their element values and body mass.
It holds arrays, not ``B`` :class:`~guideway.models.vehicle.Car` objects, so that a batch of
10^6 designs is built and assembled (:func:`guideway.models.equations.assemble`) without
any per-design Python work.

:meth:`CarBatch.from_designs` converts arrays of design variables (frequencies, damping
ratios, mass ratio) with the definitions of :mod:`guideway.models.suspension`, every
suspension of the template carrying ``1/n`` of every element (as
:meth:`~guideway.models.vehicle.Car.with_equal_shares` does); ``batch.car(i)`` is the
``Car`` of design ``i``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError
from guideway.models.suspension import Suspension, SuspensionDesign
from guideway.models.topologies import MAX_DAMPING_RATIO, MagnetModule, ModelI, Parameter, Topology
from guideway.models.vehicle import Car, SuspensionMount

__all__ = ["CarBatch"]

FloatArray = npt.NDArray[np.float64]


def _as_batch_array(field: str, value: npt.ArrayLike, size: int | None) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (size is not None and arr.ndim == 1 and arr.size != size):
        raise GuidewayValueError(
            field,
            f"array of shape {arr.shape}",
            "must be a number or a 1-D array with one value per design"
            + (f" ({size} designs)" if size is not None else ""),
        )
    bad = np.flatnonzero(~np.isfinite(np.atleast_1d(arr)))
    if bad.size:
        i = int(bad[0])
        raise GuidewayValueError(f"{field}[{i}]", float(np.atleast_1d(arr)[i]), "must be finite")
    return arr


def _check(field: str, arr: FloatArray, bad: npt.NDArray[np.bool_], allowed: str) -> None:
    where = np.flatnonzero(np.atleast_1d(bad))
    if where.size:
        i = int(where[0])
        value = float(np.broadcast_to(arr, np.atleast_1d(bad).shape)[i])
        name = f"{field}[{i}]" if arr.ndim else field
        raise GuidewayValueError(name, value, allowed)


def _check_kind(field: str, p: Parameter, arr: FloatArray) -> None:
    """``arr`` checked by the parameter's kind, as :meth:`Parameter.check` does one value."""
    if p.kind == "positive":
        _check(field, arr, arr <= 0, "must be > 0")
    elif p.kind == "nonnegative":
        _check(field, arr, arr < 0, "must be >= 0")
    elif p.kind == "ratio":
        bad = (arr < 0) | (arr > MAX_DAMPING_RATIO)
        _check(field, arr, bad, f"must be in [0, {MAX_DAMPING_RATIO:g}]")
    else:
        _check(field, arr, (arr <= 0) | (arr >= 1), "must be in (0, 1)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CarBatch:
    """``B`` cars of the structure of ``template`` with per-design values.

    Parameters
    ----------
    template
        A car fixing the structure: suspension positions, topologies, pads, pitch or not
        (its own element values are not used).
    sprung_mass
        ``m_s`` [kg] of each design, shape (B,).
    elements
        Per-suspension physical values [SI], each (B, n_suspensions), keyed by the element
        names the template's topologies stamp (:attr:`Topology.stamp_elements`; Models
        II-IV: the six fields of :class:`~guideway.models.suspension.Suspension`); an
        element a suspension's model does not have must be 0 for it.
    pitch_inertia
        ``I_v`` [kg m^2] of each design (B,), for a template with pitch; None otherwise.
    """

    template: Car
    sprung_mass: FloatArray
    elements: Mapping[str, FloatArray]
    pitch_inertia: FloatArray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.template, Car):
            raise GuidewayValueError("template", self.template, "must be a guideway.Car")
        mass = np.atleast_1d(_as_batch_array("sprung_mass", self.sprung_mass, None))
        _check("sprung_mass", mass, mass <= 0, "must be > 0 (kg)")
        object.__setattr__(self, "sprung_mass", mass)
        size, n_mounts = mass.size, self.template.n_suspensions
        names = sorted(
            {n for m in self.template.mounts for n in m.suspension.topology.stamp_elements}
        )
        if sorted(self.elements) != names:
            raise GuidewayValueError(
                "elements", sorted(self.elements), f"needs exactly the keys {names}"
            )
        elements = {}
        for name in names:
            arr = np.asarray(self.elements[name], dtype=float)
            if arr.shape != (size, n_mounts):
                raise GuidewayValueError(
                    f"elements[{name!r}]",
                    f"array of shape {arr.shape}",
                    f"needs shape ({size}, {n_mounts}): one value per design and suspension",
                )
            flat = arr.ravel()
            _check(f"elements[{name!r}]", flat, ~np.isfinite(flat), "must be finite")
            elements[name] = arr
        for k, mount in enumerate(self.template.mounts):
            topology = mount.suspension.topology
            own = {p.name: p for p in topology.element_parameters}
            for name in topology.stamp_elements:
                col, field = elements[name][:, k], f"elements[{name!r}][:, {k}]"
                if name in own:
                    _check_kind(field, own[name], col)
                else:
                    _check(field, col, col != 0, f"must be 0 for Model {topology.name}")
        object.__setattr__(self, "elements", elements)
        if self.template.has_pitch != (self.pitch_inertia is not None):
            raise GuidewayValueError(
                "pitch_inertia",
                None if self.pitch_inertia is None else "array",
                "is needed exactly when the template car has pitch",
            )
        if self.pitch_inertia is not None:
            inertia = np.broadcast_to(
                _as_batch_array("pitch_inertia", self.pitch_inertia, size), (size,)
            ).copy()
            _check("pitch_inertia", inertia, inertia <= 0, "must be > 0 (kg m^2)")
            object.__setattr__(self, "pitch_inertia", inertia)

    @property
    def batch_size(self) -> int:
        return int(self.sprung_mass.size)

    def mount_elements(self, k: int, names: tuple[str, ...]) -> dict[str, FloatArray]:
        """The elements ``names`` of suspension ``k`` over the batch: name -> (B,)."""
        return {name: self.elements[name][:, k] for name in names}

    @classmethod
    def from_designs(
        cls,
        template: Car,
        *,
        sprung_mass: npt.ArrayLike | None = None,
        pitch_inertia: npt.ArrayLike | None = None,
        **design: npt.ArrayLike,
    ) -> CarBatch:
        """Designs given by arrays of the design parameters of the template's model (the
        fields of :class:`~guideway.models.suspension.SuspensionDesign`, and a registered
        topology's own; numbers broadcast, unset ones take their defaults); the body mass
        and pitch inertia default to the template's. Each suspension carries ``1/n`` of
        every element (as :meth:`~guideway.models.vehicle.Car.with_equal_shares`)."""
        topologies = {m.suspension.topology.name: m.suspension.topology for m in template.mounts}
        if len(topologies) != 1:
            raise GuidewayValueError(
                "template",
                sorted(topologies),
                "from_designs needs one suspension model on all mounts",
            )
        topology = next(iter(topologies.values()))
        mass = template.sprung_mass if sprung_mass is None else sprung_mass
        arrays = {
            k: _as_batch_array(k, v, None) for k, v in {**design, "sprung_mass": mass}.items()
        }
        sizes = {a.size for a in arrays.values() if a.ndim == 1}
        if len(sizes) > 1:
            raise GuidewayValueError(
                "designs", {k: a.shape for k, a in arrays.items()}, "arrays must have one length"
            )
        size = sizes.pop() if sizes else 1
        v = {k: np.broadcast_to(a, (size,)) for k, a in arrays.items()}
        m_s = v.pop("sprung_mass")
        _check("sprung_mass", m_s, m_s <= 0, "must be > 0 (kg)")
        physical = _physical(topology, _design_arrays(topology, v, size), m_s)
        n = template.n_suspensions
        keep = topology.intensive_elements  # each suspension's own (a magnet's gap...)
        elements = {
            k: np.repeat((a if k in keep else a / n)[:, None], n, axis=1)
            for k, a in physical.items()
        }
        inertia = None
        if template.pitch_inertia is not None:
            inertia = template.pitch_inertia if pitch_inertia is None else pitch_inertia
        return cls(
            template=template,
            sprung_mass=m_s.copy(),
            elements=elements,
            pitch_inertia=None if inertia is None else np.broadcast_to(inertia, (size,)).copy(),
        )

    def chunks(self, size: int) -> Iterator[CarBatch]:
        """Consecutive sub-batches of at most ``size`` designs."""
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise GuidewayValueError("chunk_size", size, "must be an integer >= 1")
        for start in range(0, self.batch_size, size):
            sl = slice(start, start + size)
            chunk = object.__new__(CarBatch)  # slices of checked arrays: no second check
            for name, value in (
                ("template", self.template),
                ("sprung_mass", self.sprung_mass[sl]),
                ("elements", {k: a[sl] for k, a in self.elements.items()}),
                ("pitch_inertia", None if self.pitch_inertia is None else self.pitch_inertia[sl]),
            ):
                object.__setattr__(chunk, name, value)
            yield chunk

    def car(self, i: int) -> Car:
        """Design ``i`` as a :class:`~guideway.models.vehicle.Car` (validated as usual)."""
        if not -self.batch_size <= i < self.batch_size:
            raise GuidewayValueError("design", i, f"must be in [0, {self.batch_size})")
        mounts = []
        for j, m in enumerate(self.template.mounts):
            own = m.suspension.topology.element_parameters
            values = {p.name: float(self.elements[p.name][i, j]) for p in own}
            mounts.append(
                SuspensionMount(
                    position_m=m.position_m,
                    pad_length_m=m.pad_length_m,
                    suspension=Suspension.from_parameters(m.suspension.model, values),
                )
            )
        return dataclasses.replace(
            self.template,
            sprung_mass=float(self.sprung_mass[i]),
            mounts=tuple(mounts),
            pitch_inertia=None if self.pitch_inertia is None else float(self.pitch_inertia[i]),
        )


def _design_arrays(
    topology: Topology, given: Mapping[str, FloatArray], size: int
) -> dict[str, FloatArray | None]:
    """The topology's design parameters over the batch, checked by kind (None: unset)."""
    own = {p.name: p for p in topology.design_parameters}
    for name, arr in given.items():
        if name not in own and np.any(arr != 0):
            raise topology.absent(name, float(arr.ravel()[np.flatnonzero(arr)[0]]))
    out: dict[str, FloatArray | None] = {}
    for name, p in own.items():
        if name in given:
            _check_kind(name, p, given[name])
            out[name] = np.asarray(given[name], dtype=float)
        elif p.required:
            raise GuidewayValueError(name, None, f"is required for Model {topology.name}")
        else:
            out[name] = None if p.default is None else np.full(size, p.default)
    return out


def _physical(
    topology: Topology, d: Mapping[str, FloatArray | None], m_s: FloatArray
) -> dict[str, FloatArray]:
    """Car-total elements of every design: the formulas of the built-in topologies on
    arrays (:meth:`ModelI.to_physical`, :meth:`MagnetModule.to_physical`), any other
    topology's own :meth:`~Topology.to_physical` design by design."""
    zero = np.zeros_like(m_s)

    def get(name: str) -> FloatArray:
        value = d.get(name)
        return zero if value is None else value

    if isinstance(topology, ModelI):
        k_s = (2.0 * np.pi * get("f_s_hz")) ** 2 * m_s
        root = 2.0 * np.sqrt(k_s * m_s)
        out = {"secondary_stiffness": k_s, "secondary_damping": get("zeta_s") * root}
        return out | {"absolute_damping": get("zeta_a") * root}
    if isinstance(topology, MagnetModule):
        k_s = (2.0 * np.pi * get("f_s_hz")) ** 2 * m_s
        ratio = get("mass_ratio")
        m_u = ratio / (1.0 - ratio) * m_s
        k_u = (2.0 * np.pi * get("f_u_hz")) ** 2 * (m_u + m_s)
        root = np.sqrt(k_u * m_u)
        return {
            "secondary_stiffness": k_s,
            "secondary_damping": 2.0 * get("zeta_s") * np.sqrt(k_s * m_s),
            "absolute_damping": 2.0 * get("zeta_a") * root,
            "magnet_mass": m_u,
            "magnetic_stiffness": k_u,
            "magnetic_damping": 2.0 * get("zeta_u") * root,
        }
    names = topology.stamp_elements
    rows = []
    for i in range(m_s.size):
        values = {k: None if v is None else float(v[i]) for k, v in d.items()}
        suspension = SuspensionDesign.from_parameters(topology.name, values).to_physical(
            float(m_s[i])
        )
        rows.append([suspension.element(n) for n in names])
    table = np.array(rows, dtype=float).reshape(m_s.size, len(names))
    return {n: table[:, j] for j, n in enumerate(names)}
