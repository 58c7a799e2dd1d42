"""``[magnets]`` scenarios: the car's suspensions as EMS or EDS magnets, run nonlinearly in
the time domain (:func:`guideway.solvers.magnet_time_domain.simulate_magnet_train`).

The ``[suspension]`` table gives the target linear design, which the magnets are tuned to:
Model IV for ``type = "ems"`` (:meth:`EmsSuspension.from_design`: the gap controller's gains
so that the linearisation is that Model IV), Model II or III for ``type = "eds"``
(:meth:`EdsSuspension.from_design`: the lift constant from the high-speed gap
``g/(2 pi f_u)^2`` [NMI92 eq. 2.1]). ``[vehicle]`` and ``[train]`` place equal shares of
the body on the suspensions; the runs go over the span-periodic ``[[profile]]`` entries
(summed) on a rigid guideway, or on the flexible ``[guideway]``.

Example (``examples/ems_touchdown.toml``)::

    [magnets]
    type = "ems"                       # "ems" | "eds"
    model = "nonlinear"                # "nonlinear" | "linearised" | "equivalent"
    duration_s = 0.5                   # required on a rigid guideway
    output_step_s = 0.001
    touchdown_clearance_m = 0.0        # a gap at or below this is a touchdown
    gap_thresholds_m = [0.001, 0.002, 0.005]   # gap-exceedance statistics
    force_constant_n_m2_per_a2 = 0.0211        # EMS: k of F = k (i/g)^2
    resistance_ohm = 1.0
    nominal_gap_m = 0.01
    voltage_limit_v = 400.0
    # current_bandwidth_hz = 1000.0, leakage_inductance_h = 0.0,
    # saturation_current_per_gap_a_per_m, integral_gain_a_per_m_s = 0.0
    # EDS: characteristic_speed_m_per_s (required), field_wavelength_m (eddy-current lag)
    # speeds_m_per_s = [50.0, 100.0]   # several runs; operation.speed_m_per_s is one of them

Refused, naming the key: keys of the other magnet type; ``[roughness]``, ``[comfort]``,
measured profiles, ``vehicle.pad_length_m`` and ``outputs.points_m`` (not modelled by the
magnet runs); a design of the wrong model; a voltage limit below the steady voltage (with
the minimum); gains that make the loop unstable (with the eigenvalues); an EDS speed where
the car does not lift off or the levitation is negatively damped; a run larger than
``[limits]``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from guideway.errors import GuidewayValueError, ResourceLimitError, ScenarioError, SolverError
from guideway.models.magnets import EdsSuspension, EmsMagnet, EmsSuspension
from guideway.models.suspension import SuspensionModel
from guideway.solvers.magnet_time_domain import MagnetCar, MagnetRun, simulate_magnet_train

if TYPE_CHECKING:
    from guideway.io.scenario import MagnetsSection, Scenario

__all__ = ["MagnetResults", "check_magnet_scenario", "magnet_train", "run_magnets"]

#: keys of ``[magnets]`` that only one magnet type uses (the first ones required)
EMS_KEYS: tuple[str, ...] = (
    "force_constant_n_m2_per_a2", "resistance_ohm", "nominal_gap_m", "voltage_limit_v",
    "current_bandwidth_hz", "leakage_inductance_h", "saturation_current_per_gap_a_per_m",
    "integral_gain_a_per_m_s",
)  # fmt: skip
EMS_REQUIRED: tuple[str, ...] = EMS_KEYS[:4]
EDS_KEYS: tuple[str, ...] = ("characteristic_speed_m_per_s", "field_wavelength_m")
EDS_REQUIRED: tuple[str, ...] = EDS_KEYS[:1]


@dataclasses.dataclass(frozen=True)
class MagnetResults:
    """The magnet runs of a scenario: one per speed, the summary table (one row per speed,
    car and suspension) and the touchdown events of every run."""

    runs: dict[float, MagnetRun]
    summary: pd.DataFrame
    events: pd.DataFrame
    speed_m_per_s: float  # the operation speed: the run whose histories are written

    @property
    def touchdown(self) -> bool:
        return not self.events.empty


def _refuse_unmodelled(sc: Scenario) -> None:
    """Sections and keys the magnet runs do not use: refused, never silently ignored."""
    why = "is not used by the magnet runs ([magnets]: time domain over [[profile]] entries)"
    if sc.roughness is not None:
        raise ScenarioError("roughness", "[roughness]", why, "remove [roughness] or [magnets]")
    if sc.comfort is not None:
        raise ScenarioError("comfort", "[comfort]", why)
    for i, p in enumerate(sc.profile):
        if p.type == "measured":
            raise ScenarioError(f"profile[{i}].type", "measured", why + " (span-periodic only)")
    if sc.vehicle.pad_length_m is not None:
        raise ScenarioError(
            "vehicle.pad_length_m", sc.vehicle.pad_length_m, "the magnet runs use point magnets"
        )
    if sc.outputs.points_m:
        raise ScenarioError("outputs.points_m", sc.outputs.points_m, why)
    if not sc.profile and sc.guideway is None:
        raise ScenarioError(
            "profile", None, "a [magnets] scenario needs a [[profile]] or a flexible [guideway]"
        )


def _check_type_keys(m: MagnetsSection) -> None:
    if m.type == "ems":
        own, other, required = EMS_KEYS, EDS_KEYS, EMS_REQUIRED
    else:
        own, other, required = EDS_KEYS, EMS_KEYS, EDS_REQUIRED
    for key in other:
        if key in m.model_fields_set:
            raise ScenarioError(
                f"magnets.{key}", getattr(m, key),
                f"is not a key of type = {m.type!r}; its keys: {', '.join(own)}",
            )  # fmt: skip
    for key in required:
        if getattr(m, key) is None:
            raise ScenarioError(f"magnets.{key}", None, f"is required for type = {m.type!r}")


def speeds(sc: Scenario) -> list[float]:
    """The run speeds: ``magnets.speeds_m_per_s`` (which must include the operation speed)
    or the operation speed alone."""
    m, v = sc.magnets, sc.operation.speed_m_per_s
    assert m is not None
    if m.speeds_m_per_s is None:
        return [v]
    if v not in m.speeds_m_per_s:
        raise ScenarioError(
            "magnets.speeds_m_per_s", m.speeds_m_per_s,
            f"must include operation.speed_m_per_s = {v:g} (the run whose histories are "
            "written)",
        )  # fmt: skip
    return list(m.speeds_m_per_s)


def _ems(sc: Scenario, sprung_kg: float) -> EmsSuspension:
    m = sc.magnets
    assert m is not None
    assert m.force_constant_n_m2_per_a2 is not None
    assert m.resistance_ohm is not None
    assert m.nominal_gap_m is not None
    assert m.voltage_limit_v is not None
    magnet = EmsMagnet(
        force_constant_n_m2_per_a2=m.force_constant_n_m2_per_a2, resistance_ohm=m.resistance_ohm,
        leakage_inductance_h=m.leakage_inductance_h,
        saturation_current_per_gap_a_per_m=m.saturation_current_per_gap_a_per_m,
    )  # fmt: skip
    return EmsSuspension.from_design(
        sc.design(), sprung_mass_kg=sprung_kg, magnet=magnet, nominal_gap_m=m.nominal_gap_m,
        current_bandwidth_hz=m.current_bandwidth_hz, voltage_limit_v=m.voltage_limit_v,
        touchdown_clearance_m=m.touchdown_clearance_m,
        integral_gain_a_per_m_s=m.integral_gain_a_per_m_s,
    )  # fmt: skip


def _eds(sc: Scenario, sprung_kg: float) -> EdsSuspension:
    m = sc.magnets
    assert m is not None
    assert m.characteristic_speed_m_per_s is not None
    return EdsSuspension.from_design(
        sc.design(), sprung_mass_kg=sprung_kg,
        characteristic_speed_m_per_s=m.characteristic_speed_m_per_s,
        field_wavelength_m=m.field_wavelength_m, touchdown_clearance_m=m.touchdown_clearance_m,
    )  # fmt: skip


def _suspension(sc: Scenario, sprung_kg: float) -> EmsSuspension | EdsSuspension:
    m = sc.magnets
    assert m is not None
    model = SuspensionModel(sc.suspension.model)
    allowed = (
        (SuspensionModel.IV,) if m.type == "ems" else (SuspensionModel.II, SuspensionModel.III)
    )
    if model not in allowed:
        names = " or ".join(repr(a.value) for a in allowed)
        raise ScenarioError(
            "suspension.model", sc.suspension.model,
            f"must be {names} for [magnets] type = {m.type!r} (the design the magnets are "
            "tuned to)",
        )  # fmt: skip
    try:
        return _ems(sc, sprung_kg) if m.type == "ems" else _eds(sc, sprung_kg)
    except ScenarioError:
        raise
    except GuidewayValueError as exc:
        raise ScenarioError(_magnet_key(exc.field, m), exc.value, exc.allowed, exc.hint) from None


def _magnet_key(field: str, m: MagnetsSection) -> str:
    """The scenario key behind a model field."""
    if field == "controller":  # the closed loop: the current loop or the integral action
        return (
            "magnets.integral_gain_a_per_m_s" if m.integral_gain_a_per_m_s
            else "magnets.current_bandwidth_hz"
        )  # fmt: skip
    if field in type(m).model_fields:
        return f"magnets.{field}"
    return {"gap_gain_a_per_m": "suspension.f_u_hz", "sprung_mass_kg": "vehicle.sprung_mass_kg",
            "model": "suspension.model"}.get(field, f"magnets.{field}")  # fmt: skip


def magnet_train(sc: Scenario, speed_m_per_s: float) -> tuple[MagnetCar, ...]:
    """The train of ``sc`` on its magnets, checked at ``speed_m_per_s`` (EDS stability and
    lift-off; EMS stability is checked when its suspensions are built)."""
    train = sc.vehicle_model()
    cars = []
    for i, (car, offset) in enumerate(zip(train.cars, train.car_positions_m, strict=True)):
        share = car.sprung_mass / car.n_suspensions
        sus = _suspension(sc, share)
        try:
            if isinstance(sus, EdsSuspension):
                sus.linearise(speed_m_per_s)
            cars.append(MagnetCar(
                suspensions=(sus,) * car.n_suspensions, positions_m=car.positions_m,
                pitch_inertia_kg_m2=car.pitch_inertia, offset_m=offset, name=f"car{i + 1}",
            ))  # fmt: skip
        except GuidewayValueError as exc:
            key = {"positions_m": "vehicle.suspension_positions_m",
                   "pitch_inertia_kg_m2": "vehicle.pitch_inertia_kg_m2"}.get(
                exc.field, "operation.speed_m_per_s")  # fmt: skip
            if key.startswith("operation") and sc.magnets and sc.magnets.speeds_m_per_s:
                key = f"magnets.speeds_m_per_s[{sc.magnets.speeds_m_per_s.index(speed_m_per_s)}]"
                exc.value = speed_m_per_s
            raise ScenarioError(key, exc.value, exc.allowed, exc.hint) from None
    return tuple(cars)


def _duration(sc: Scenario, speed: float, cars: tuple[MagnetCar, ...]) -> float:
    m = sc.magnets
    assert m is not None
    if m.duration_s is not None:
        return m.duration_s
    weight = 9.81 * sc.vehicle_model().cars[0].total_mass
    guideway = sc.guideway_model(weight)
    if guideway is None:
        raise ScenarioError("magnets.duration_s", None, "is required on a rigid guideway")
    x = np.concatenate([np.asarray(c.positions_m) + c.offset_m for c in cars])
    return (guideway.length_m + 1.0 + float(x.max() - x.min())) / speed


def check_magnet_scenario(sc: Scenario) -> None:
    """Every check of a ``[magnets]`` scenario that can be made before it runs (see the
    module docstring), including the size of its runs against ``[limits]``."""
    m = sc.magnets
    assert m is not None
    _refuse_unmodelled(sc)
    _check_type_keys(m)
    samples = 0.0
    for v in speeds(sc):
        cars = magnet_train(sc, v)
        samples += _duration(sc, v, cars) / m.output_step_s + 1.0
    lim = sc.limits
    if samples > lim.max_time_steps:
        raise ResourceLimitError(
            "limits.max_time_steps", samples, lim.max_time_steps,
            "the magnet runs' output samples (duration_s / output_step_s, all speeds)",
            "shorten magnets.duration_s, raise magnets.output_step_s or raise the limit",
        )  # fmt: skip


def _row(run: MagnetRun, speed: float, thresholds: list[float], g: float) -> list[dict[str, Any]]:
    ds = run.result
    stats = run.gap_exceedance(thresholds).merge(run.minimum_gap(), on=["car", "suspension"])
    acc = ds["body_acceleration_m_s2"]
    rows = []
    records: list[dict[str, Any]] = stats.to_dict(orient="records")  # type: ignore[assignment]
    for j, rec in enumerate(records):
        a = acc.sel(car=rec["car"]).values
        rows.append({
            "speed_m_per_s": speed, **rec,
            "max_current_a": float(ds["current_a"].values[:, j].max()),
            "max_abs_voltage_demand_v": float(abs(ds["voltage_demand_v"].values[:, j]).max()),
            "mean_drag_n": float(ds["drag_n"].values[:, j].mean()),
            "body_acc_rms_g": float(np.sqrt(np.mean(a**2))) / g,
            "body_acc_peak_g": float(np.max(np.abs(a))) / g,
            "touchdown": bool(run.touchdown), "end_time_s": float(ds.attrs["end_time_s"]),
        })  # fmt: skip
    return rows


def run_magnets(sc: Scenario) -> MagnetResults:
    """Run every speed of ``sc``'s ``[magnets]`` (each stops at its first touchdown)."""
    m = sc.magnets
    assert m is not None
    profile = sc.periodic_profile()
    weight = 9.81 * sc.vehicle_model().cars[0].total_mass
    guideway = sc.guideway_model(weight)
    runs: dict[float, MagnetRun] = {}
    rows: list[dict[str, Any]] = []
    events = []
    for v in speeds(sc):
        cars = magnet_train(sc, v)
        run = simulate_magnet_train(
            cars, profile, speed_m_per_s=v, duration_s=m.duration_s, guideway=guideway,
            output_step_s=m.output_step_s, model=m.model,
        )  # fmt: skip
        runs[v] = run
        rows += _row(run, v, list(m.gap_thresholds_m), sc.outputs.standard_gravity)
        if not run.events.empty:
            events.append(run.events.assign(speed_m_per_s=v) if m.speeds_m_per_s else run.events)
    columns = ["time_s", "position_m", "car", "suspension", "event", "gap_m"]
    if m.speeds_m_per_s:
        columns.append("speed_m_per_s")
    frame = pd.concat(events, ignore_index=True) if events else pd.DataFrame(columns=columns)
    summary = pd.DataFrame(rows)
    summary.insert(3, "type", m.type)
    summary["gap_deviation_over_nominal_max"] = (
        summary["max_deviation_m"] / summary["nominal_gap_m"]
    )
    if not np.all(np.isfinite(summary.select_dtypes("number").to_numpy(dtype=float))):
        raise SolverError(f"the magnet run ({m.model}) gave non-finite results")
    return MagnetResults(runs=runs, summary=summary, events=frame[columns],
                         speed_m_per_s=sc.operation.speed_m_per_s)  # fmt: skip
