"""Sweeps of scenario files: the ``[sweep]`` table, parameter-path checks and the case
evaluator used by ``guideway sweep``.

A sweep file is a scenario plus::

    [sweep]
    mode = "cross"            # or "zip"
    max_cases = 100000        # larger sweeps need --yes
    [[sweep.axis]]
    path = "suspension.zeta_s"
    values = [0.1, 0.25, 0.5]
    [[sweep.axis]]
    path = "operation.speed_m_per_s"
    range = [100.0, 150.0, 6]     # start, stop, count

Each case's metrics (flat, scalar) are those of the scenario pipeline
(:func:`guideway.io.pipeline.solve_scenario`, the solve of ``guideway run``): for what the
scenario asks, ``{kind}.acc_rms_g.{center, front, rear, max}`` (front/rear/centre of car 0;
max over every point of the train, ``[outputs] points_m`` included),
``{kind}.gap_rms_m.max``, and for a flexible guideway ``coupled.max_deflection_over_ystar``;
``kind`` is ``random``, ``periodic``, ``coupled`` or ``measured``.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from pydantic import ValidationError

from guideway.errors import GuidewayValueError, ResourceLimitError, ScenarioError, closest_match
from guideway.files import read_text
from guideway.io.pipeline import solve_scenario
from guideway.io.scenario import (
    PROFILE_SECTIONS,
    Scenario,
    _translate,
    parse_scenario,
    resolve_section,
)
from guideway.models.design_batch import CarBatch
from guideway.models.topologies import MagnetModule, ModelI
from guideway.solvers.random import RandomResponseSolver
from guideway.solvers.results import select_location
from guideway.studies.sweeps import Axis, Batching, Linspace, SweepSpec, set_path

__all__ = ["BATCHING", "batch_key", "evaluate_case", "evaluate_cases", "load_sweep", "valid_paths"]


def valid_paths() -> list[str]:
    """Every parameter path a sweep axis may address."""
    paths = []
    for section, field in Scenario.model_fields.items():
        annotation = resolve_section(field.annotation)
        sub = getattr(annotation, "model_fields", None)
        if sub is None:
            for arg in getattr(annotation, "__args__", ()):
                sub = getattr(arg, "model_fields", None) or sub
        if section == "profile":
            for cls in PROFILE_SECTIONS.values():
                paths += [f"profile.0.{f}" for f in cls.model_fields if f != "type"]
        elif sub:
            paths += [f"{section}.{f}" for f in sub]
        else:
            paths.append(section)
    return sorted(set(paths))


def _check_path(path: str, index: int) -> None:
    known = valid_paths()
    parts = path.split(".")
    generic = (
        ".".join(["profile", "0", *parts[2:]]) if parts[0] == "profile" and len(parts) > 2 else path
    )
    if generic in known:
        return
    guess = closest_match(path, known)
    raise GuidewayValueError(
        f"sweep.axis[{index}].path", path, "is not a parameter of the scenario",
        hint=f"did you mean '{guess}'?" if guess else "",
    )  # fmt: skip


def load_sweep(path: str | Path) -> tuple[dict[str, Any], SweepSpec, str]:
    """Read a sweep file: the base scenario dictionary (validated), the sweep and the text."""
    p = Path(path)
    text = read_text(p, "scenario")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("scenario", str(p), f"is not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(
            "scenario", str(p), "is not valid TOML here: arrays or tables nested too deeply"
        ) from None
    table = data.pop("sweep", None)
    if table is None:
        written = [k for k in data if str(k).lower() == "sweep"]
        raise ScenarioError(
            "sweep",
            None,
            "a sweep file needs a [sweep] table with [[sweep.axis]] entries",
            f"keys are case-sensitive: write [sweep], not [{written[0]}]" if written else "",
        )
    data.setdefault("name", p.stem)
    spec = SweepSpec.from_table(table)
    for i, axis in enumerate(spec.axes):
        _check_path(axis.path, i)
    if isinstance(data.get("profile"), dict):
        data["profile"] = [data["profile"]]
    for prof in data.get("profile", []):
        if isinstance(prof, dict) and isinstance(prof.get("csv"), str):
            prof["csv"] = str(p.parent / prof["csv"])
    for i, axis in enumerate(spec.axes):
        _check_target(data, axis.path, i)
    parse_scenario(data)  # the base case must be valid
    for i, axis in enumerate(spec.axes):
        _check_values(data, axis, i)
    _with_case_context(lambda: parse_scenario(spec.case(data, 0).resolved), "case 0", spec)
    return data, spec, text


def _check_target(data: dict[str, Any], path: str, index: int) -> None:
    """The path must address an entry the base scenario has: ``profile.3.camber_m`` needs a
    fourth ``[[profile]]`` of a type that has ``camber_m``."""
    parts = path.split(".")
    if parts[0] != "profile":
        return
    field = f"sweep.axis[{index}].path"
    profiles = data.get("profile", [])
    n = len(profiles) if isinstance(profiles, list) else 0
    if len(parts) != 3 or not parts[1].isdigit():
        raise GuidewayValueError(
            field, path, "a profile path is profile.<index>.<key>, e.g. profile.0.camber_m"
        )
    i = int(parts[1])
    if i >= n:
        raise GuidewayValueError(
            field, path,
            f"the scenario has {n} [[profile]] entr{'y' if n == 1 else 'ies'}"
            + (f" (indices 0 to {n - 1})" if n else ""),
        )  # fmt: skip
    kind = profiles[i].get("type") if isinstance(profiles[i], dict) else None
    section = PROFILE_SECTIONS.get(str(kind))
    if section is not None and parts[2] not in section.model_fields:
        keys = ", ".join(f for f in section.model_fields if f != "type")
        raise GuidewayValueError(
            field, path, f"profile[{i}] is a '{kind}' profile; its keys are {keys}"
        )


def _check_values(data: dict[str, Any], axis: Axis, index: int) -> None:
    """Every value of an explicit list (the ends of a range) must be valid in the schema."""
    values = axis.values
    probe = [values[0], values[len(values) - 1]] if isinstance(values, Linspace) else values
    for j, value in enumerate(probe):
        try:
            Scenario.model_validate(set_path(data, axis.path, value))
        except ValidationError as exc:
            err = _translate(exc)
            where = "range" if isinstance(values, Linspace) else f"values[{j}]"
            raise GuidewayValueError(
                f"sweep.axis[{index}].{where}", value,
                f"is not a valid {axis.path}: {err.allowed}",
            ) from None  # fmt: skip


def _with_case_context(build: Any, label: str, spec: SweepSpec) -> Any:
    try:
        return build()
    except ResourceLimitError:
        raise
    except GuidewayValueError as exc:
        raise GuidewayValueError(
            exc.field, exc.value, exc.allowed,
            hint=f"in sweep {label}, where " + ", ".join(
                f"{a.path} = {a.values[0]!r}" for a in spec.axes),
        ) from None  # fmt: skip


def evaluate_case(resolved: dict[str, Any]) -> dict[str, float]:
    """Metrics of one resolved scenario dictionary: those of the scenario pipeline
    (:meth:`guideway.io.pipeline.ScenarioResult.metrics`, the same solve as
    ``guideway run``), without storing the coupled run's history."""
    return solve_scenario(parse_scenario(resolved), store_history=False).metrics()


def batch_key(resolved: dict[str, Any]) -> str | None:
    """Cases of a random-response scenario (``[roughness]``, no ``[[profile]]``, no
    ``[guideway]``) that differ only in ``[suspension]`` values (not its model) share a key:
    they are one batched solve. None for any other case."""
    suspension = resolved.get("suspension")
    if (
        not isinstance(suspension, dict)
        or not isinstance(resolved.get("roughness"), dict)
        or resolved.get("profile")
        or "guideway" in resolved
    ):
        return None
    rest = {k: v for k, v in resolved.items() if k != "suspension"}
    return json.dumps([rest, suspension.get("model")], sort_keys=True, default=str)


def evaluate_cases(resolved: list[dict[str, Any]]) -> list[dict[str, float]]:
    """The metrics of :func:`evaluate_case` for cases sharing a :func:`batch_key`, from one
    batched random-response solve: the first case is validated in full, the others'
    ``[suspension]`` tables (all that differs) and cars as in :func:`parse_scenario`.
    Raises if any case is invalid (the sweep then evaluates the cases one by one, so that
    each failure has its own message)."""
    keys = {batch_key(r) for r in resolved}
    if len(keys) != 1 or None in keys:
        raise GuidewayValueError("cases", len(resolved), "must share one batch key")
    first = parse_scenario(resolved[0])
    section = type(first.suspension)
    scenarios = [first] + [
        first.model_copy(update={"suspension": section.model_validate(r["suspension"])})
        for r in resolved[1:]
    ]
    vehicles = _design_batch(scenarios) or [sc.vehicle_model() for sc in scenarios]
    roughness = first.roughness_model()
    solver = RandomResponseSolver(band_hz=first.outputs.band_hz, points_m=first.output_points_m())
    rms = solver.solve(
        vehicles, speed_m_per_s=first.operation.speed_m_per_s, roughness=roughness
    ).rms
    return _batch_rms_metrics("random", rms, first.outputs.standard_gravity, len(resolved))


def _design_batch(scenarios: list[Scenario]) -> CarBatch | None:
    """The cars of scenarios that differ only in ``[suspension]`` as one
    :class:`~guideway.models.design_batch.CarBatch` (arrays of the design parameters, no
    car built per case) where that is the same model: one car, a built-in Model I-IV, the
    same parameters given in every case, the body mass given (not derived from a total
    mass per design). None otherwise (then every case's car is built)."""
    first = scenarios[0]
    given = first.suspension.model_fields_set - {"model"}
    if (
        first.train.cars != 1
        or first.vehicle.total_mass_kg is not None
        or type(first.design().topology) not in (ModelI, MagnetModule)
        or any(sc.suspension.model_fields_set - {"model"} != given for sc in scenarios)
    ):
        return None
    values = {k: [getattr(sc.suspension, k) for sc in scenarios] for k in sorted(given)}
    if any(v is None for column in values.values() for v in column):
        return None
    template = first.vehicle_model().cars[0]
    return CarBatch.from_designs(template, **{k: np.asarray(v, float) for k, v in values.items()})


def _batch_rms_metrics(prefix: str, rms: xr.Dataset, g: float, n: int) -> list[dict[str, float]]:
    """:func:`guideway.io.pipeline._rms_metrics` of every design of ``rms`` (dim ``design``),
    the same keys in the same order."""

    def largest(da: xr.DataArray) -> np.ndarray:
        return np.asarray(da.max(dim=[d for d in da.dims if d != "design"]).values)

    columns = {
        f"{prefix}.acc_rms_g.max": largest(rms["acceleration"]) / g,
        f"{prefix}.gap_rms_m.max": largest(rms["gap"]),
    }
    for loc in ("center", "front", "rear"):
        columns[f"{prefix}.acc_rms_g.{loc}"] = (
            np.asarray(select_location(rms, "acceleration", loc).values) / g
        )
    return [{k: float(v[i]) for k, v in columns.items()} for i in range(n)]


#: the batching of ``guideway sweep`` (:class:`guideway.studies.sweeps.Batching`)
BATCHING = Batching(key=batch_key, evaluate_many=evaluate_cases)
