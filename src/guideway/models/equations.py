"""Equations of motion of a train of rigid cars on suspensions (pure linear algebra).

For a batch of trains of one structure this builds the second-order model ::

    M q'' + C q' + K q = K_g u + C_g u'                      (1)
    y = Y_q q + Y_v q' + Y_a q'' + W_u u + W_v u'            (2)

``q``: per car the c.g. heave ``z`` and (if present) pitch ``theta``, then one magnet-module
displacement ``z_u,i`` per Model II-IV suspension; ``u``: the guideway elevation under each
suspension of the train, front car first. Every array has a leading ``design`` axis.

Derived from the element topologies of [NMI92 Table 2.1] (module docstring of
:mod:`guideway.models.suspension`); for one suspension they reduce to the transfer functions
[NMI92 A.1.1-A.1.12] (tested in ``tests/validation/test_closed_forms.py``).

Outputs (rows of (2)), by ``quantity``:

* ``acceleration`` — body acceleration ``z'' + x theta''`` at each reported point;
* ``heave_acceleration`` (``z''``) and ``pitch_acceleration`` (``theta''``, rad/s^2);
* ``gap`` — ``z_u,i - u_i`` (Model I: body point minus ``u_i``);
* ``stroke`` — ``z_b,i - z_u,i`` (Model I: ``z_b,i - u_i``, equal to the gap);
* ``module_acceleration`` — ``z_u,i''`` (Model I: the body point, where its magnets are).

Model I output quirk (docs/models.md §3): with ``model_i_pitch_quirk=True`` the *point*
accelerations of cars with Model I suspensions use ``theta''`` computed without the absolute
dampers' pitch moment, as [NMI92 Tables 3.3/3.4] printed them; the dynamics, gaps and c.g.
values are unchanged. This is a compatibility behaviour, off by default.
"""

from __future__ import annotations

import dataclasses
import operator
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError, check_finite
from guideway.models.design_batch import CarBatch
from guideway.models.suspension import Suspension
from guideway.models.topologies import (
    SUSPENSION_OUTPUTS,
    MountNodes,
    Node,
    Stamp,
    Topology,
)
from guideway.models.vehicle import Car, Train, as_train

__all__ = ["LinearModel", "OutputInfo", "assemble"]

FloatArray = npt.NDArray[np.float64]

QUANTITY_UNITS = {
    "acceleration": "m/s^2",
    "heave_acceleration": "m/s^2",
    "pitch_acceleration": "rad/s^2",
    "gap": "m",
    "stroke": "m",
    "module_acceleration": "m/s^2",
}
#: the labelled dimension each quantity is reported along
QUANTITY_DIM = {
    "acceleration": "point",
    "heave_acceleration": "car",
    "pitch_acceleration": "car",
    "gap": "suspension",
    "stroke": "suspension",
    "module_acceleration": "suspension",
}


@dataclasses.dataclass(frozen=True, slots=True)
class OutputInfo:
    """Labels of one output row: ``quantity`` at ``location`` of car ``car``."""

    quantity: str
    car: int
    location: str
    x_m: float


@dataclasses.dataclass(frozen=True, kw_only=True)
class LinearModel:
    """Matrices of equations (1)-(2) for a batch of ``B`` designs (leading axis)."""

    mass: FloatArray  # (B, n, n)
    damping: FloatArray  # (B, n, n)
    stiffness: FloatArray  # (B, n, n)
    absolute_damping: FloatArray  # (B, n, n), the inertial part of ``damping``
    input_stiffness: FloatArray  # (B, n, m)
    input_damping: FloatArray  # (B, n, m)
    input_self_stiffness: FloatArray  # (B, m), stiffness between each suspension and guideway
    input_self_damping: FloatArray  # (B, m), relative damping to the guideway
    translation: FloatArray  # (n,), q for a rigid unit lift of everything
    input_positions_m: FloatArray  # (m,), train-axis positions of the suspensions
    pad_lengths_m: FloatArray  # (m,), 0 for a point contact
    y_q: FloatArray  # (B, p, n)
    y_v: FloatArray  # (B, p, n)
    y_a: FloatArray  # (B, p, n)
    w_u: FloatArray  # (p, m)
    w_v: FloatArray  # (p, m)
    outputs: tuple[OutputInfo, ...]
    dof_labels: tuple[str, ...]
    n_cars: int

    @property
    def batch_size(self) -> int:
        return int(self.mass.shape[0])

    @property
    def n_dof(self) -> int:
        return int(self.mass.shape[1])

    @property
    def n_inputs(self) -> int:
        return int(self.input_positions_m.shape[0])

    def state_matrix(self) -> npt.NDArray[np.float64]:
        """First-order ``A`` (B, 2n, 2n) of ``[q, q']`` with the guideway held still."""
        b, n = self.batch_size, self.n_dof
        minv_k = np.linalg.solve(self.mass, self.stiffness)
        minv_c = np.linalg.solve(self.mass, self.damping)
        a = np.zeros((b, 2 * n, 2 * n))
        a[:, :n, n:] = np.eye(n)
        a[:, n:, :n] = -minv_k
        a[:, n:, n:] = -minv_c
        return a


def _car_structure(car: Car) -> tuple[object, ...]:
    return (
        car.pitch_inertia is not None,
        tuple((m.position_m, m.suspension.topology.structure, m.pad_length_m) for m in car.mounts),
    )


def _structure(train: Train) -> tuple[object, ...]:
    return (train.car_positions_m, tuple(_car_structure(car) for car in train.cars))


def _batch(vehicles: Car | Train | Sequence[Car | Train]) -> tuple[Train, list[tuple[Car, ...]]]:
    """The template train and every design's cars, checked to share one structure."""
    if isinstance(vehicles, Car | Train):
        vehicles = [vehicles]
    vehicles = list(vehicles)
    if not vehicles:
        raise GuidewayValueError("vehicles", [], "needs at least one vehicle")
    if all(isinstance(v, Car) for v in vehicles):
        cars_only = [v for v in vehicles if isinstance(v, Car)]
        # a batch of single cars: each "train" is just its car (no wrapper objects)
        train_cars: list[tuple[Car, ...]] = [(c,) for c in cars_only]
        template = as_train(cars_only[0])
        structures = [_car_structure(c) for c in cars_only]
    else:
        full = [as_train(v) for v in vehicles]
        train_cars = [t.cars for t in full]
        template = full[0]
        structures = [_structure(t) for t in full]
    ref = structures[0]
    for i, s in enumerate(structures[1:], start=1):
        if s != ref:
            raise GuidewayValueError(
                f"vehicles[{i}]",
                getattr(vehicles[i], "name", type(vehicles[i]).__name__),
                "every vehicle of a batch must share the structure of vehicles[0] "
                "(cars, suspension positions, model topologies, pads)",
            )
    return template, train_cars


@dataclasses.dataclass(frozen=True)
class _Layout:
    """Coordinates of a train: labels, per car ``(iz, itheta)``, per mount its topology
    and nodes (body point, guideway input, internal degrees of freedom)."""

    dof_labels: tuple[str, ...]
    bodies: tuple[tuple[int, int | None], ...]
    topologies: tuple[tuple[Topology, ...], ...]
    nodes: tuple[tuple[MountNodes, ...], ...]

    @classmethod
    def of(cls, train: Train) -> _Layout:
        labels: list[str] = []
        bodies, internal = [], []
        for c, car in enumerate(train.cars):
            iz = len(labels)
            labels.append(f"car{c}.heave")
            ith = None
            if car.has_pitch:
                ith = len(labels)
                labels.append(f"car{c}.pitch")
            bodies.append((iz, ith))
            per_mount = []
            for k, m in enumerate(car.mounts):
                names = m.suspension.topology.dofs
                per_mount.append({d: len(labels) + i for i, d in enumerate(names)})
                labels += [f"car{c}.{d}.s{k + 1}" for d in names]
            internal.append(per_mount)
        n, j = len(labels), 0
        nodes = []
        for c, car in enumerate(train.cars):
            iz, ith = bodies[c]
            per_car = []
            for k, m in enumerate(car.mounts):
                body = np.zeros(n)
                body[iz] = 1.0
                if ith is not None:
                    body[ith] = m.position_m
                dofs = {d: Node(q=np.eye(n)[i]) for d, i in internal[c][k].items()}
                per_car.append(MountNodes(body=Node(q=body), guideway=Node(input=j), dofs=dofs))
                j += 1
            nodes.append(tuple(per_car))
        topologies = tuple(tuple(m.suspension.topology for m in car.mounts) for car in train.cars)
        return cls(tuple(labels), tuple(bodies), topologies, tuple(nodes))

    @property
    def n_dof(self) -> int:
        return len(self.dof_labels)


def _elements(
    train_cars: list[tuple[Car, ...]], c: int, k: int, topology: Topology
) -> dict[str, FloatArray]:
    """The stamp's elements of mount ``k`` of car ``c`` over the batch: name -> (B,)."""
    names = topology.stamp_elements
    if set(names) <= _NAMED_ELEMENTS and len(names) > 1:
        get: Callable[[Suspension], Any] = operator.attrgetter(*names)
    else:
        get = lambda s: tuple(s.element(n) for n in names)  # noqa: E731
    values = np.array([get(tc[c].mounts[k].suspension) for tc in train_cars], dtype=float)
    return {name: values[:, i] for i, name in enumerate(names)}


_NAMED_ELEMENTS = frozenset(f.name for f in dataclasses.fields(Suspension)) - {"model", "extra"}

Row = tuple[OutputInfo, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


def _difference(a: Node, b: Node, n: int, m: int) -> tuple[FloatArray, FloatArray]:
    """``x_a - x_b`` as (weights of q (n,), weights of u (m,))."""
    q, u = np.zeros(n), np.zeros(m)
    for node, sign in ((a, 1.0), (b, -1.0)):
        if node.q is not None:
            q = q + sign * node.q
        if node.input is not None:
            u[node.input] += sign
    return q, u


def _point_rows(
    s: Stamp, layout: _Layout, c: int, car: Car, points_m: list[float], quirk: bool
) -> list[Row]:
    """Body acceleration at the c.g., above each suspension and at ``points_m``; then the
    c.g. heave and pitch accelerations."""
    batch, n = s.mass.shape[:2]
    m = s.input_stiffness.shape[2]
    iz, ith = layout.bodies[c]
    zero_n, zero_m = np.zeros((batch, n)), np.zeros(m)
    point_list = [("center", 0.0)]
    point_list += [(f"s{k + 1}", mt.position_m) for k, mt in enumerate(car.mounts)]
    point_list += [(f"x{x:+g}m", float(x)) for x in points_m]
    rows: list[Row] = []
    for loc, x in point_list:
        ya, yv = np.zeros((batch, n)), np.zeros((batch, n))
        ya[:, iz] = 1.0
        if ith is not None:
            ya[:, ith] = x
            if quirk and x != 0.0:
                # theta''_printed = theta'' + (C_abs q')_theta / I  (moment of B_a removed)
                yv += x * s.absolute_damping[:, ith, :] / s.mass[:, ith, ith][:, None]
        elif x != 0.0:
            raise GuidewayValueError(
                "points_m", list(points_m), "a heave-only car has no pitch: points must be at x = 0"
            )
        rows.append((OutputInfo("acceleration", c, loc, x), zero_n, yv, ya, zero_m, zero_m))
    heave, pitch = np.zeros((batch, n)), np.zeros((batch, n))
    heave[:, iz] = 1.0
    if ith is not None:
        pitch[:, ith] = 1.0
    rows.append(
        (OutputInfo("heave_acceleration", c, "center", 0.0), zero_n, zero_n, heave, zero_m, zero_m)
    )
    rows.append(
        (OutputInfo("pitch_acceleration", c, "center", 0.0), zero_n, zero_n, pitch, zero_m, zero_m)
    )
    return rows


def _mount_rows(s: Stamp, layout: _Layout, c: int, car: Car) -> list[Row]:
    """Per suspension the rows its topology defines (:meth:`Topology.outputs`): ``gap``,
    ``stroke`` and ``module_acceleration``, in that order."""
    batch, n = s.mass.shape[:2]
    m = s.input_stiffness.shape[2]
    zero_n, zero_m = np.zeros((batch, n)), np.zeros(m)
    rows: list[Row] = []
    for k, mount in enumerate(car.mounts):
        loc, x = f"s{k + 1}", mount.position_m
        topology = layout.topologies[c][k]
        defined = topology.outputs(layout.nodes[c][k])
        if set(defined) != set(SUSPENSION_OUTPUTS):
            raise GuidewayValueError(
                f"Model {topology.name} outputs", sorted(defined),
                f"a topology must define exactly {', '.join(SUSPENSION_OUTPUTS)}",
            )  # fmt: skip
        for quantity in SUSPENSION_OUTPUTS:
            out = defined[quantity]
            q, u = _difference(out.a, out.b, n, m)
            wide = np.broadcast_to(q, (batch, n))
            info = OutputInfo(quantity, c, loc, x)
            if out.derivative == 0:
                rows.append((info, wide, zero_n, zero_n, u, zero_m))
            elif not u.any():
                rows.append((info, zero_n, zero_n, wide, zero_m, zero_m))
            else:
                raise GuidewayValueError(
                    f"Model {topology.name} outputs.{quantity}", "guideway",
                    "an acceleration output cannot involve the guideway (no input acceleration)",
                )  # fmt: skip
    return rows


def assemble(
    vehicles: Car | Train | CarBatch | Sequence[Car | Train],
    *,
    points_m: Sequence[float] = (),
    model_i_pitch_quirk: bool = False,
) -> LinearModel:
    """Equations (1)-(2) for one vehicle or a batch of vehicles of one structure.

    Each suspension's topology (:mod:`guideway.models.topologies`) stamps its elements into
    the matrices and names the nodes its outputs are read at; the cars add their bodies.

    Parameters
    ----------
    vehicles
        A car, a train, or a sequence of them that share one structure (same cars,
        suspension positions, model topology and pads; element values may differ), or a
        :class:`~guideway.models.design_batch.CarBatch` (arrays: no per-design Python work).
    points_m
        Extra body points [m from each car's c.g.] at which to report acceleration, besides
        the c.g. (``center``) and the point above each suspension (``s1``..``sN``).
    model_i_pitch_quirk
        Reproduce the published Model I point accelerations (see module docstring).
    """
    points = [check_finite(f"points_m[{i}]", x) for i, x in enumerate(points_m)]
    source = vehicles if isinstance(vehicles, CarBatch) else None
    template, train_cars = _batch(vehicles.template if isinstance(vehicles, CarBatch) else vehicles)
    layout = _Layout.of(template)
    n_in = sum(car.n_suspensions for car in template.cars)
    s = Stamp(len(train_cars) if source is None else source.batch_size, layout.n_dof, n_in)
    s.translation[[i for i, lab in enumerate(layout.dof_labels) if not lab.endswith("pitch")]] = 1
    rows: list[Row] = []
    for c in range(template.n_cars):
        iz, ith = layout.bodies[c]
        if source is not None:  # a CarBatch: one car, its values already arrays
            s.mass[:, iz, iz] = source.sprung_mass
            if ith is not None:
                s.mass[:, ith, ith] = source.pitch_inertia
        else:
            s.mass[:, iz, iz] = [tc[c].sprung_mass for tc in train_cars]
            if ith is not None:
                s.mass[:, ith, ith] = [tc[c].pitch_inertia for tc in train_cars]
        for k, topology in enumerate(layout.topologies[c]):
            elements = (
                _elements(train_cars, c, k, topology)
                if source is None
                else source.mount_elements(k, topology.stamp_elements)
            )
            topology.stamp(s, layout.nodes[c][k], elements)
    for c, car in enumerate(template.cars):
        quirk = model_i_pitch_quirk and layout.bodies[c][1] is not None
        quirk = quirk and any(t.magnets_on_body for t in layout.topologies[c])
        rows += _point_rows(s, layout, c, car, points, quirk) + _mount_rows(s, layout, c, car)
    pads = [m.pad_length_m or 0.0 for car in template.cars for m in car.mounts]
    return LinearModel(
        mass=s.mass, damping=s.damping, stiffness=s.stiffness,
        absolute_damping=s.absolute_damping, input_stiffness=s.input_stiffness,
        input_damping=s.input_damping, input_self_stiffness=s.input_self_stiffness,
        input_self_damping=s.input_self_damping, translation=s.translation,
        input_positions_m=np.array(template.input_positions_m(), dtype=float),
        pad_lengths_m=np.array(pads, dtype=float),
        y_q=np.stack([r[1] for r in rows], axis=1), y_v=np.stack([r[2] for r in rows], axis=1),
        y_a=np.stack([r[3] for r in rows], axis=1), w_u=np.stack([r[4] for r in rows], axis=0),
        w_v=np.stack([r[5] for r in rows], axis=0), outputs=tuple(r[0] for r in rows),
        dof_labels=layout.dof_labels, n_cars=template.n_cars,
    )  # fmt: skip
