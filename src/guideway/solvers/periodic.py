"""Periodic steady state on a span-periodic guideway: exact per-piece solution or harmonic sum.

``PeriodicSteadyStateSolver(method="auto")`` (the default) solves piecewise-polynomial
profiles (steps, ramps, the parabolic camber and their sums; point contacts or pads)
exactly, piece by piece with the matrix exponential (:mod:`guideway.solvers.periodic_exact`),
and every other profile (a sine camber, sinusoids) by the converged harmonic sum below;
``method="exact"`` or ``"harmonic"`` forces one (the harmonic sum is the exact method's
independent check in the tests).

A profile of period ``P`` (:mod:`guideway.models.span_profiles`) passed at speed ``v > 0``
is a periodic input of period ``T = P/v``; suspension ``i`` at train position ``X_i`` sees
``u_i(t) = sum_k c_k exp(j w_k X_i/v) exp(j w_k t)``, ``w_k = 2 pi k v/P``. Every output of
the model of :mod:`guideway.models.equations` is then ::

    y(t) = sum_k Y_k exp(j w_k t),   Y_k = c_k H_y(j w_k)

with ``H_y`` the frequency response of :mod:`guideway.solvers.frequency` (delays and pads
included), and its mean square over a period is ``|Y_0|^2 + 2 sum_{k>=1} |Y_k|^2``.

Steps and impulses
------------------
At a height step ``Delta`` the guideway velocity contains ``Delta delta(t - t_j)``; a relative
damper (``B_s`` of Model I, ``B_u`` of Models III/IV) passes it on as an impulse, so the body
(or module) acceleration contains a Dirac term ``G Delta delta(t - t_j)`` with
``G = Y_a M^-1 C_g``. Following the study (docs/models.md §4.2), the **reported accelerations
exclude that Dirac part** -- as a time integration would -- while the dynamics (the velocity
jump it causes) and hence every gap and the regular part of the acceleration keep it:
``Y_k^reg = Y_k - G (v d_k) exp(j w_k X_i / v)`` with ``d_k`` the Fourier coefficients of
the jump train. Finite pads smooth a step, so they carry no impulse.

Convergence
-----------
The harmonic count is doubled (from ``initial_harmonics``) until every mean square,
corrected for the tail ``sum_{k>K} |Y_k|^2 ~ C/K`` (``C`` the mean of ``k^2 |Y_k|^2`` over the
last octave of harmonics, the decay of a response with jumps), changes by less than ``rtol``
between doublings. A run that does not converge within ``max_harmonics`` raises
:class:`~guideway.errors.SolverError`.

Time histories over one period (and peak values) come from exact integration over one
period from the periodic initial state (:func:`guideway.solvers.time_domain.periodic_steady_state`):
a truncated harmonic sum would overshoot (Gibbs) at the jumps a step causes.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.errors import GuidewayValueError, SolverError, check_positive
from guideway.models.equations import LinearModel, assemble
from guideway.models.linear_system import vehicle_poles
from guideway.models.span_profiles import PeriodicProfile
from guideway.models.vehicle import Car, Train
from guideway.solvers.frequency import frequency_response_array
from guideway.solvers.periodic_exact import exact_applies, exact_mean_squares
from guideway.solvers.results import (
    DISPLACEMENT_VARIABLES,
    ResultAccessors,
    as_result,
    callable_dataset,
    history_psd,
    outputs_to_dataset,
)
from guideway.solvers.time_domain import TimeResponse, periodic_steady_state

__all__ = ["PeriodicResponse", "PeriodicSteadyStateSolver", "impulse_gain"]

ComplexArray = npt.NDArray[np.complex128]
FloatArray = npt.NDArray[np.float64]


def impulse_gain(model: LinearModel) -> FloatArray:
    """``G = Y_a M^-1 C_g + W_v`` (B, p, m): the Dirac weight in each output per unit step
    of each input (point contacts)."""
    minv_cg = np.linalg.solve(model.mass, model.input_damping)
    return np.asarray(model.y_a @ minv_cg + model.w_v[None], dtype=float)


def harmonic_coefficients(
    model: LinearModel,
    profile: PeriodicProfile,
    speed: float,
    k: npt.NDArray[np.int64],
    *,
    exclude_impulse: bool,
) -> ComplexArray:
    """``Y_k`` (B, len(k), p) of every output, the impulse part removed if asked."""
    period = profile.period_m
    f = k * speed / period
    h = frequency_response_array(model, f, speed)
    y = profile.fourier(k)[None, :, None] * h
    if exclude_impulse:
        x_jump, size = profile.jumps()
        if size.size:
            d = (np.exp(-2j * np.pi * np.outer(k, x_jump) / period) @ size) / period  # (K,)
            omega = 2.0 * np.pi * f
            point = model.pad_lengths_m == 0.0
            delay = np.exp(1j * omega[:, None] * model.input_positions_m[None, :] / speed)
            delay = delay * point[None, :]
            impulses = (speed * d)[:, None] * delay  # (K, m): Dirac coefficients of u_i'
            y = y - np.einsum("bpm,km->bkp", impulse_gain(model), impulses)
    return np.asarray(y, dtype=complex)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PeriodicResponse(ResultAccessors):
    """Periodic steady state of a vehicle (or batch) on a span-periodic profile (the
    accessors of :class:`~guideway.solvers.results.SolverResult`: ``rms``, ``peak``,
    ``history``, ``psd`` over one period).

    Attributes
    ----------
    rms
        RMS over one period of every output (Dataset; ``design`` dim for a batch).
    method
        ``"exact"`` (per-piece matrix exponential) or ``"harmonic"`` (converged sum).
    n_harmonics
        Harmonics used (the converged count; 0 for the exact method).
    coefficients
        ``Y_k`` for ``k = 0..n_harmonics`` (B, K+1, p), impulses excluded as configured;
        None for the exact method (:func:`harmonic_coefficients` gives any of them).
    """

    model: LinearModel
    profile: PeriodicProfile
    speed_m_per_s: float
    rms: xr.Dataset
    coefficients: ComplexArray | None
    n_harmonics: int
    single: bool
    method: str = "harmonic"

    @property
    def period_s(self) -> float:
        return self.profile.period_m / self.speed_m_per_s

    def time_history(self, n_samples: int = 2000, *, design: int = 0) -> TimeResponse:
        """Every output over one period of the steady state (``history``: dim ``time`` [s],
        coordinate ``train_position_m = v t``).

        Computed by exact integration over one period from the periodic initial state
        (:func:`guideway.solvers.time_domain.periodic_steady_state`), so jumps of the
        response show no Gibbs overshoot; ``n_samples`` per period.
        """
        if n_samples < 16:
            raise GuidewayValueError("n_samples", n_samples, "must be >= 16")
        return periodic_steady_state(
            self.model, self.profile, self.speed_m_per_s, n_samples, design=design
        )

    def peak_sampled(self, n_samples: int = 2000) -> xr.Dataset:
        """Largest ``|y(t)|`` over a period of every output (``design`` dim for a batch),
        from ``n_samples`` per period."""
        peaks = [self.time_history(n_samples, design=d).peak for d in range(self.model.batch_size)]
        return peaks[0] if self.single else as_result(xr.concat(peaks, dim="design"))

    @functools.cached_property
    def _histories(self) -> tuple[TimeResponse, ...]:
        return tuple(self.time_history(design=d) for d in range(self.model.batch_size))

    @functools.cached_property
    def peak(self) -> xr.Dataset:
        """Largest ``|y(t)|`` over a period (2000 samples; :meth:`peak_sampled` for
        another count); calling it, the method form of earlier versions, is deprecated."""
        peaks = [h.peak for h in self._histories]
        value = peaks[0] if self.single else xr.concat(peaks, dim="design")
        return callable_dataset(value, "PeriodicResponse.peak", "peak_sampled", self.peak_sampled)

    @functools.cached_property
    def history(self) -> xr.Dataset:
        """Every output over one period (2000 samples, ``design`` dim for a batch);
        :meth:`time_history` for another count, the left limits and windows."""
        histories = [h.history for h in self._histories]
        return histories[0] if self.single else as_result(xr.concat(histories, dim="design"))

    @functools.cached_property
    def psd(self) -> xr.Dataset:
        """PSD estimate of the one-period history (a periodogram: the response is a line
        spectrum at the harmonics ``k v / P``, whose powers are ``coefficients``)."""
        outputs = self.history.drop_vars(
            [v for v in DISPLACEMENT_VARIABLES if v in self.history.data_vars]
        )
        return history_psd(outputs.drop_vars("train_position_m"))


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class PeriodicSteadyStateSolver:
    """Exact periodic steady state (see the module docstring).

    Parameters
    ----------
    method
        ``"auto"``: the exact per-piece solution where it applies (piecewise-polynomial
        profile), else the harmonic sum; ``"exact"`` (refuses a profile or
        vehicle it does not apply to, naming why) or ``"harmonic"``.
    rtol
        Convergence criterion on every mean square between harmonic doublings.
    initial_harmonics, max_harmonics
        First and largest harmonic count.
    exclude_impulse
        Remove the Dirac part a relative damper transmits at a step from the reported
        accelerations (the study's convention); True by default.
    points_m, model_i_pitch_quirk
        As for :class:`~guideway.solvers.random.RandomResponseSolver`.
    """

    rtol: float = 1e-6
    initial_harmonics: int = 256
    max_harmonics: int = 2**17
    exclude_impulse: bool = True
    points_m: tuple[float, ...] = ()
    model_i_pitch_quirk: bool = False
    method: Literal["auto", "exact", "harmonic"] = "auto"

    def __post_init__(self) -> None:
        if self.method not in ("auto", "exact", "harmonic"):
            raise GuidewayValueError("method", self.method, "must be 'auto', 'exact' or 'harmonic'")
        check_positive("rtol", self.rtol)
        if self.initial_harmonics < 8 or self.max_harmonics < self.initial_harmonics:
            raise GuidewayValueError(
                "initial_harmonics", self.initial_harmonics, "needs 8 <= initial <= max_harmonics"
            )

    def solve(
        self,
        vehicle: Car | Train | Sequence[Car | Train],
        *,
        profile: PeriodicProfile,
        speed_m_per_s: float,
    ) -> PeriodicResponse:
        """Steady state of the vehicle(s) on ``profile`` at ``speed_m_per_s`` (> 0)."""
        if not isinstance(profile, PeriodicProfile):
            raise GuidewayValueError("profile", profile, "must be a span-periodic profile")
        speed = check_positive("speed_m_per_s", speed_m_per_s)
        single = isinstance(vehicle, Car | Train)
        model = assemble(
            vehicle, points_m=self.points_m, model_i_pitch_quirk=self.model_i_pitch_quirk
        )
        vehicle_poles(model)  # refuse unstable or undamped vehicles up front
        method = self._method(model, profile)
        coeffs: ComplexArray | None = None
        if method == "exact":
            pieces = profile.polynomial_pieces()  # type: ignore[attr-defined]
            current = exact_mean_squares(model, pieces, speed, exclude_impulse=self.exclude_impulse)
            k_count = 0
        else:
            coeffs, current = self._converged_coefficients(model, profile, speed)
            k_count = coeffs.shape[1] - 1
        rms = outputs_to_dataset(
            np.sqrt(np.maximum(current, 0.0)),
            model,
            leading_dims=("design",),
            squeeze_design=single,
            attrs={
                "speed_m_per_s": speed,
                "period_m": profile.period_m,
                "profile": type(profile).__name__,
                "n_harmonics": k_count,
                "method": method,
                "quantity": "rms over one period",
            },
        )
        return PeriodicResponse(
            model=model,
            profile=profile,
            speed_m_per_s=speed,
            rms=rms,
            coefficients=coeffs,
            n_harmonics=k_count,
            single=single,
            method=method,
        )

    def _method(self, model: LinearModel, profile: PeriodicProfile) -> str:
        """``"exact"`` or ``"harmonic"`` for this model and profile."""
        if self.method == "harmonic":
            return "harmonic"
        why_not = exact_applies(model, profile)
        if why_not is None:
            return "exact"
        if self.method == "exact":
            raise GuidewayValueError("method", "exact", f"{why_not}; got {profile!r}")
        return "harmonic"

    def _converged_coefficients(
        self, model: LinearModel, profile: PeriodicProfile, speed: float
    ) -> tuple[ComplexArray, FloatArray]:
        """``Y_k`` for ``k = 0..K`` and the mean squares, doubling ``K`` from
        ``initial_harmonics`` until every mean square changes by less than ``rtol``."""
        k_count = self.initial_harmonics
        coeffs = harmonic_coefficients(
            model, profile, speed, np.arange(k_count + 1), exclude_impulse=self.exclude_impulse
        )
        previous = _mean_square(coeffs)
        while True:
            k_new = np.arange(k_count + 1, 2 * k_count + 1)
            more = harmonic_coefficients(
                model, profile, speed, k_new, exclude_impulse=self.exclude_impulse
            )
            coeffs = np.concatenate([coeffs, more], axis=1)
            k_count *= 2
            current = _mean_square(coeffs)
            scale = np.maximum(np.abs(current), 1e-300)
            if np.all(np.abs(current - previous) <= self.rtol * scale):
                return coeffs, current
            if 2 * k_count > self.max_harmonics:
                worst = float(np.max(np.abs(current - previous) / scale))
                raise SolverError(
                    f"harmonic sum not converged to rtol={self.rtol:g} with {k_count} harmonics "
                    f"(last relative change {worst:.2g}); raise max_harmonics or rtol"
                )
            previous = current


def _mean_square(coeffs: ComplexArray) -> FloatArray:
    """Mean square over a period, with the ``C/K`` tail estimate (B, p)."""
    power = np.abs(coeffs) ** 2
    k_max = coeffs.shape[1] - 1
    partial = power[:, 0] + 2.0 * power[:, 1:].sum(axis=1)
    k = np.arange(k_max + 1)
    last = slice(k_max // 2 + 1, k_max + 1)
    c_tail = (k[last] ** 2 * power[:, last].transpose(0, 2, 1)).mean(axis=2)
    # sum_{k>K} 1/k^2 ~ 1/K - 1/(2K^2)
    tail = 2.0 * c_tail * (1.0 / k_max - 0.5 / k_max**2)
    return np.asarray(partial + tail, dtype=float)
