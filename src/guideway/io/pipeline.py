"""The one scenario pipeline: ``Scenario -> ScenarioResult`` (computation only, no files).

``guideway run`` (:func:`guideway.io.runner.run_scenario`) renders a
:class:`ScenarioResult` into files; ``guideway sweep`` (:func:`guideway.io.sweep_cases.
evaluate_case`) reduces the same result to its scalar metrics (:meth:`ScenarioResult.
metrics`). Both therefore solve exactly the same problem: the same vehicle, output points
(``[outputs] points_m``), inputs and solver settings, so a sweep case's metrics equal the
numbers of ``guideway run`` on that case.

What is solved, from the scenario's sections:

* ``[roughness]`` -> the random response (:class:`~guideway.solvers.random.
  RandomResponseSolver`, band ``[outputs] band_hz``);
* ``[guideway]`` -> the coupled run on the flexible guideway (:class:`~guideway.solvers.
  coupled.CoupledSolver`) over the span-periodic profile and one realisation of the
  roughness (seed ``[roughness] seed``) added together;
* else a span-periodic ``[[profile]]`` -> the periodic steady state
  (:class:`~guideway.solvers.periodic.PeriodicSteadyStateSolver`);
* a measured profile -> the time-domain run over it (:class:`~guideway.solvers.
  time_domain.TimeDomainSolver`), ending inside the profile.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import xarray as xr

from guideway.errors import ScenarioError
from guideway.io.scenario import CamberSection, RampSection, Scenario, StepSection
from guideway.models.beams import Guideway
from guideway.models.profiles import GuidewayProfile
from guideway.models.spectra import sample_profile
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledResponse, CoupledSolver
from guideway.solvers.periodic import PeriodicResponse, PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponse, RandomResponseSolver
from guideway.solvers.results import select_location
from guideway.solvers.time_domain import TimeDomainSolver, TimeResponse

__all__ = [
    "HEADLINE_METRICS",
    "ScenarioResult",
    "is_headline_metric",
    "single_profile_scenario",
    "solve_scenario",
]


class SummedProfile:
    """The sum of several profiles (elevation and gradient add)."""

    def __init__(self, *parts: GuidewayProfile) -> None:
        self.parts = parts

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(sum(p.elevation(x) for p in self.parts), dtype=float)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(sum(p.gradient(x) for p in self.parts), dtype=float)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ScenarioResult:
    """Every response a scenario asks for (``None``: not asked for).

    ``random``, ``periodic`` (rigid guideway only), ``coupled`` (flexible guideway) and
    ``measured`` are the solvers' own results; ``guideway`` the flexible guideway,
    ``weight_n`` the mean car weight ``g m_car`` [N] that scales ``y*``, and
    ``roughness_sample`` the realisation of the roughness in the coupled run,
    ``measured_profile`` the measured profile of the ``measured`` run.
    """

    scenario: Scenario
    vehicle: Train
    random: RandomResponse | None = None
    periodic: PeriodicResponse | None = None
    coupled: CoupledResponse | None = None
    measured: TimeResponse | None = None
    guideway: Guideway | None = None
    weight_n: float
    roughness_sample: Any = None
    measured_profile: Any = None

    @property
    def standard_gravity(self) -> float:
        return float(self.scenario.outputs.standard_gravity)

    def rms(self) -> dict[str, xr.Dataset]:
        """The RMS datasets by output name (``rms_random``, ``rms_periodic``,
        ``rms_combined`` = root of the summed squares of those two, ``rms_coupled``,
        ``rms_measured``), in that order."""
        out: dict[str, xr.Dataset] = {}
        if self.random is not None:
            out["rms_random"] = self.random.rms
        if self.periodic is not None:
            out["rms_periodic"] = self.periodic.rms
            if self.random is not None:
                out["rms_combined"] = (self.random.rms**2 + self.periodic.rms**2) ** 0.5
        if self.coupled is not None:
            out["rms_coupled"] = self.coupled.rms
        if self.measured is not None:
            out["rms_measured"] = self.measured.rms
        return out

    def metrics(self) -> dict[str, float]:
        """Flat scalar metrics, per response ``kind`` (``random``, ``periodic``,
        ``coupled``, ``measured``): ``{kind}.acc_rms_g.max`` (largest RMS acceleration over
        every reported point of the train, the ``[outputs] points_m`` included),
        ``{kind}.acc_rms_g.{center,front,rear}`` (car 0), ``{kind}.gap_rms_m.max``; for a
        flexible guideway also ``coupled.max_deflection_over_ystar``."""
        g = self.standard_gravity
        out: dict[str, float] = {}
        for name, ds in self.rms().items():
            kind = name.removeprefix("rms_")
            if kind != "combined":
                out.update(_rms_metrics(kind, ds, g))
        if self.coupled is not None and self.guideway is not None:
            out["coupled.max_deflection_over_ystar"] = float(
                self.coupled.max_deflection_m.max()
            ) / self.guideway.beam.span.y_star_m(self.weight_n)
        return out


#: endings of the metric keys of :meth:`ScenarioResult.metrics` a report draws against the
#: sweep axes: the largest RMS acceleration and RMS gap of each response, and the largest
#: midspan deflection over y* of a coupled run
HEADLINE_METRICS = (".acc_rms_g.max", ".gap_rms_m.max", ".max_deflection_over_ystar")


def is_headline_metric(key: str) -> bool:
    """Whether ``key`` (a key of :meth:`ScenarioResult.metrics`) is a headline metric."""
    return key.endswith(HEADLINE_METRICS)


def _rms_metrics(prefix: str, rms: xr.Dataset, g: float) -> dict[str, float]:
    acc = rms["acceleration"]
    out = {
        f"{prefix}.acc_rms_g.max": float(acc.max()) / g,
        f"{prefix}.gap_rms_m.max": float(rms["gap"].max()),
    }
    for loc in ("center", "front", "rear"):
        out[f"{prefix}.acc_rms_g.{loc}"] = float(select_location(rms, "acceleration", loc)) / g
    return out


def solve_scenario(sc: Scenario, *, store_history: bool = True) -> ScenarioResult:
    """Solve everything ``sc`` asks for (see the module docstring). ``store_history=False``
    keeps only the coupled run's metrics (memory independent of the number of steps;
    its RMS and peaks are the same)."""
    if sc.magnets is not None:  # never solved as its linear equivalent without saying so
        raise ScenarioError(
            "magnets", "[magnets]",
            "is run in the time domain by `guideway run` only (guideway.io.magnet_scenario); "
            "`tolerance`, `sweep` and the linear solvers do not take it: remove [magnets]",
        )  # fmt: skip
    vehicle = sc.vehicle_model()
    speed = sc.operation.speed_m_per_s
    points = sc.output_points_m()
    g = sc.outputs.standard_gravity
    random = periodic_response = coupled = measured_run = None
    roughness = sc.roughness_model()
    if roughness is not None:
        random = RandomResponseSolver(band_hz=sc.outputs.band_hz, points_m=points).solve(
            vehicle, speed_m_per_s=speed, roughness=roughness
        )
    periodic = sc.periodic_profile()
    measured = sc.measured_profile()
    weight = g * sum(c.total_mass for c in vehicle.cars) / vehicle.n_cars
    flexible = sc.guideway_model(weight)
    sample = None
    if flexible is not None:
        if measured is not None:
            raise ScenarioError(
                "profile", "measured", "a measured profile cannot be combined with [guideway]"
            )
        assert sc.guideway is not None
        parts: list[GuidewayProfile] = [] if periodic is None else [periodic]
        if roughness is not None:
            sample = roughness_sample(roughness, sc, vehicle, flexible)
            parts.append(sample)
        irregularity = (
            None if not parts else (parts[0] if len(parts) == 1 else SummedProfile(*parts))
        )
        coupled = CoupledSolver(
            time_step_s=sc.guideway.time_step_s,
            standard_gravity=g,
            points_m=points,
            store_history=store_history,
        ).solve(vehicle, flexible, speed_m_per_s=speed, irregularity=irregularity)
    elif periodic is not None and measured is None:
        periodic_response = PeriodicSteadyStateSolver(points_m=points).solve(
            vehicle, profile=periodic, speed_m_per_s=speed
        )
    if measured is not None:
        measured_run = _measured_run(vehicle, measured, periodic, speed, points)
    return ScenarioResult(
        scenario=sc, vehicle=vehicle, random=random, periodic=periodic_response,
        coupled=coupled, measured=measured_run, guideway=flexible, weight_n=weight,
        roughness_sample=sample, measured_profile=None if measured is None else measured[0],
    )  # fmt: skip


def single_profile_scenario(sc: Scenario, index: int) -> Scenario:
    """``sc`` with only its ``index``-th span-periodic ``[[profile]]`` (counted over the
    span-periodic entries, in file order) and no ``[roughness]``: what ``guideway
    tolerance`` solves for each profile (:func:`solve_scenario` of it is that profile's
    periodic steady state on the scenario's train, at its output points)."""
    periodic = [p for p in sc.profile if isinstance(p, StepSection | RampSection | CamberSection)]
    if not 0 <= index < len(periodic):
        raise ScenarioError(
            "profile", index, f"is not one of the {len(periodic)} span-periodic [[profile]] entries"
        )
    return sc.model_copy(update={"profile": [periodic[index]], "roughness": None})


def _measured_run(
    vehicle: Train, measured: Any, periodic: Any, speed: float, points: tuple[float, ...]
) -> TimeResponse:
    """The time-domain run over a measured profile, from the train's rearmost contact (pad
    end) on the profile's first sample to its foremost one on the last."""
    profile, dt = measured
    # pad ends: pad-averaged inputs sample the profile over each pad
    ends = [(xc + m.position_m - 0.5 * (m.pad_length_m or 0.0),
             xc + m.position_m + 0.5 * (m.pad_length_m or 0.0))
            for car, xc in zip(vehicle.cars, vehicle.car_positions_m, strict=True)
            for m in car.mounts]  # fmt: skip
    start = profile.start_m - min(lo for lo, _ in ends)
    duration = (profile.end_m - max(hi for _, hi in ends) - start) / speed
    if duration <= 0:
        raise ScenarioError(
            "profile.csv", str(profile.name), "the measured profile is shorter than the train"
        )
    combined = SummedProfile(profile, *([periodic] if periodic is not None else []))
    return TimeDomainSolver(time_step_s=dt, points_m=points).solve(
        vehicle, profile=combined, speed_m_per_s=speed, duration_s=duration, start_m=start
    )


def roughness_sample(roughness: Any, sc: Scenario, vehicle: Train, guideway: Guideway) -> Any:
    """One realisation of the random roughness covering the whole coupled run, over the
    wavelengths of the run's band ``v/f_high .. v/f_low`` (at most the run's length)."""
    speed = sc.operation.speed_m_per_s
    x_in = [xc + m.position_m for car, xc in zip(vehicle.cars, vehicle.car_positions_m,
                                                  strict=True) for m in car.mounts]  # fmt: skip
    train = max(x_in) - min(x_in) + 2 * max((m.pad_length_m or 0.0) for c in vehicle.cars
                                            for m in c.mounts)  # fmt: skip
    start = guideway.start_m - 3.0 * train - 10.0
    length = guideway.end_m + train + 10.0 - start
    lam_lo = speed / sc.outputs.band_hz[1]
    lam_hi = min(speed / sc.outputs.band_hz[0], length)
    spacing = lam_lo / 8.0
    seed = sc.roughness.seed if sc.roughness is not None else 0
    sample = getattr(roughness, "sample", None)  # RandomRoughness names its realisation
    if sample is not None:
        return sample(length, spacing_m=spacing, wavelength_band_m=(lam_lo, lam_hi),
                      seed=seed, start_m=start)  # fmt: skip
    return sample_profile(roughness, length, spacing_m=spacing,
                          wavelength_band_m=(lam_lo, lam_hi), seed=seed, start_m=start)  # fmt: skip
