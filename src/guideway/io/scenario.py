"""Scenario files (TOML) for ``guideway run``: schema, validation and conversion to models.

Example (every key; see ``examples/two_suspension_model_iv.toml``)::

    [suspension]            # the car's total suspension, as in [NMI92 Table 2.1]
    model = "IV"
    f_s_hz = 1.0
    zeta_s = 0.25
    f_u_hz = 5.0            # Models II-IV
    zeta_u = 0.25           # Models III-IV
    zeta_a = 0.25           # Models I and IV
    mass_ratio = 0.25       # Models II-IV

    [vehicle]
    sprung_mass_kg = 40380.0         # the body m_s; or total_mass_kg = 53840.0 (m_s + m_u,
                                     # converted with suspension.mass_ratio)
    suspension_positions_m = [10.0, -10.0]
    pitch_inertia_kg_m2 = 1.4537e6   # required unless one suspension at 0
    pad_length_m = 3.75              # optional finite pads [PH 10]
    length_m = 25.0                  # optional: suspensions must lie on the body

    [train]                 # optional: identical cars
    cars = 3
    car_spacing_m = 25.0

    [operation]
    speed_m_per_s = 125.0

    [roughness]             # random roughness (optional if a [[profile]] is given)
    coefficient_m = 6.1e-8
    exponent = 2.0
    seed = 0                # the sampled realisation used on a flexible [guideway]
    # spectrum = "FRA6"     # instead of coefficient_m/exponent: a named spectrum
    #                       # (FRA1-6, german_low/high, ISO8608_A-H, nmi92; docs/comfort.md)

    [comfort]               # optional: today's comfort standards (needs [roughness])
    standards = ["iso2631", "en12299", "sperling"]
    axes = ["z"]            # vertical only: guideway's vehicles have no x/y outputs

    [[profile]]             # span-periodic or measured profiles (optional, repeatable)
    type = "step"           # "step" | "ramp" | "camber" | "measured"
    span_length_m = 25.0
    step_height_m = 0.01    # step; ramp: slope = 1e-3; camber: camber_m, shape
    pattern = [0.5, -0.5]   # step: span heights / h; ramp: pier heights / (s L)
    # type = "measured": csv = "profile.csv" (distance_m, elevation_m; a header may name
    # other units: distance_mm, elevation_mm, ... see docs/files.md), time_step_s

    [guideway]              # optional: a flexible guideway (coupled run)
    span_length_m = 25.0
    y_star_m = 0.005        # two of y_star_m, f_star_hz, bending_stiffness_n_m2,
    f_star_hz = 9.4         # mass_per_length_kg_m (see GUIDEWAY_ALTERNATIVES)
    spans_per_beam = 1      # 2: two-span continuous beams
    n_beams = 10
    n_modes = 6
    damping_ratio = 0.02    # or damping_ratios = [...] (one per mode), or Rayleigh:
                            # rayleigh_alpha_per_s, rayleigh_beta_s, or
                            # rayleigh_ratios = [[1, 0.02], [4, 0.03]] ([mode, ratio] x 2)
    precamber_m = 0.0
    # pier_stiffness_n_per_m = 1e9   (elastic intermediate piers)

    [tolerance]             # for `guideway tolerance`
    acc_limit_g = 0.04
    gap_limit_m = 0.005     # optional

    [outputs]
    band_hz = [0.1, 80.0]
    third_octave = true
    standard_gravity = 9.81
    points_m = []
    formats = ["csv", "netcdf"]
    plots = false

Errors name the key (``suspension.zeta_s``), the value and what is allowed, and suggest the
closest key for a typo.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    create_model,
    model_validator,
)

from guideway.errors import (
    GuidewayValueError,
    InputFileError,
    ScenarioError,
    check_positive,
    closest_match,
)
from guideway.files import read_text
from guideway.models.beams import ContinuousBeam, Guideway, RayleighDamping, Span
from guideway.models.measured import MeasuredProfile
from guideway.models.profiles import RandomRoughness
from guideway.models.span_profiles import (
    CamberProfile,
    PeriodicProfile,
    RampProfile,
    StepProfile,
    superpose,
)
from guideway.models.spectra import get_spectrum
from guideway.models.suspension import SuspensionDesign
from guideway.models.topologies import Parameter, lookup, registered
from guideway.models.vehicle import Car, Train

__all__ = ["Scenario", "load_scenario", "parse_scenario"]


def _bounded(
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    unit: str = "",
    why: str = "",
) -> AfterValidator:
    """A check that a (finite) number lies in its allowed range, with a message that says
    the range (and why, for "plausible" bounds beyond which a model makes no sense)."""

    def check(value: float) -> float:
        too_low = low is not None and (value <= low if low_open else value < low)
        too_high = high is not None and value > high
        if too_low or too_high:
            lo = "-inf" if low is None else f"{low:g}"
            hi = "inf" if high is None else f"{high:g}"
            bracket = "(" if low_open or low is None else "["
            tail = f" {unit}" if unit else ""
            raise ValueError(
                f"must be in {bracket}{lo}, {hi}]{tail}" + (f" ({why})" if why else "")
            )
        return value

    return AfterValidator(check)


def _list_to_tuple(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _distinct(value: list[Any]) -> list[Any]:
    if len(set(value)) != len(value):
        raise ValueError("each entry may appear once")
    return value


_POSITIVE = _bounded(0.0, None, low_open=True)
Positive = Annotated[float, _POSITIVE]
Ratio = Annotated[float, _bounded(0.0, 10.0, why="a damping ratio")]
Length = Annotated[float, _bounded(0.0, 10_000.0, low_open=True, unit="m")]
#: spans shorter than 1 m are no guideway (and overflow the span-periodic harmonics)
SpanLength = Annotated[float, _bounded(1.0, 10_000.0, unit="m", why="a guideway span")]
Position = Annotated[float, _bounded(-1000.0, 1000.0, unit="m from the c.g.")]
Elevation = Annotated[float, _bounded(-1.0, 1.0, unit="m", why="a guideway irregularity")]
TimeStep = Annotated[float, _bounded(0.0, 1.0, low_open=True, unit="s")]


class _Strict(BaseModel):
    """No coercion: a number must be written as a number (not ``"125"``, not ``true``), an
    integer as an integer, every number finite (no ``inf``/``nan``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class SuspensionSection(_Strict):
    """``[suspension]``: ``model`` names a registered topology, the other keys are the
    design parameters of the registered topologies. The keys, their types and bounds are
    derived from the registry (:mod:`guideway.models.topologies`): validating this class
    validates with :func:`suspension_section`, built for the topologies registered now."""

    model: str

    @model_validator(mode="wrap")
    @classmethod
    def _by_registry(cls, data: Any, handler: Any) -> Any:
        if cls is SuspensionSection:
            return suspension_section().model_validate(data)
        return handler(data)

    @classmethod
    def resolved(cls) -> type[SuspensionSection]:
        """The class with the keys of the topologies registered now."""
        return suspension_section() if cls is SuspensionSection else cls

    def __reduce__(self) -> Any:
        # the schema class is built at run time: pickle the keys as given, rebuild on load
        return (_section_from, (self.model_dump(exclude_unset=True),))

    def parameters(self) -> dict[str, Any]:
        """The design parameters given (keys set in the file, ``model`` excluded)."""
        return {k: getattr(self, k) for k in self.model_fields_set if k != "model"}


def _section_from(data: dict[str, Any]) -> SuspensionSection:
    return suspension_section().model_validate(data)


def resolve_section(annotation: Any) -> Any:
    """``annotation``, or for ``[suspension]`` the class with the registry's keys now."""
    if isinstance(annotation, type) and issubclass(annotation, SuspensionSection):
        return annotation.resolved()
    return annotation


def _parameter_type(p: Parameter) -> Any:
    """The scenario key's type and bounds for a topology parameter (by its kind)."""
    unit = "" if p.unit == "-" else p.unit
    if p.kind == "ratio":
        return Ratio
    if p.kind == "fraction":  # checked by the model: must be in (0, 1)
        return float
    low_open = p.kind == "positive"
    return Annotated[float, _bounded(0.0, p.high, low_open=low_open, unit=unit)]


_SECTIONS: dict[tuple[tuple[str, int], ...], type[SuspensionSection]] = {}


def suspension_section() -> type[SuspensionSection]:
    """The ``[suspension]`` schema of the registered topologies: ``model`` one of their
    names; every parameter of any of them a key (required if every model requires it),
    with the bounds of its kind (:class:`~guideway.models.topologies.Parameter`)."""
    names = registered()
    key = tuple((n, id(lookup(n))) for n in names)
    if key not in _SECTIONS:
        topologies = [lookup(n) for n in names]
        params: dict[str, Parameter] = {}
        for t in topologies:
            params.update({p.name: p for p in t.design_parameters if p.name not in params})
        order = [f.name for f in dataclasses.fields(SuspensionDesign)]
        ranked = sorted(params, key=lambda n: order.index(n) if n in order else len(order))
        fields: dict[str, Any] = {"model": (Literal[tuple(names)], ...)}
        for name in ranked:
            p = params[name]
            every = all(
                any(q.name == name and q.required for q in t.design_parameters) for t in topologies
            )
            fields[name] = (_parameter_type(p), ...) if every else (
                _parameter_type(p) | None, p.default
            )  # fmt: skip
        _SECTIONS[key] = create_model(
            "SuspensionSection", __base__=SuspensionSection, __doc__=SuspensionSection.__doc__,
            **fields,
        )  # fmt: skip
    return _SECTIONS[key]


class VehicleSection(_Strict):
    sprung_mass_kg: (
        Annotated[float, _bounded(1.0, 1e7, unit="kg", why="a plausible vehicle body mass")] | None
    ) = None
    total_mass_kg: (
        Annotated[float, _bounded(1.0, 1e7, unit="kg", why="a plausible vehicle mass")] | None
    ) = None
    suspension_positions_m: Annotated[list[Position], Field(min_length=1)] = Field(
        default_factory=lambda: [0.0]
    )
    pitch_inertia_kg_m2: (
        Annotated[float, _bounded(1e-3, 1e12, unit="kg m^2", why="a plausible pitch inertia")]
        | None
    ) = None
    pad_length_m: Annotated[float, _bounded(0.0, 1000.0, low_open=True, unit="m")] | None = None
    length_m: Annotated[float, _bounded(0.0, 2000.0, low_open=True, unit="m")] | None = None
    cg_offset_m: Position = 0.0


class TrainSection(_Strict):
    cars: Annotated[int, _bounded(1, None)] = 1
    car_spacing_m: Length = 25.0


class OperationSection(_Strict):
    """``speed_m_per_s`` is a magnitude (> 0); the car travels nose first towards +x unless
    ``direction = "reverse"`` (tail first: its own positions are mirrored)."""

    speed_m_per_s: Annotated[
        float,
        _bounded(
            0.001, 1000.0, unit="m/s",
            why='a magnitude, at least 1 mm/s (slower is standing still); to run the car '
            'tail first set operation.direction = "reverse"',
        ),
    ]  # fmt: skip
    direction: Literal["forward", "reverse"] = "forward"


class RoughnessSection(_Strict):
    coefficient_m: Annotated[
        float, _bounded(0.0, 1e-2, low_open=True, unit="m", why="a plausible roughness")
    ] = 6.1e-8
    exponent: float = 2.0
    seed: Annotated[int, _bounded(0, 2**63 - 1)] = 0
    spectrum: str | None = None


Standard = Literal["iso2631", "en12299", "sperling"]


def _all_standards() -> list[Standard]:
    return ["iso2631", "en12299", "sperling"]


def _check_axes(value: list[str]) -> list[str]:
    for axis in value:
        if axis != "z":
            raise ValueError(
                f"axis {axis!r} is not available: guideway's vehicles are vertical-only "
                "(heave and pitch), so only 'z' is computed (EN 12299 N_MV then in its "
                "simplified vertical-only form)"
            )
    return value


class ComfortSection(_Strict):
    standards: Annotated[
        list[Standard], Field(min_length=1),
        AfterValidator(_distinct),
    ] = Field(default_factory=lambda: _all_standards())  # fmt: skip
    axes: Annotated[
        list[str], Field(min_length=1), AfterValidator(_distinct), AfterValidator(_check_axes)
    ] = Field(default_factory=lambda: ["z"])


Pattern = Annotated[
    list[Annotated[float, _bounded(-100.0, 100.0)]], Field(min_length=1, max_length=10_000)
]


class StepSection(_Strict):
    type: Literal["step"]
    span_length_m: SpanLength = 25.0
    step_height_m: Elevation = 0.01
    pattern: Pattern = Field(default_factory=lambda: [0.5, -0.5])


class RampSection(_Strict):
    type: Literal["ramp"]
    span_length_m: SpanLength = 25.0
    slope: Annotated[float, _bounded(-0.1, 0.1, why="a plausible pier misalignment slope")] = 1e-3
    pattern: Pattern = Field(default_factory=lambda: [0.5, -0.5])


class CamberSection(_Strict):
    type: Literal["camber"]
    span_length_m: SpanLength = 25.0
    camber_m: Elevation = 0.01
    shape: Literal["parabolic", "sine"] = "parabolic"


class MeasuredSection(_Strict):
    type: Literal["measured"]
    csv: str
    time_step_s: TimeStep | None = None


ProfileSection = Annotated[
    StepSection | RampSection | CamberSection | MeasuredSection, Field(discriminator="type")
]
PROFILE_SECTIONS: dict[str, type[BaseModel]] = {
    "step": StepSection,
    "ramp": RampSection,
    "camber": CamberSection,
    "measured": MeasuredSection,
}


#: the ways ``[guideway]`` may define its span: exactly one of these pairs of keys. ``y*``
#: is for the weight ``W`` of one car, its total mass (body and magnet modules) times ``g``
#: (docs/models.md §5.1): ``EI = 2 W L^3 / (pi^4 y*)``, ``rho_a = EI (pi / (2 L^2 f*))^2``.
GUIDEWAY_ALTERNATIVES: tuple[tuple[str, str], ...] = (
    ("y_star_m", "f_star_hz"),
    ("f_star_hz", "mass_per_length_kg_m"),
    ("y_star_m", "mass_per_length_kg_m"),
    ("bending_stiffness_n_m2", "mass_per_length_kg_m"),
    ("bending_stiffness_n_m2", "f_star_hz"),
)
_SPAN_KEYS = ("y_star_m", "f_star_hz", "bending_stiffness_n_m2", "mass_per_length_kg_m")


def span_section_properties(
    values: dict[str, float | None], span_length_m: float, vehicle_weight_n: float
) -> tuple[float, float]:
    """``(EI [N m^2], rho_a [kg/m])`` from the keys of ``[guideway]`` that define the span:
    exactly one pair of :data:`GUIDEWAY_ALTERNATIVES` (the one validator of these keys; the
    error names what was given and lists the valid pairs)."""
    given = tuple(k for k in _SPAN_KEYS if values.get(k) is not None)
    pairs = {frozenset(p) for p in GUIDEWAY_ALTERNATIVES}
    if frozenset(given) not in pairs:
        listed = "; ".join(" + ".join(p) for p in GUIDEWAY_ALTERNATIVES)
        shown = ", ".join(given) if given else "none of them"
        within = next((p for p in GUIDEWAY_ALTERNATIVES if set(p) <= set(given)), None)
        if within is not None:  # a valid pair and more: name the key that would be ignored
            extra = next(k for k in given if k not in within)
            raise ScenarioError(
                f"guideway.{extra}", values[extra],
                f"the span is already given by {within[0]} + {within[1]}: give exactly one of "
                f"these pairs of keys, not both a pair and another key: {listed} "
                f"(given: {shown})",
            )  # fmt: skip
        raise ScenarioError(
            f"guideway.{given[0]}" if given else "guideway",
            values[given[0]] if given else None,
            f"the span needs exactly one of these pairs of keys: {listed} (given: {shown})",
        )
    length = check_positive("span_length_m", span_length_m)
    weight = check_positive("vehicle_weight_n", vehicle_weight_n)
    v = {k: check_positive(k, values[k]) for k in given}
    if "bending_stiffness_n_m2" in v:
        ei = v["bending_stiffness_n_m2"]
    elif "y_star_m" in v:
        ei = 2.0 * weight * length**3 / (np.pi**4 * v["y_star_m"])
    else:  # f* and rho_a
        ei = v["mass_per_length_kg_m"] * (2.0 * length**2 * v["f_star_hz"] / np.pi) ** 2
    if "mass_per_length_kg_m" in v:
        rho = v["mass_per_length_kg_m"]
    else:
        rho = ei * (np.pi / (2.0 * length**2 * v["f_star_hz"])) ** 2
    return float(ei), float(rho)


class GuidewaySection(_Strict):
    """A flexible guideway: a chain of beams (docs/models.md §5). The span is given by one
    pair of :data:`GUIDEWAY_ALTERNATIVES` (``y_star_m`` with ``f_star_hz``, the study's
    scales; ``f_star_hz`` with ``mass_per_length_kg_m``; ... ); ``y*`` is for the total
    mass of one car."""

    span_length_m: SpanLength = 25.0
    y_star_m: Annotated[float, _bounded(0.0, 1.0, low_open=True, unit="m")] | None = None
    f_star_hz: Annotated[float, _bounded(0.0, 1000.0, low_open=True, unit="Hz")] | None = None
    bending_stiffness_n_m2: (
        Annotated[float, _bounded(1e3, 1e15, unit="N m^2", why="a plausible girder stiffness")]
        | None
    ) = None
    mass_per_length_kg_m: (
        Annotated[float, _bounded(1.0, 1e6, unit="kg/m", why="a plausible girder mass")] | None
    ) = None
    spans_per_beam: Annotated[int, _bounded(1, 100)] = 1
    n_beams: Annotated[int, _bounded(1, None)] = 10
    n_modes: Annotated[int, _bounded(1, None)] = 6
    # 0.02 unless per-mode (damping_ratios) or Rayleigh (rayleigh_*) damping is given
    damping_ratio: Annotated[float, _bounded(0.0, 1.0)] | None = None
    damping_ratios: list[Annotated[float, _bounded(0.0, 1.0)]] | None = None
    rayleigh_alpha_per_s: Annotated[float, _bounded(0.0, None, unit="1/s")] | None = None
    rayleigh_beta_s: Annotated[float, _bounded(0.0, None, unit="s")] | None = None
    rayleigh_ratios: list[list[float]] | None = None  # [[mode, ratio], [mode, ratio]]
    pier_stiffness_n_per_m: (
        Annotated[float, _bounded(1e3, 1e15, unit="N/m", why="a plausible pier stiffness")] | None
    ) = None
    precamber_m: Elevation = 0.0
    time_step_s: TimeStep | None = None


def _beam_damping(g: GuidewaySection) -> tuple[RayleighDamping | None, tuple[float, ...] | None]:
    """``[guideway]`` beam damping: one ``damping_ratio``, per-mode ``damping_ratios``, or
    Rayleigh (``rayleigh_alpha_per_s`` / ``rayleigh_beta_s``, or ``rayleigh_ratios`` =
    ``[[mode, ratio], [mode, ratio]]``); at most one of the three."""
    rayleigh_keys = [k for k in ("rayleigh_alpha_per_s", "rayleigh_beta_s", "rayleigh_ratios")
                     if getattr(g, k) is not None]  # fmt: skip
    given = [k for k in ("damping_ratio", "damping_ratios") if getattr(g, k) is not None]
    given += rayleigh_keys[:1]
    if len(given) > 1:
        raise ScenarioError(
            f"guideway.{given[1]}", getattr(g, given[1]),
            f"give one beam damping: damping_ratio, damping_ratios or rayleigh_* "
            f"(also given: {given[0]})",
        )  # fmt: skip
    if g.rayleigh_ratios is not None:
        if g.rayleigh_alpha_per_s is not None or g.rayleigh_beta_s is not None:
            raise ScenarioError(
                "guideway.rayleigh_ratios", g.rayleigh_ratios,
                "give rayleigh_ratios or rayleigh_alpha_per_s/rayleigh_beta_s, not both",
            )  # fmt: skip
        pairs = g.rayleigh_ratios
        if len(pairs) != 2 or any(len(pair) != 2 for pair in pairs):
            raise ScenarioError(
                "guideway.rayleigh_ratios", pairs, "must be two [mode, ratio] pairs"
            )
        for pair in pairs:
            if pair[0] != int(pair[0]):
                raise ScenarioError(
                    "guideway.rayleigh_ratios", pairs, "the modes must be whole numbers (1 = first)"
                )
        (m1, z1), (m2, z2) = ((int(a), b) for a, b in pairs)
        rayleigh = _field_errors("guideway", lambda: RayleighDamping.from_ratios(m1, z1, m2, z2))
        return rayleigh, None
    if rayleigh_keys:
        alpha = g.rayleigh_alpha_per_s or 0.0
        beta = g.rayleigh_beta_s or 0.0
        return _field_errors(
            "guideway", lambda: RayleighDamping(alpha_per_s=alpha, beta_s=beta)
        ), None
    if g.damping_ratios is not None:
        return None, tuple(g.damping_ratios)
    return None, None


class ToleranceSection(_Strict):
    acc_limit_g: Annotated[float, _bounded(0.0, 10.0, low_open=True, unit="g")] = 0.04
    gap_limit_m: Annotated[float, _bounded(0.0, 1.0, low_open=True, unit="m")] | None = None


def _default_formats() -> list[Literal["csv", "netcdf"]]:
    return ["csv", "netcdf"]


#: measured elevations beyond this are refused (a unit error, not a guideway)
MAX_PROFILE_ELEVATION_M = 100.0

#: the band the random-response quadrature is built for (ride comfort: ISO 2631 is 1-80 Hz)
BAND_LIMITS_HZ = (0.01, 1000.0)


def _check_band(value: tuple[float, float]) -> tuple[float, float]:
    low, high = value
    lo_lim, hi_lim = BAND_LIMITS_HZ
    if not (lo_lim <= low < high <= hi_lim):
        raise ValueError(
            f"needs [low, high] with {lo_lim:g} <= low < high <= {hi_lim:g} Hz "
            "(the range the random-response solver integrates reliably)"
        )
    return value


class OutputsSection(_Strict):
    band_hz: Annotated[
        tuple[float, float], BeforeValidator(_list_to_tuple), AfterValidator(_check_band)
    ] = (0.1, 80.0)
    third_octave: bool = True
    standard_gravity: Annotated[float, _bounded(0.0, 100.0, low_open=True, unit="m/s^2")] = 9.81
    points_m: Annotated[list[Position], Field(max_length=1_000_000)] = Field(default_factory=list)
    formats: Annotated[
        list[Literal["csv", "netcdf"]], Field(min_length=1), AfterValidator(_distinct)
    ] = Field(default_factory=_default_formats)
    plots: bool = False


class MagnetsSection(_Strict):
    """``[magnets]``: the car's suspensions as EMS or EDS magnets, run nonlinearly in the
    time domain (:mod:`guideway.io.magnet_scenario` builds and checks them; the keys of the
    other type are refused)."""

    type: Literal["ems", "eds"]
    model: Literal["nonlinear", "linearised", "equivalent"] = "nonlinear"
    duration_s: Annotated[float, _bounded(0.0, 3600.0, low_open=True, unit="s")] | None = None
    output_step_s: Annotated[float, _bounded(1e-5, 0.1, unit="s")] = 1e-3
    touchdown_clearance_m: Annotated[float, _bounded(0.0, 1.0, unit="m")] = 0.0
    gap_thresholds_m: Annotated[
        list[Annotated[float, _bounded(0.0, 1.0, low_open=True, unit="m")]],
        Field(min_length=1, max_length=20), AfterValidator(_distinct),
    ] = Field(default_factory=lambda: [0.001, 0.002, 0.005])  # fmt: skip
    # EMS
    force_constant_n_m2_per_a2: (
        Annotated[float, _bounded(0.0, 1e6, low_open=True, unit="N m^2/A^2")] | None
    ) = None
    resistance_ohm: Annotated[float, _bounded(0.0, 1e6, low_open=True, unit="ohm")] | None = None
    nominal_gap_m: Annotated[float, _bounded(0.0, 1.0, low_open=True, unit="m")] | None = None
    voltage_limit_v: Annotated[float, _bounded(0.0, 1e6, low_open=True, unit="V")] | None = None
    current_bandwidth_hz: Annotated[float, _bounded(1.0, 1e5, unit="Hz")] = 1000.0
    leakage_inductance_h: Annotated[float, _bounded(0.0, 1e3, unit="H")] = 0.0
    saturation_current_per_gap_a_per_m: (
        Annotated[float, _bounded(0.0, 1e9, low_open=True, unit="A/m")] | None
    ) = None
    integral_gain_a_per_m_s: Annotated[float, _bounded(-1e9, 1e9, unit="A/(m s)")] = 0.0
    # EDS
    characteristic_speed_m_per_s: (
        Annotated[float, _bounded(0.0, 1000.0, low_open=True, unit="m/s")] | None
    ) = None
    field_wavelength_m: Annotated[float, _bounded(0.0, 100.0, low_open=True, unit="m")] | None = (
        None
    )
    speeds_m_per_s: Annotated[
        list[Annotated[float, _bounded(0.001, 1000.0, unit="m/s")]],
        Field(min_length=1, max_length=100), AfterValidator(_distinct),
    ] | None = None  # fmt: skip


class LimitsSection(_Strict):
    """Resource limits checked against an estimate before a run allocates anything
    (:func:`guideway.io.limits.estimate_run`). The defaults fit a 2-core / 24 GB machine
    running two workers; raise them here for a bigger machine."""

    max_memory_gb: Annotated[float, _bounded(0.0, 1e5, low_open=True, unit="GB")] = 4.0
    max_time_steps: Annotated[int, _bounded(1, None)] = 5_000_000
    max_state_steps: Annotated[int, _bounded(1, None)] = 2_000_000_000
    max_cars: Annotated[int, _bounded(1, None)] = 1_000
    max_output_points: Annotated[int, _bounded(0, None)] = 10_000
    max_beams: Annotated[int, _bounded(1, None)] = 10_000
    max_beam_modes: Annotated[int, _bounded(1, None)] = 200


class Scenario(_Strict):
    """A validated scenario: one car (or a train of identical cars) on random roughness."""

    name: str = "scenario"
    suspension: SuspensionSection
    vehicle: VehicleSection
    operation: OperationSection
    train: TrainSection = Field(default_factory=TrainSection)
    roughness: RoughnessSection | None = None
    comfort: ComfortSection | None = None
    profile: list[ProfileSection] = Field(default_factory=list)
    tolerance: ToleranceSection = Field(default_factory=ToleranceSection)
    guideway: GuidewaySection | None = None
    outputs: OutputsSection = Field(default_factory=OutputsSection)
    limits: LimitsSection = Field(default_factory=LimitsSection)
    magnets: MagnetsSection | None = None

    def design(self) -> SuspensionDesign:
        s = self.suspension
        values = s.parameters()
        speed_key = _field_errors("suspension", lambda: lookup(s.model)).speed_parameter
        if speed_key is not None:  # a speed-dependent model is linearised at the run speed
            v = self.operation.speed_m_per_s
            given = values.setdefault(speed_key, v)
            if given != v:
                raise ScenarioError(
                    f"suspension.{speed_key}", given,
                    f"must equal operation.speed_m_per_s = {v:g}: Model {s.model} is "
                    "linearised at the speed it runs at",
                    f"omit suspension.{speed_key} to take the operation speed",
                )  # fmt: skip
        return _field_errors(
            "suspension",
            lambda: SuspensionDesign.from_parameters(s.model, values),
        )

    @property
    def _mirror(self) -> float:
        return -1.0 if self.operation.direction == "reverse" else 1.0

    def output_points_m(self) -> tuple[float, ...]:
        """``outputs.points_m`` in the direction of travel (mirrored for ``reverse``)."""
        return tuple(self._mirror * x + 0.0 for x in self.outputs.points_m)

    def vehicle_model(self) -> Train:
        """The train as it travels (towards +x; a ``reverse`` car is mirrored)."""
        v = self.vehicle
        design = self.design()
        sign = self._mirror
        positions = [sign * x + 0.0 for x in v.suspension_positions_m]
        try:
            car = Car.with_equal_shares(
                design=design,
                sprung_mass=v.sprung_mass_kg,
                total_mass_kg=v.total_mass_kg,
                positions_m=positions,
                pitch_inertia=v.pitch_inertia_kg_m2,
                pad_length_m=v.pad_length_m,
                length_m=v.length_m,
                cg_offset_m=sign * v.cg_offset_m + 0.0,
                name=self.name,
            )
        except GuidewayValueError as exc:
            if exc.field.startswith("mounts["):
                # the car sorts its suspensions front first: name the entry as written
                index = positions.index(exc.value) if exc.value in positions else None
                key = (
                    f"vehicle.suspension_positions_m[{index}]"
                    if index is not None
                    else "vehicle.suspension_positions_m"
                )
                value = v.suspension_positions_m[index] if index is not None else exc.value
                raise ScenarioError(key, value, exc.allowed, exc.hint) from None
            topology = design.topology
            if exc.field in {p.name for p in topology.design_parameters}:
                # a design checked for the weight it carries (an EMS voltage limit, an EDS
                # speed...), named as the user wrote it (the speed: operation's by default)
                key = f"suspension.{exc.field}"
                if exc.field == topology.speed_parameter and exc.field not in (
                    self.suspension.parameters()
                ):
                    key = "operation.speed_m_per_s"
                raise ScenarioError(key, exc.value, exc.allowed, exc.hint) from None
            key = _KEY_ALIASES.get(("vehicle", exc.field), exc.field)
            raise ScenarioError(f"vehicle.{key}", exc.value, exc.allowed, exc.hint) from None
        front, rear = _body_extent(car)
        for i, x in enumerate(self.outputs.points_m):
            if not rear - 1e-9 <= sign * x <= front + 1e-9:
                lo, hi = sorted((sign * rear + 0.0, sign * front + 0.0))
                raise ScenarioError(
                    f"outputs.points_m[{i}]", x,
                    f"an output point must lie on the car body, within [{lo:g}, {hi:g}] m of "
                    "the c.g." + ("" if v.length_m else " (the suspensions' extent; give "
                    "vehicle.length_m for a longer body)"),
                )  # fmt: skip
        return _field_errors(
            "train", lambda: Train.of_identical_cars(car, self.train.cars, self.train.car_spacing_m)
        )

    def roughness_model(self) -> Any:
        """The random roughness (``RandomRoughness``) or the named spectrum, or None."""
        r = self.roughness
        if r is None:
            return None
        if r.spectrum is not None:
            clash = sorted({"coefficient_m", "exponent"} & r.model_fields_set)
            if clash:
                raise ScenarioError(
                    f"roughness.{clash[0]}",
                    getattr(r, clash[0]),
                    "cannot be combined with roughness.spectrum (a named spectrum carries "
                    "its own constants)",
                )
            try:
                return get_spectrum(r.spectrum)
            except GuidewayValueError as exc:
                raise ScenarioError(
                    "roughness.spectrum", r.spectrum, exc.allowed, exc.hint
                ) from None
        return _field_errors(
            "roughness",
            lambda: RandomRoughness(roughness_coefficient=r.coefficient_m, exponent=r.exponent),
        )

    def guideway_model(self, vehicle_weight_n: float) -> Guideway | None:
        """The flexible guideway of ``[guideway]``, or None for a rigid guideway."""
        g = self.guideway
        if g is None:
            return None
        _refuse_ignored_guideway_keys(g)
        rayleigh, per_mode = _beam_damping(g)
        zeta = 0.02 if g.damping_ratio is None else g.damping_ratio
        values = {k: getattr(g, k) for k in _SPAN_KEYS}
        try:
            ei, rho = span_section_properties(values, g.span_length_m, vehicle_weight_n)
        except ScenarioError:
            raise
        except GuidewayValueError as exc:
            raise ScenarioError(f"guideway.{exc.field}", exc.value, exc.allowed) from None
        span = _field_errors("guideway", lambda: Span(
            span_length_m=g.span_length_m, bending_stiffness_n_m2=ei,
            mass_per_length_kg_m=rho, damping_ratio=zeta))  # fmt: skip
        beam = _field_errors("guideway", lambda: ContinuousBeam(
            span=span, n_spans=g.spans_per_beam, n_modes=g.n_modes,
            pier_stiffness_n_per_m=g.pier_stiffness_n_per_m, damping_ratios=per_mode,
            rayleigh=rayleigh))  # fmt: skip
        return _field_errors(
            "guideway",
            lambda: Guideway(beam=beam, n_beams=g.n_beams, precamber_m=g.precamber_m),
        )

    def periodic_profiles(self) -> list[PeriodicProfile]:
        """The span-periodic ``[[profile]]`` entries, in file order."""
        out: list[PeriodicProfile] = []
        for i, p in enumerate(self.profile):
            section = f"profile[{i}]"
            if isinstance(p, StepSection):
                build: Any = lambda p=p: StepProfile(  # noqa: E731
                    span_length_m=p.span_length_m,
                    step_height_m=p.step_height_m,
                    pattern=tuple(p.pattern),
                )
            elif isinstance(p, RampSection):
                build = lambda p=p: RampProfile(  # noqa: E731
                    span_length_m=p.span_length_m, slope=p.slope, pattern=tuple(p.pattern)
                )
            elif isinstance(p, CamberSection):
                build = lambda p=p: CamberProfile(  # noqa: E731
                    span_length_m=p.span_length_m, camber_m=p.camber_m, shape=p.shape
                )
            else:
                continue
            out.append(_field_errors(section, build))
        return out

    def periodic_profile(self) -> PeriodicProfile | None:
        """The sum of the span-periodic profiles, or None."""
        parts = self.periodic_profiles()
        if not parts:
            return None
        if len(parts) == 1:
            return parts[0]
        return _field_errors("profile", lambda: superpose(*parts))

    def measured_profile(self) -> tuple[MeasuredProfile, float | None] | None:
        """The measured profile and its time step, or None (at most one is allowed)."""
        measured = [(i, p) for i, p in enumerate(self.profile) if isinstance(p, MeasuredSection)]
        if not measured:
            return None
        if len(measured) > 1:
            raise ScenarioError(
                f"profile[{measured[1][0]}].type",
                "measured",
                "only one measured profile is allowed",
            )
        i, p = measured[0]
        prof = _field_errors(f"profile[{i}].csv", lambda: MeasuredProfile.from_csv(p.csv))
        peak = float(np.max(np.abs(prof.elevation_m))) if prof.elevation_m.size else 0.0
        if peak > MAX_PROFILE_ELEVATION_M:
            raise ScenarioError(
                f"profile[{i}].csv", p.csv,
                f"has elevations up to {peak:.3g} m; a guideway profile must stay within "
                f"+-{MAX_PROFILE_ELEVATION_M:g} m (elevation_m is in metres)",
            )  # fmt: skip
        return prof, p.time_step_s


def _refuse_ignored_guideway_keys(g: GuidewaySection) -> None:
    """Keys that would otherwise be silently ignored: a pier stiffness on beams without
    intermediate piers. (More span keys than one pair of :data:`GUIDEWAY_ALTERNATIVES` are
    refused by :func:`span_section_properties`, the one validator of the span keys.)"""
    if g.pier_stiffness_n_per_m is not None and g.spans_per_beam == 1:
        raise ScenarioError(
            "guideway.pier_stiffness_n_per_m", g.pier_stiffness_n_per_m,
            "a beam of one span (spans_per_beam = 1) has no intermediate piers; remove "
            "pier_stiffness_n_per_m or set spans_per_beam >= 2",
        )  # fmt: skip


#: (section, name in the model) -> the key a scenario file uses
_KEY_ALIASES = {
    ("vehicle", "sprung_mass"): "sprung_mass_kg",
    ("vehicle", "pitch_inertia"): "pitch_inertia_kg_m2",
    ("vehicle", "positions_m"): "suspension_positions_m",
    ("vehicle", "mounts"): "suspension_positions_m",
    ("roughness", "roughness_coefficient"): "coefficient_m",
    ("train", "spacing_m"): "car_spacing_m",
    ("train", "n_cars"): "cars",
    ("guideway", "n_spans"): "spans_per_beam",
    ("guideway", "vehicle_weight_n"): "y_star_m",
    ("suspension", "sprung_mass"): "vehicle.sprung_mass_kg",
}


def _body_extent(car: Car) -> tuple[float, float]:
    """(front, rear) of the car body [m from the c.g.]: the body length if given, else the
    suspensions and their pads."""
    if car.length_m is not None:
        return 0.5 * car.length_m + car.cg_offset_m, -(0.5 * car.length_m - car.cg_offset_m)
    front = max(m.position_m + 0.5 * (m.pad_length_m or 0.0) for m in car.mounts)
    rear = min(m.position_m - 0.5 * (m.pad_length_m or 0.0) for m in car.mounts)
    return front, rear


def _field_errors(section: str, build: Any) -> Any:
    try:
        return build()
    except InputFileError as exc:  # the file itself: the key names it, not the file's field
        raise ScenarioError(section, exc.value, exc.allowed, exc.hint) from None
    except GuidewayValueError as exc:
        key = _KEY_ALIASES.get((section.partition("[")[0], exc.field), exc.field)
        full = key if "." in key else f"{section}.{key}"
        raise ScenarioError(full, exc.value, exc.allowed, exc.hint) from None


def _section_fields(path: tuple[Any, ...]) -> list[str]:
    if len(path) >= 3 and path[0] == "profile" and path[2] in PROFILE_SECTIONS:
        return list(PROFILE_SECTIONS[path[2]].model_fields)
    model: Any = Scenario
    for part in path:
        field = model.model_fields.get(part)
        if field is None:
            return []
        model = field.annotation
        for arg in getattr(model, "__args__", ()):  # Optional[Section]
            model = arg if hasattr(arg, "model_fields") else model
        model = resolve_section(model)
    return list(getattr(model, "model_fields", {}).keys())


def _key(loc: tuple[Any, ...]) -> str:
    """A pydantic error location as the key is written: ``profile[1].camber_m``,
    ``vehicle.suspension_positions_m[0]`` (union tags such as ``step`` dropped)."""
    out = ""
    parts = list(loc)
    if len(parts) >= 3 and parts[0] == "profile" and parts[2] in PROFILE_SECTIONS:
        del parts[2]
    for part in parts:
        if isinstance(part, int) or str(part).isdigit():
            out += f"[{part}]"
        elif "[" in str(part) or "-" in str(part):
            continue  # a validator or union tag, not a key
        else:
            out += ("." if out else "") + str(part)
    return out


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


_EXPECTED = {
    "float_type": "a number",
    "int_type": "a whole number",
    "bool_type": "true or false",
    "string_type": "a string",
    "list_type": "an array",
    "tuple_type": "an array",
    "model_type": "a table",
    "dict_type": "a table",
}


def _describe(err: Any, key: str) -> tuple[Any, str, str]:
    """(value, allowed, hint) for one pydantic error."""
    kind, value = err["type"], err.get("input")
    msg = str(err["msg"])
    if kind in _EXPECTED:
        expected = _EXPECTED[kind]
        hint = ""
        if isinstance(value, str) and kind in ("float_type", "int_type"):
            hint = f"write the number without quotes: {key.rpartition('.')[2]} = {value}"
        if kind == "int_type" and isinstance(value, float):
            return value, "must be a whole number (an integer, written without a decimal point)", ""
        return value, f"must be {expected}, not {_type_name(value)}", hint
    if kind == "finite_number":
        return value, "must be a finite number (not inf or nan)", ""
    if kind == "value_error":
        return value, msg.removeprefix("Value error, "), ""
    if kind == "too_short" and key.endswith("formats"):
        return value, "needs at least one of 'csv', 'netcdf'", ""
    if kind in ("too_short", "too_long"):
        return value, msg.lower().replace("list", "array"), ""
    return value, msg[:1].lower() + msg[1:], ""


def _translate(exc: ValidationError) -> ScenarioError:
    items: list[tuple[str, Any, str, str]] = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        key = _key(loc)
        if err["type"] == "extra_forbidden":
            str_loc = tuple(str(p) for p in loc)
            candidates = _section_fields(str_loc[:-1])
            guess = closest_match(str_loc[-1], candidates)
            allowed = f"unknown key; allowed keys here: {', '.join(candidates)}"
            prefix = key.rpartition(".")[0]
            hint = f"did you mean '{prefix + '.' if prefix else ''}{guess}'?" if guess else ""
            items.append((key, err.get("input"), allowed, hint))
        elif err["type"] == "missing":
            items.append((key, None, "is required", ""))
        elif err["type"] in ("union_tag_invalid", "union_tag_not_found"):
            ctx = err.get("ctx", {})
            tag = ctx.get("tag") if err["type"] == "union_tag_invalid" else None
            allowed = ", ".join(repr(t) for t in PROFILE_SECTIONS)
            entry = err.get("input")
            written = (
                [k for k in entry if str(k).lower() == "type"] if isinstance(entry, dict) else []
            )
            hint = f"keys are case-sensitive: write 'type', not {written[0]!r}" if written else ""
            items.append((f"{key}.type", tag, f"must be one of {allowed}", hint))
        else:
            items.append((key, *_describe(err, key)))
    return combined_error(items)


def combined_error(items: list[tuple[str, Any, str, str]]) -> ScenarioError:
    """One error for several problems: the first is the error's field; the message lists
    up to three problems, one a line, and counts the rest (at most five lines in all)."""
    error = ScenarioError(*items[0])
    if len(items) > 1:
        lines = [f"{len(items)} problems in the scenario:"]
        lines += [f"  - {ScenarioError(*item)}" for item in items[:3]]
        if len(items) > 3:
            lines.append(f"  - ... and {len(items) - 3} more")
        error.args = ("\n".join(lines),)
    return error


def parse_scenario(data: dict[str, Any], *, base_dir: Path | None = None) -> Scenario:
    """Validate a scenario dictionary (as read from TOML). Measured-profile CSV paths are
    taken relative to ``base_dir`` (the scenario file's folder).

    Also estimates the run's size and refuses it beyond the ``[limits]`` table
    (:mod:`guideway.io.limits`), before any large array is allocated.
    """
    from guideway.io.limits import check_counts, check_run_size

    data = dict(data)
    if isinstance(data.get("profile"), dict):
        data["profile"] = [data["profile"]]
    if base_dir is not None and isinstance(data.get("profile"), list):
        data["profile"] = [
            {**p, "csv": str(base_dir / p["csv"])}
            if isinstance(p, dict) and isinstance(p.get("csv"), str)
            else p
            for p in data["profile"]
        ]
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise _translate(exc) from None
    except RecursionError:
        raise ScenarioError(
            "scenario", "...", "is nested too deeply (arrays of arrays of ...)"
        ) from None
    check_counts(scenario)  # before a train of a million cars is built
    scenario.vehicle_model()  # domain checks (positions on the body, model constraints, ...)
    scenario.roughness_model()
    scenario.periodic_profile()
    scenario.measured_profile()
    scenario.guideway_model(9.81 * scenario.vehicle_model().cars[0].total_mass)
    if scenario.comfort is not None and scenario.roughness is None:
        raise ScenarioError(
            "comfort", "[comfort]", "needs [roughness] (the comfort metrics are random-response)"
        )
    if scenario.magnets is not None:
        from guideway.io.magnet_scenario import check_magnet_scenario

        check_magnet_scenario(scenario)
    if scenario.roughness is None and not scenario.profile and scenario.guideway is None:
        raise ScenarioError(
            "roughness",
            None,
            "a scenario needs [roughness], at least one [[profile]] or a flexible [guideway]",
        )
    check_run_size(scenario)
    return scenario


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a TOML scenario file."""
    p = Path(path)
    try:
        data = tomllib.loads(read_text(p, "scenario"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("scenario", str(p), f"is not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(
            "scenario", str(p), "is not valid TOML here: arrays or tables nested too deeply"
        ) from None
    data.setdefault("name", p.stem)
    return parse_scenario(data, base_dir=p.parent)
