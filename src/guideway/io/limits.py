"""Size estimates of a scenario run, checked against the ``[limits]`` table before anything
large is allocated.

A run is refused (:class:`~guideway.errors.ResourceLimitError`, exit status 2 in the CLI)
with the estimate, the limit and the key that raises it when it would need more than

========================  ==============  ==================================================
``[limits]`` key          default         what is counted
========================  ==============  ==================================================
``max_cars``              1 000           cars of the train
``max_output_points``     10 000          ``outputs.points_m`` entries (per car)
``max_beams``             10 000          ``guideway.n_beams``
``max_beam_modes``        200             ``guideway.n_modes`` (per beam)
``max_time_steps``        5 000 000       steps of a time-domain or coupled run
``max_state_steps``       2 000 000 000   states x time steps (the integration work)
``max_memory_gb``         4               estimated peak memory of the largest arrays
========================  ==============  ==================================================

The defaults fit the 2-core / 24 GB machine the tests run on with two sweep workers. The
memory estimate counts the dominant arrays of each solver (dense state matrices, the
frequency-response blocks of the random and periodic solvers at their largest harmonic
count, time histories, the coupled solver's per-chunk mode-shape blocks), so it is an upper
estimate within a small factor, not a measurement.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from guideway.errors import ResourceLimitError
from guideway.models.equations import assemble
from guideway.models.linear_system import vehicle_poles
from guideway.solvers.coupled import default_time_step
from guideway.solvers.periodic import PeriodicSteadyStateSolver

if TYPE_CHECKING:
    from guideway.io.scenario import Scenario

__all__ = ["RunEstimate", "check_counts", "check_run_size", "estimate_run"]

_GB = 1e9
_FREQ_CHUNK_ENTRIES = 4_000_000  # the frequency-response solver's block size (entries)
_COUPLED_CHUNK = 256  # time steps per block of the coupled solver's mode-shape arrays


@dataclasses.dataclass(frozen=True)
class RunEstimate:
    """Sizes of one scenario run (before it is run)."""

    cars: int
    states: int
    inputs: int
    outputs: int
    output_points: int
    beams: int
    beam_modes: int
    time_steps: int
    memory_bytes: float

    @property
    def state_steps(self) -> int:
        return self.states * self.time_steps

    def describe(self) -> str:
        parts = [
            f"{self.cars} car(s)",
            f"{self.states} states",
            f"{self.outputs} outputs ({self.output_points} extra points per car)",
        ]
        if self.beams:
            parts.append(f"{self.beams} beams x {self.beam_modes} modes")
        if self.time_steps:
            parts.append(f"{self.time_steps:.3g} time steps")
        parts.append(f"about {self.memory_bytes / _GB:.3g} GB")
        return ", ".join(parts)


def _refuse(key: str, value: float, limit: float, what: str, how: str = "") -> None:
    raise ResourceLimitError(
        f"limits.{key}",
        value,
        limit,
        what,
        how
        or f"Raise it in the scenario's [limits] table ({key} = ...) if the machine can take "
        "it, or make the run smaller.",
    )


def check_counts(sc: Scenario) -> None:
    """The counts a scenario states directly (before any model is built)."""
    lim = sc.limits
    if sc.train.cars > lim.max_cars:
        _refuse("max_cars", sc.train.cars, lim.max_cars, f"train.cars = {sc.train.cars}")
    n_points = len(sc.outputs.points_m)
    if n_points > lim.max_output_points:
        _refuse(
            "max_output_points", n_points, lim.max_output_points,
            f"outputs.points_m ({n_points} points)",
        )  # fmt: skip
    # A lower bound of one car's state-matrix memory from the counts alone (body heave and
    # pitch plus at least one degree of freedom and one input per suspension), so that a
    # car with thousands of suspensions is refused before its model is assembled and
    # eigen-solved for the estimate (that alone would take minutes and gigabytes).
    n_mounts = len(sc.vehicle.suspension_positions_m)
    dense_gb = 8.0 * 4 * (2 * (2 + n_mounts) + 2 * n_mounts) ** 2 / _GB
    if dense_gb > lim.max_memory_gb:
        _refuse(
            "max_memory_gb", dense_gb, lim.max_memory_gb,
            f"the memory of one car's state matrices for vehicle.suspension_positions_m "
            f"({n_mounts} suspensions)",
        )  # fmt: skip
    g = sc.guideway
    if g is not None:
        if g.n_beams > lim.max_beams:
            _refuse("max_beams", g.n_beams, lim.max_beams, f"guideway.n_beams = {g.n_beams}")
        if g.n_modes > lim.max_beam_modes:
            _refuse(
                "max_beam_modes", g.n_modes, lim.max_beam_modes, f"guideway.n_modes = {g.n_modes}"
            )


def estimate_run(sc: Scenario) -> RunEstimate:
    """Estimate the size of ``guideway run`` on ``sc`` (counts must already be in limits)."""
    check_counts(sc)
    train = sc.vehicle_model()
    car = train.cars[0]
    points = sc.output_points_m()
    one = assemble(car, points_m=points)
    cars = train.n_cars
    n = one.n_dof * cars  # degrees of freedom of the train (cars are identical)
    m = one.n_inputs * cars
    p = len(one.outputs) * cars
    f_vehicle = float(np.abs(vehicle_poles(one)).max()) / (2 * math.pi)
    x_in = [xc + mount.position_m for xc in train.car_positions_m for mount in car.mounts]
    train_length = max(x_in) - min(x_in) + 2 * max(mt.pad_length_m or 0.0 for mt in car.mounts)
    speed = sc.operation.speed_m_per_s
    dense = 8.0 * 4 * (2 * n + 2 * m) ** 2  # state matrices, their exponential / eigen-solve
    memory = dense
    beams = modes = steps = 0
    states = 2 * n

    if sc.roughness is not None:
        lo, hi = sc.outputs.band_hz
        panels = 2 * (4 * math.log10(hi / lo) + 4 * n + 8)  # seeded panels, one refinement
        nodes = 15 * panels
        block = _FREQ_CHUNK_ENTRIES * max(1.0, p / (n + 1))
        memory = max(memory, dense + 16.0 * 3 * (nodes * p + block))

    periodic = any(prof.type != "measured" for prof in sc.profile)
    weight = sc.outputs.standard_gravity * car.total_mass
    guideway = sc.guideway_model(weight)
    if guideway is not None:
        g = sc.guideway
        assert g is not None
        beams, modes = guideway.n_beams, guideway.beam.n_modes
        beam_modes = guideway.beam.modes()
        nbm = beams * modes
        f_beam = float(beam_modes.omega[min(1, modes - 1)]) / (2 * math.pi)
        span = guideway.beam.span.span_length_m
        # the solver's own rule, so that the estimate follows it when the rule changes
        dt = g.time_step_s or default_time_step(
            f_vehicle_hz=f_vehicle, f_beam2_hz=f_beam,
            f_beam_max_hz=float(beam_modes.omega[-1]) / (2 * math.pi),
            damped_to_guideway=bool(np.any(one.input_self_damping[0] != 0.0)),
            span_crossing_s=span / speed,
        )  # fmt: skip
        duration = (guideway.length_m + 2 * train_length) / speed
        steps = math.ceil(duration / dt)
        n_mid = beams * guideway.beam.n_spans
        states = 2 * (n + nbm)
        reduced = n + min(nbm, 2 * m * modes)
        coupled = (
            8.0 * 4 * _COUPLED_CHUNK * nbm * m  # pad-averaged mode shapes and slopes per block
            + 8.0 * 2 * n_mid * nbm  # midspan shapes and curvatures
            + 8.0 * 3 * reduced**2
            + 8.0 * 2 * (steps + 1) * (p + n_mid + m)  # stored histories and their Dataset
        )
        if sc.roughness is not None:  # one sampled realisation over the whole run
            spacing = speed / sc.outputs.band_hz[1] / 8.0
            samples = (guideway.length_m + 4 * train_length + 20.0) / spacing
            coupled += 8.0 * 6 * samples
        memory = max(memory, dense + coupled)
    elif periodic:
        k = PeriodicSteadyStateSolver().max_harmonics
        memory = max(memory, dense + 16.0 * 2 * k * (3 * p + 2 * m))
    measured = sc.measured_profile()
    if measured is not None:
        profile, given_dt = measured
        dt = given_dt or 1.0 / (100.0 * f_vehicle)
        duration = max(0.0, (profile.end_m - profile.start_m - train_length) / speed)
        steps = math.ceil(duration / dt)
        history = 8.0 * 2 * (steps + 1) * (4 * n + 4 * m + 4 * p)
        memory = max(memory, dense + history)
    return RunEstimate(
        cars=cars, states=states, inputs=m, outputs=p, output_points=len(points), beams=beams,
        beam_modes=modes, time_steps=steps, memory_bytes=memory,
    )  # fmt: skip


def check_run_size(sc: Scenario) -> RunEstimate:
    """Estimate the run and refuse it if it exceeds a ``[limits]`` entry."""
    est = estimate_run(sc)
    lim = sc.limits
    run = f"of the run ({est.describe()})"
    if est.time_steps > lim.max_time_steps:
        _refuse(
            "max_time_steps", est.time_steps, lim.max_time_steps, f"the number of time steps {run}",
            "A larger time_step_s, a higher speed or a shorter guideway/profile makes it "
            "smaller; or raise max_time_steps in the scenario's [limits] table.",
        )  # fmt: skip
    if est.state_steps > lim.max_state_steps:
        _refuse(
            "max_state_steps", est.state_steps, lim.max_state_steps,
            f"states x time steps {run}",
        )  # fmt: skip
    if est.memory_bytes > lim.max_memory_gb * _GB:
        _refuse("max_memory_gb", est.memory_bytes / _GB, lim.max_memory_gb, f"the memory {run}")
    return est
