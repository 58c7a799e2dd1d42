"""Rigid cars with any number of suspensions, and trains of cars [NMI92 §2.2, App. A2; PH §III].

A :class:`Car` is a rigid body (heave ``z`` of the c.g., pitch ``theta``) with mass
``sprung_mass`` [kg] and pitch inertia ``pitch_inertia`` [kg m^2] about the c.g., carried by
suspensions mounted at positions ``x_i`` [m] measured from the c.g. (+ toward the front).
The body point above suspension ``i`` moves ``z + x_i theta``.

The one-dimensional heave model is simply a car with one suspension at its c.g. and no
pitch degree of freedom (``pitch_inertia=None``); it shares every code path with the
finite-length car.

A :class:`Train` is a sequence of such cars, placed along the train axis by the position of
each c.g.; cars are not coupled to each other [NMI92 §5] but see the same guideway, delayed.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence

from guideway.errors import GuidewayValueError, check_finite, check_positive
from guideway.models.suspension import Suspension, SuspensionDesign, SuspensionModel

__all__ = ["Car", "SuspensionMount", "Train", "uniform_positions"]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class SuspensionMount:
    """One suspension of a car.

    Parameters
    ----------
    position_m
        ``x_i`` [m], from the car's c.g., positive toward the front.
    suspension
        The physical elements of *this* suspension (not the car's total).
    pad_length_m
        Length ``L_p`` [m] of the magnet pad, or None for a point contact. A finite pad
        filters the guideway input by ``psi = sin(L_p omega/(2v)) / (L_p omega/(2v))``
        [PH 10].
    """

    position_m: float
    suspension: Suspension
    pad_length_m: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_m", check_finite("position_m", self.position_m))
        if not isinstance(self.suspension, Suspension):
            raise GuidewayValueError(
                "suspension", self.suspension, "must be a guideway.Suspension (physical values)"
            )
        if self.pad_length_m is not None:
            object.__setattr__(
                self, "pad_length_m", check_positive("pad_length_m", self.pad_length_m)
            )


def uniform_positions(n: int, length_m: float, cg_offset_m: float = 0.0) -> tuple[float, ...]:
    """Centres of ``n`` equal segments of a body of ``length_m``, from the c.g. [PH Table 1].

    ``cg_offset_m`` is the distance of the c.g. *aft* of the geometric centre ([PH] ``eta L_v``);
    the returned positions are measured from the c.g., front first.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise GuidewayValueError("n_suspensions", n, "must be an integer >= 1")
    length = check_positive("length_m", length_m)
    offset = check_finite("cg_offset_m", cg_offset_m)
    return tuple(length * (0.5 - (k + 0.5) / n) + offset for k in range(n))


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class Car:
    """A rigid car body on ``n`` suspensions.

    Parameters
    ----------
    sprung_mass
        ``m_s`` [kg], the body mass (magnet modules excluded).
    mounts
        The suspensions; any order (they are reported front first as ``s1``..``sN``).
    pitch_inertia
        ``I_v`` [kg m^2] about the c.g., or None for the one-dimensional heave model
        (one suspension at the c.g., no pitch).
    length_m
        Body length [m], optional; when given, every suspension (and its pad) must lie on
        the body.
    cg_offset_m
        Distance [m] of the c.g. aft of the geometric centre (used with ``length_m``).
    name
        A label for reports.
    """

    sprung_mass: float
    mounts: tuple[SuspensionMount, ...]
    pitch_inertia: float | None = None
    length_m: float | None = None
    cg_offset_m: float = 0.0
    name: str = "car"

    def __post_init__(self) -> None:
        object.__setattr__(self, "sprung_mass", check_positive("sprung_mass", self.sprung_mass))
        mounts = tuple(self.mounts)
        if not mounts:
            raise GuidewayValueError("mounts", mounts, "a car needs at least one suspension")
        for i, m in enumerate(mounts):
            if not isinstance(m, SuspensionMount):
                raise GuidewayValueError(f"mounts[{i}]", m, "must be a SuspensionMount")
        # report front first: s1 is the suspension with the largest x
        mounts = tuple(sorted(mounts, key=lambda m: -m.position_m))
        object.__setattr__(self, "mounts", mounts)
        object.__setattr__(self, "cg_offset_m", check_finite("cg_offset_m", self.cg_offset_m))
        positions = [m.position_m for m in mounts]
        if self.pitch_inertia is None:
            if any(abs(x) > 0.0 for x in positions):
                raise GuidewayValueError(
                    "pitch_inertia",
                    None,
                    "is required unless every suspension is at the c.g. (x = 0, heave model)",
                    hint=f"suspension positions are {positions} m",
                )
        else:
            object.__setattr__(
                self, "pitch_inertia", check_positive("pitch_inertia", self.pitch_inertia)
            )
            if len(set(positions)) < 2:
                raise GuidewayValueError(
                    "mounts",
                    positions,
                    "a car with pitch needs suspensions at two or more distinct positions "
                    "to restrain pitch (or use pitch_inertia=None with one suspension at x = 0)",
                )
        if self.length_m is not None:
            length = check_positive("length_m", self.length_m)
            object.__setattr__(self, "length_m", length)
            front = 0.5 * length + self.cg_offset_m
            rear = -(0.5 * length - self.cg_offset_m)
            for i, m in enumerate(mounts):
                half_pad = 0.5 * (m.pad_length_m or 0.0)
                if m.position_m + half_pad > front + 1e-9 or m.position_m - half_pad < rear - 1e-9:
                    raise GuidewayValueError(
                        f"mounts[{i}].position_m",
                        m.position_m,
                        f"the suspension (pad {2 * half_pad:g} m) must lie on the car body, "
                        f"within [{rear:g}, {front:g}] m of the c.g.",
                        hint=f"length_m = {length:g}, cg_offset_m = {self.cg_offset_m:g}",
                    )

    # ---- constructors -------------------------------------------------------------------
    @classmethod
    def with_equal_shares(
        cls,
        *,
        design: SuspensionDesign,
        sprung_mass: float | None = None,
        positions_m: Sequence[float],
        pitch_inertia: float | None = None,
        pad_length_m: float | None = None,
        length_m: float | None = None,
        cg_offset_m: float = 0.0,
        name: str = "car",
        total_mass_kg: float | None = None,
    ) -> Car:
        """A car whose ``n`` suspensions each carry ``1/n`` of every element of ``design``.

        The design's frequencies and damping ratios describe the *whole* car (docs/models.md §3,
        established): ``K_si = K_s/n``, ``B_si = B_s/n``, ``m_ui = m_u/n`` and so on.

        Give the mass either as ``sprung_mass`` [kg] (the body ``m_s``, which ``f_s`` and
        ``zeta_s`` refer to) or as ``total_mass_kg`` (body plus magnet modules, ``m_s + m_u``):
        then ``m_s = total (1 - mass_ratio)`` with the design's mass ratio ``m_u/(m_s + m_u)``
        (Model I has no modules: ``m_s = total``; other topologies: their
        :meth:`~guideway.models.topologies.Topology.sprung_fraction`). The weight ``W`` of the
        flexible-guideway scale ``y*`` is always the total mass times ``g`` (:attr:`total_mass`).
        """
        if not isinstance(design, SuspensionDesign):
            raise GuidewayValueError("design", design, "must be a SuspensionDesign")
        if (sprung_mass is None) == (total_mass_kg is None):
            raise GuidewayValueError(
                "sprung_mass",
                sprung_mass,
                "give exactly one of sprung_mass (the body, kg) or total_mass_kg "
                "(body + magnet modules, kg; converted with the design's mass_ratio)",
            )
        if total_mass_kg is not None:
            sprung_mass = design.sprung_mass_from_total(total_mass_kg)
        assert sprung_mass is not None
        positions = [check_finite("positions_m", x) for x in positions_m]
        if not positions:
            raise GuidewayValueError(
                "positions_m", list(positions_m), "needs at least one position"
            )
        share = design.to_physical(sprung_mass).share(len(positions))
        return cls(
            sprung_mass=sprung_mass,
            pitch_inertia=pitch_inertia,
            mounts=tuple(
                SuspensionMount(position_m=x, suspension=share, pad_length_m=pad_length_m)
                for x in positions
            ),
            length_m=length_m,
            cg_offset_m=cg_offset_m,
            name=name,
        )

    @classmethod
    def heave_model(
        cls, *, design: SuspensionDesign, sprung_mass: float, pad_length_m: float | None = None
    ) -> Car:
        """The one-dimensional model: one suspension carrying the whole body at its c.g."""
        return cls.with_equal_shares(
            design=design, sprung_mass=sprung_mass, positions_m=[0.0], pad_length_m=pad_length_m
        )

    # ---- properties ---------------------------------------------------------------------
    @property
    def n_suspensions(self) -> int:
        return len(self.mounts)

    @property
    def positions_m(self) -> tuple[float, ...]:
        """Suspension positions from the c.g., front (``s1``) first [m]."""
        return tuple(m.position_m for m in self.mounts)

    @property
    def has_pitch(self) -> bool:
        return self.pitch_inertia is not None

    @property
    def models(self) -> tuple[SuspensionModel | str, ...]:
        return tuple(m.suspension.model for m in self.mounts)

    @property
    def total_mass(self) -> float:
        """Body plus magnet modules (every suspension's unsprung mass) [kg]."""
        return self.sprung_mass + sum(m.suspension.unsprung_mass for m in self.mounts)

    def mirrored(self) -> Car:
        """The same car turned end for end (``x -> -x``): driving it forward is driving the
        original backward."""
        return dataclasses.replace(
            self,
            mounts=tuple(dataclasses.replace(m, position_m=-m.position_m) for m in self.mounts),
            cg_offset_m=-self.cg_offset_m,
        )

    def radius_of_gyration_m(self) -> float:
        """``sqrt(I_v/m_s)`` [m] (0 for the heave model)."""
        return math.sqrt(self.pitch_inertia / self.sprung_mass) if self.pitch_inertia else 0.0


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class Train:
    """Cars one behind the other, placed by the train-axis position of each c.g. [m].

    ``car_positions_m[0]`` is the front car; positions must strictly decrease. Cars are
    independent rigid bodies that share the guideway [NMI92 §5].
    """

    cars: tuple[Car, ...]
    car_positions_m: tuple[float, ...]

    def __post_init__(self) -> None:
        cars = tuple(self.cars)
        positions = tuple(check_finite("car_positions_m", x) for x in self.car_positions_m)
        if not cars:
            raise GuidewayValueError("cars", cars, "a train needs at least one car")
        if len(positions) != len(cars):
            raise GuidewayValueError(
                "car_positions_m", positions, f"needs one position per car ({len(cars)})"
            )
        for i, c in enumerate(cars):
            if not isinstance(c, Car):
                raise GuidewayValueError(f"cars[{i}]", c, "must be a guideway.Car")
        if any(b >= a for a, b in itertools.pairwise(positions)):
            raise GuidewayValueError(
                "car_positions_m", positions, "must strictly decrease (front car first)"
            )
        object.__setattr__(self, "cars", cars)
        object.__setattr__(self, "car_positions_m", positions)

    @classmethod
    def single(cls, car: Car) -> Train:
        return cls(cars=(car,), car_positions_m=(0.0,))

    @classmethod
    def of_identical_cars(cls, car: Car, n_cars: int, spacing_m: float) -> Train:
        """``n_cars`` copies of ``car``, c.g.s ``spacing_m`` apart, front car at 0."""
        if isinstance(n_cars, bool) or not isinstance(n_cars, int) or n_cars < 1:
            raise GuidewayValueError("n_cars", n_cars, "must be an integer >= 1")
        spacing = check_positive("spacing_m", spacing_m)
        return cls(cars=(car,) * n_cars, car_positions_m=tuple(-k * spacing for k in range(n_cars)))

    @property
    def n_cars(self) -> int:
        return len(self.cars)

    def input_positions_m(self) -> tuple[float, ...]:
        """Train-axis position of every suspension, car by car, front first [m]."""
        return tuple(
            xc + m.position_m
            for c, xc in zip(self.cars, self.car_positions_m, strict=True)
            for m in c.mounts
        )


def as_train(vehicle: Car | Train) -> Train:
    """A train from a car or a train (solvers accept both)."""
    if isinstance(vehicle, Train):
        return vehicle
    if isinstance(vehicle, Car):
        return Train.single(vehicle)
    raise GuidewayValueError("vehicle", vehicle, "must be a guideway.Car or guideway.Train")
