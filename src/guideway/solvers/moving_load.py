"""Prescribed moving loads on a flexible guideway (no vehicle dynamics) [NMI92 Figs. 5.1, 5.2].

Loads travel at speed ``v``: a point force ``F`` (``length_m = 0``) or a uniform
"pressure" load of intensity ``F / L_p`` over a length ``L_p``. Each mode of each beam of
the chain obeys ::

    rho_a L_b (eta'' + 2 zeta w eta' + w^2 eta) = sum_loads F * avg_{pad} Phi_m

with the pad average of :class:`~guideway.models.beams.BeamModes` (exact for the closed-form
span, composite Gauss for computed modes). The modal equations are integrated with the
exact first-order-hold discretisation of :func:`guideway.solvers.time_domain.discretise`
on a fixed step (second order in the step; converged to 1e-6 against the closed-form
solution of [Fryba] in the tests).
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Sequence
from typing import Any

import numba
import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.errors import GuidewayValueError, check_finite, check_nonnegative, check_positive
from guideway.models.beams import Guideway
from guideway.models.linear_system import modal_state_space
from guideway.solvers.results import ResultAccessors, ResultDataset, as_result, history_psd
from guideway.solvers.time_domain import discretise

__all__ = ["MovingLoad", "MovingLoadResponse", "MovingLoadSolver", "pressure_load_max_deflection"]

FloatArray = npt.NDArray[np.float64]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class MovingLoad:
    """A downward force ``force_n`` [N] spread uniformly over ``length_m`` (0: a point),
    its centre at ``position_m`` at ``t = 0``."""

    force_n: float
    position_m: float = 0.0
    length_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "force_n", check_finite("force_n", self.force_n))
        object.__setattr__(self, "position_m", check_finite("position_m", self.position_m))
        object.__setattr__(self, "length_m", check_nonnegative("length_m", self.length_m))


@dataclasses.dataclass(frozen=True, kw_only=True)
class MovingLoadResponse(ResultAccessors):
    """Beam response to moving loads (the accessors of
    :class:`~guideway.solvers.results.SolverResult`).

    ``history`` holds ``deflection`` [m, down] at the points (dim ``location``, coordinate
    ``location_m``) and the modal coordinates, velocities and generalised forces of every
    beam (dims ``beam``, ``mode``) over ``time``; ``rms``, ``peak`` and ``psd`` are of the
    deflection over the whole run. Reading a history variable from the response itself
    (``response.deflection``, ``response["deflection"]``), as from the Dataset earlier
    versions returned, still works and warns.
    """

    history: xr.Dataset
    time_step_s: float

    @functools.cached_property
    def rms(self) -> xr.Dataset:
        """RMS of the deflection over the run (trapezoidal in time)."""
        defl = self.history[["deflection"]]
        t = defl["time"].values
        sq = defl**2
        mean = (
            sq.isel(time=slice(1, None)).drop_vars("time")
            + sq.isel(time=slice(0, -1)).drop_vars("time")
        ) / 2
        dt = xr.DataArray(np.diff(t), dims="time")
        return as_result(np.sqrt((mean * dt).sum("time") / (t[-1] - t[0])))

    @functools.cached_property
    def peak(self) -> xr.Dataset:
        """Largest ``|deflection|`` over the run."""
        return as_result(abs(self.history[["deflection"]]).max("time"))

    @functools.cached_property
    def psd(self) -> xr.Dataset:
        """Welch PSD estimate of the deflection."""
        return history_psd(self.history[["deflection"]])

    def _old_dataset(self) -> xr.Dataset:
        warnings.warn(
            "MovingLoadSolver.solve returns a MovingLoadResponse: read the Dataset from its "
            "history (response.history.deflection); access through the response is deprecated",
            DeprecationWarning,
            stacklevel=3,
        )
        return self.history

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name in ("history", "time_step_s"):
            raise AttributeError(name)
        history = self.__dict__.get("history")
        if history is None or not hasattr(history, name):
            raise AttributeError(f"'MovingLoadResponse' object has no attribute {name!r}")
        return getattr(self._old_dataset(), name)

    def __getitem__(self, key: Any) -> Any:
        return self._old_dataset()[key]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class MovingLoadSolver:
    """Beam response to prescribed moving loads on a fixed step ``time_step_s`` (default
    ``1/(40 f_max)`` of the highest retained mode, and at most 1/2000 of the run).

    Accuracy contract: the exact first-order-hold discretisation is exact for modal forces
    linear in time over a step, so the step's only error is the interpolation of the modal
    forces ``F avg Phi_m(x(t))`` (second order); at the default step the midspan deflection
    of the moving-force case of ``docs/validation.md`` (25 m span, 25 m/s) is within 3e-4
    of its peak of the 400-mode closed form, all of it modal truncation (8 modes).
    """

    time_step_s: float | None = None

    def solve(
        self,
        loads: Sequence[MovingLoad],
        guideway: Guideway,
        *,
        speed_m_per_s: float,
        duration_s: float,
        points_m: Sequence[float] | None = None,
    ) -> MovingLoadResponse:
        """Deflection [m, down] at ``points_m`` (default: every midspan) over time, with the
        modal coordinates, velocities and generalised forces of every beam
        (:class:`MovingLoadResponse`).

        The argument order is the one of every solver: what moves (``loads``, like the car
        or train of :meth:`guideway.solvers.coupled.CoupledSolver.solve`), then the
        guideway, then the keyword inputs. The old order ``solve(guideway, loads, ...)``
        still works for now with a :class:`DeprecationWarning`.
        """
        if isinstance(loads, Guideway) and not isinstance(guideway, Guideway):
            warnings.warn(
                "MovingLoadSolver.solve(guideway, loads, ...) is deprecated: "
                "call solve(loads, guideway, ...) (what moves first, as CoupledSolver.solve)",
                DeprecationWarning,
                stacklevel=2,
            )
            loads, guideway = guideway, loads
        if not isinstance(guideway, Guideway):
            raise GuidewayValueError(
                "guideway", type(guideway).__name__, "must be a guideway.models.beams.Guideway"
            )
        loads = list(loads)
        if not all(isinstance(load, MovingLoad) for load in loads):
            raise GuidewayValueError(
                "loads", loads, "must be a sequence of guideway.solvers.moving_load.MovingLoad"
            )
        if not loads:
            raise GuidewayValueError("loads", loads, "needs at least one load")
        speed = check_finite("speed_m_per_s", speed_m_per_s)  # negative: travel toward -x
        if speed == 0.0:
            raise GuidewayValueError("speed_m_per_s", speed_m_per_s, "must be non-zero")
        duration = check_positive("duration_s", duration_s)
        dt = self.time_step_s or default_time_step(guideway, abs(speed), duration)
        check_positive("time_step_s", dt)
        t = np.arange(int(np.ceil(duration / dt)) + 1, dtype=np.float64) * dt
        pts = np.asarray(guideway.midspans_m() if points_m is None else points_m, dtype=float)
        return MovingLoadResponse(
            history=_beam_history(guideway, loads, speed, t, pts),
            time_step_s=float(dt),
        )


def _beam_history(
    guideway: Guideway,
    loads: Sequence[MovingLoad],
    speed: float,
    t: FloatArray,
    pts: FloatArray,
) -> ResultDataset:
    """Deflection at ``pts``, modal states and generalised forces over the times ``t``."""
    modes = guideway.beam.modes()
    dt = float(t[1] - t[0])
    starts = guideway.beam_starts_m()
    n_b, n_m = starts.size, modes.n_modes
    # generalised forces Q[t, beam, mode]
    q = np.zeros((t.size, n_b, n_m))
    for load in loads:
        x = load.position_m + speed * t
        for j, x0 in enumerate(starts):
            q[:, j, :] += load.force_n * modes.pad_average(x - x0, load.length_m).T
    states = integrate_modes(modes, q, dt)
    eta = states[..., 0]
    defl = np.zeros((t.size, pts.size))
    for j, x0 in enumerate(starts):
        defl += eta[:, j, :] @ modes.shape(pts - x0)
    return ResultDataset(
        {
            "deflection": (("time", "location"), defl, {"units": "m", "sign": "down positive"}),
            "modal_displacement": (("time", "beam", "mode"), eta, {"units": "m"}),
            "modal_velocity": (("time", "beam", "mode"), states[..., 1], {"units": "m/s"}),
            "generalised_force": (("time", "beam", "mode"), q, {"units": "N"}),
        },
        coords={"time": ("time", t, {"units": "s"}), "location_m": ("location", pts)},
        attrs={"speed_m_per_s": speed, "time_step_s": dt},
    )


def default_time_step(guideway: Guideway, speed: float, duration: float) -> float:
    """A step that resolves the lower modes' dynamics and the spatial variation of every
    retained mode as the load crosses a span (higher modes respond quasi-statically, which
    the exact discretisation reproduces at any step)."""
    modes = guideway.beam.modes()
    f_low = float(modes.omega[min(3, modes.n_modes - 1)]) / (2 * np.pi)
    per_span = max(1, modes.n_modes // guideway.beam.n_spans)
    crossing = guideway.beam.span.span_length_m / speed
    return min(1.0 / (40.0 * f_low), crossing / (40.0 * per_span), duration / 500.0)


def integrate_modes(modes: object, forces: FloatArray, dt: float) -> FloatArray:
    """Modal coordinates and velocities (T, beams, modes, 2) from rest under generalised
    forces ``forces`` (T, beams, modes), exact first-order hold per mode."""
    system = modal_state_space(
        modes.omega,  # type: ignore[attr-defined]
        modes.damping_ratio,  # type: ignore[attr-defined]
        modes.mass_per_length_kg_m * modes.length_m,  # type: ignore[attr-defined]
    )
    n_m = system.batch_size
    phis = np.zeros((n_m, 2, 2))
    g0s = np.zeros((n_m, 2))
    g1s = np.zeros((n_m, 2))
    for m in range(n_m):
        phi, g0, g1 = discretise(system.a[m], system.b[m], dt)
        phis[m], g0s[m], g1s[m] = phi, g0[:, 0], g1[:, 0]
    forcing = forces[:-1, :, :, None] * g0s + forces[1:, :, :, None] * g1s  # (T-1, B, M, 2)
    eta = np.zeros((*forces.shape, 2))
    _modal_recurrence(phis, np.ascontiguousarray(forcing), eta)
    return eta


@numba.njit(cache=True)
def _modal_recurrence(phis: FloatArray, forcing: FloatArray, eta: FloatArray) -> None:
    """``eta[i + 1, b, m] = Phi_m eta[i, b, m] + forcing[i, b, m]`` from ``eta[0] = 0`` (the
    exact per-mode recurrence of :func:`integrate_modes`, compiled: a Python loop over the
    steps cost a few microseconds per step)."""
    for i in range(forcing.shape[0]):
        for b in range(forcing.shape[1]):
            for m in range(forcing.shape[2]):
                s0, s1 = eta[i, b, m, 0], eta[i, b, m, 1]
                eta[i + 1, b, m, 0] = phis[m, 0, 0] * s0 + phis[m, 0, 1] * s1 + forcing[i, b, m, 0]
                eta[i + 1, b, m, 1] = phis[m, 1, 0] * s0 + phis[m, 1, 1] * s1 + forcing[i, b, m, 1]


def pressure_load_max_deflection(
    guideway: Guideway,
    *,
    load_length_over_span: float,
    crossing_frequency_ratio: float,
    vehicle_weight_n: float,
    point_m: float | None = None,
) -> float:
    """Largest deflection over ``y*`` at ``point_m`` (default: middle of the first span) for a
    uniform load of intensity ``W / L_s`` and length ``L_p`` crossing at ``V_c``
    [NMI92 Figs. 5.1, 5.2]; the load enters the beam from the left and leaves it."""
    span = guideway.beam.span
    length = check_positive("load_length_over_span", load_length_over_span) * span.span_length_m
    vc = check_positive("crossing_frequency_ratio", crossing_frequency_ratio)
    speed = vc * span.f_star_hz * span.span_length_m
    force = vehicle_weight_n * length / span.span_length_m
    start = guideway.start_m - 0.5 * length
    travel = guideway.length_m + length
    point = guideway.start_m + 0.5 * span.span_length_m if point_m is None else point_m
    res = MovingLoadSolver().solve(
        [MovingLoad(force_n=force, position_m=start, length_m=length)],
        guideway,
        speed_m_per_s=speed,
        duration_s=travel / speed,
        points_m=[point],
    )
    return float(res.history.deflection.max()) / span.y_star_m(vehicle_weight_n)
