"""The accumulator of a coupled run: what is saved of the samples the stepper produces.

Always kept, in memory independent of the number of steps: the RMS (trapezoidal) and the
peak ``|y|`` of every vehicle output over each requested time window, and the largest
midspan deflection and sagging moment over the whole run. With ``keep_history`` the
samples themselves too (memory then grows with the steps).

Runs with nonlinear force elements (:mod:`guideway.solvers.coupled_nonlinear`) keep their
state samples in a :class:`StateRecord`, whose :class:`TouchdownWatch` detects the first
gap at or below its clearance: the record then says so and the run stops there.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.solvers.coupled_system import CoupledSystem, Samples
from guideway.solvers.results import add_displacements, outputs_to_dataset

__all__ = [
    "CoupledWindow", "RunAccumulator", "StateRecord", "TouchdownEvent", "TouchdownWatch",
    "WindowStats",
]  # fmt: skip

FloatArray = npt.NDArray[np.floating[Any]]


class CoupledWindow:
    """Metrics of a coupled run over one time window ``window_s`` [s].

    ``rms`` divides the (trapezoidal) integral of ``y^2`` by the window's length,
    ``rms_over_samples`` by the time between its first and last sample (the two agree when
    samples fall on the window's ends); ``peak`` is the largest ``|y|`` and
    ``max_deflection_m`` the largest midspan deflection [m, down] at the window's samples.
    Each is labelled on first access from the window's final statistics (a run's settling
    watch reads one of them per window).
    """

    def __init__(self, system: CoupledSystem, stats: WindowStats) -> None:
        self.window_s = stats.window_s
        self._system = system
        self._stats = stats.snapshot()

    def _dataset(self, values: FloatArray, attrs: dict[str, Any] | None = None) -> xr.Dataset:
        return outputs_to_dataset(values, self._system.model, leading_dims=(), attrs=attrs)

    @functools.cached_property
    def rms(self) -> xr.Dataset:
        start, end = self.window_s
        attrs = {"window_start_s": start, "window_end_s": end, "quantity": "rms"}
        return self._dataset(self._stats.rms(), attrs)

    @functools.cached_property
    def rms_over_samples(self) -> xr.Dataset:
        first, last = self._stats.first_s, self._stats.last_s
        attrs = {"window_start_s": first, "window_end_s": last, "quantity": "rms"}
        return self._dataset(self._stats.rms(over_samples=True), attrs)

    def rms_at(self, quantity: str, location: str | None = None) -> FloatArray:
        """The RMS over the window (``rms``'s values) of every output of ``quantity`` (at
        ``location``: ``"center"``, ``"s1"``, ...; every car), unlabelled: what a settling
        watch needs without building a dataset."""
        rows = [
            i for i, info in enumerate(self._system.model.outputs)
            if info.quantity == quantity and (location is None or info.location == location)
        ]  # fmt: skip
        return self._stats.rms()[rows]

    @functools.cached_property
    def peak(self) -> xr.Dataset:
        return self._dataset(self._stats.peak)

    @functools.cached_property
    def max_deflection_m(self) -> xr.DataArray:
        coords = {"midspan_x_m": ("midspan", self._system.midspans_m)}
        return xr.DataArray(self._stats.max_deflection, dims="midspan", coords=coords,
                            attrs={"units": "m"})  # fmt: skip


class WindowStats:
    """Running integral of ``y^2`` (trapezoidal), peak ``|y|`` and largest midspan
    deflection over ``[start, end]`` [s] of samples added in time order."""

    def __init__(self, window_s: tuple[float, float], n_outputs: int, n_midspans: int) -> None:
        self.window_s = window_s
        self.sum_sq = np.zeros(n_outputs)
        self.peak = np.zeros(n_outputs)
        self.max_deflection = np.full(n_midspans, -np.inf)
        self.first_s = self.last_s = np.nan  # times of the first and last in-window samples
        self._prev: tuple[float, FloatArray] | None = None  # last in-window (time, y^2)

    def add(self, t: FloatArray, y: FloatArray, deflection: FloatArray) -> None:
        inside = (t >= self.window_s[0] - 1e-12) & (t <= self.window_s[1] + 1e-12)
        if not np.any(inside):
            return
        if self._prev is None:
            self.first_s = float(t[inside][0])
        self.last_s = float(t[inside][-1])
        np.maximum(self.max_deflection, deflection[inside].max(axis=0), out=self.max_deflection)
        tw, sq = t[inside], y[inside] ** 2
        if self._prev is not None:
            tw = np.concatenate([[self._prev[0]], tw])
            sq = np.vstack([self._prev[1][None], sq])
        self.sum_sq = self.sum_sq + (0.5 * (sq[1:] + sq[:-1]) * np.diff(tw)[:, None]).sum(axis=0)
        self._prev = (float(tw[-1]), sq[-1])
        self.peak = np.maximum(self.peak, np.abs(y[inside]).max(axis=0))

    def snapshot(self) -> WindowStats:
        """An independent copy of the statistics so far (later samples do not change it)."""
        copy = WindowStats.__new__(WindowStats)
        copy.__dict__.update(self.__dict__)
        copy.sum_sq, copy.peak = self.sum_sq.copy(), self.peak.copy()
        copy.max_deflection = self.max_deflection.copy()
        return copy

    def rms(self, over_samples: bool = False) -> FloatArray:
        """RMS over the window (``over_samples``: over its first to last sample)."""
        span = self.last_s - self.first_s if over_samples else self.window_s[1] - self.window_s[0]
        return np.asarray(np.sqrt(self.sum_sq / span))


class RunAccumulator:
    """Metrics over ``windows_s`` (the first is the run's reported window), largest midspan
    deflection and moment, and optionally the histories, of a run of ``system``."""

    def __init__(
        self, system: CoupledSystem, windows_s: list[tuple[float, float]], keep_history: bool
    ) -> None:
        self.system = system
        n_out, n_mid = len(system.model.outputs), system.midspans_m.size
        self.windows = [WindowStats(w, n_out, n_mid) for w in windows_s]
        self.max_deflection = np.full(n_mid, -np.inf)
        self.max_moment = np.full(n_mid, -np.inf)
        self._history: list[tuple[FloatArray, Samples]] | None = [] if keep_history else None

    def add(self, t: FloatArray, samples: Samples) -> None:
        """Samples at the times ``t`` (after those already added)."""
        np.maximum(self.max_deflection, samples.deflection.max(axis=0), out=self.max_deflection)
        np.maximum(self.max_moment, samples.moment.max(axis=0), out=self.max_moment)
        for window in self.windows:
            window.add(t, samples.y, samples.deflection)
        if self._history is not None:
            self._history.append((t, samples))

    def keep(self, t: FloatArray, samples: Samples) -> None:
        """Keep samples in the history only (their metrics are accumulated elsewhere: the
        compiled runs of :mod:`guideway.solvers.coupled_batch`)."""
        if self._history is not None:
            self._history.append((t, samples))

    def window_datasets(
        self, index: int = 0, over_samples: bool = False
    ) -> tuple[xr.Dataset, xr.Dataset]:
        """RMS (``over_samples``: over the window's first to last sample) and peak datasets
        of window ``index``."""
        model, stats = self.system.model, self.windows[index]
        window = stats.window_s
        rms = outputs_to_dataset(
            stats.rms(over_samples)[None], model, leading_dims=("design",), squeeze_design=True,
            attrs={"window_start_s": window[0], "window_end_s": window[1], "quantity": "rms"},
        )  # fmt: skip
        peaks = outputs_to_dataset(
            stats.peak[None], model, leading_dims=("design",), squeeze_design=True
        )
        return rms, peaks

    def window(self, index: int) -> CoupledWindow:
        """:class:`CoupledWindow` of window ``index`` (its statistics so far)."""
        return CoupledWindow(self.system, self.windows[index])

    def maxima(self) -> tuple[xr.DataArray, xr.DataArray]:
        """Largest midspan deflection [m, down] and sagging moment [N m] over the run."""
        coords = {"midspan_x_m": ("midspan", self.system.midspans_m)}
        max_d = xr.DataArray(self.max_deflection, dims="midspan", coords=coords,
                             attrs={"units": "m"})  # fmt: skip
        max_m = xr.DataArray(self.max_moment, dims="midspan", coords=coords,
                             attrs={"units": "N m"})  # fmt: skip
        return max_d, max_m

    def history(self, duration_s: float, time_step_s: float) -> xr.Dataset | None:
        """The kept samples as a labelled Dataset (None without ``keep_history``)."""
        if self._history is None:
            return None
        system = self.system
        times = np.concatenate([t for t, _ in self._history])
        y, defl, force, disp, moment = (
            np.concatenate(a) for a in zip(*(s for _, s in self._history), strict=True)
        )
        x_train = system.origin0_m + system.speed_m_per_s * times
        history = outputs_to_dataset(
            y[None], system.model, leading_dims=("design", "time"), squeeze_design=True,
            leading_coords={"time": ("time", times, {"units": "s"}),
                            "train_position_m": ("time", x_train)},
            attrs={"duration_s": duration_s, "time_step_s": time_step_s},
        )  # fmt: skip
        history["deflection"] = (("time", "midspan"), defl, {"units": "m", "sign": "down"})
        history["force"] = (("time", "suspension"), force, {"units": "N", "sign": "down"})
        history["moment"] = (("time", "midspan"), moment, {"units": "N m", "sign": "sagging"})
        history = history.assign_coords(midspan_x_m=("midspan", system.midspans_m))
        return add_displacements(history, system.model, disp)


class TouchdownEvent(NamedTuple):
    """A touchdown: when [s], which contact (element index), the gap then [m] (the
    clearance at a crossing within a step; the gap just after a jump of the guideway at a
    jump) and the sample it was detected at."""

    time_s: float
    contact: int
    gap_m: float
    sample: int


class TouchdownWatch:
    """Watches the gaps of samples added in time order for the first at or below the
    contacts' ``clearances_m``: the crossing time is interpolated linearly between the last
    sample above and the first at or below (the same time when a jump of the guideway
    closes the gap between a kink's left and right limits)."""

    def __init__(self, clearances_m: FloatArray) -> None:
        self.clearances_m = np.asarray(clearances_m, dtype=float)
        self.event: TouchdownEvent | None = None
        self._prev: tuple[float, FloatArray] | None = None
        self._count = 0

    def check(self, t: float, gaps_m: FloatArray) -> TouchdownEvent | None:
        """The event if the sample at ``t`` (gaps ``gaps_m`` [m]) touches down (the first
        one; later samples are not looked at)."""
        if self.event is not None:
            return self.event
        margin = np.asarray(gaps_m, dtype=float) - self.clearances_m
        sample, self._count = self._count, self._count + 1
        down = np.flatnonzero(margin <= 0.0)
        if down.size == 0:
            self._prev = (t, margin)
            return None
        times = np.full(down.size, t)
        if self._prev is not None and t > self._prev[0]:
            t0, m0 = self._prev[0], self._prev[1][down]
            times = t0 + (t - t0) * m0 / (m0 - margin[down])
        first = int(np.argmin(times))
        k = int(down[first])
        jump = self._prev is None or t <= self._prev[0]
        gap = float(gaps_m[k]) if jump else float(self.clearances_m[k])
        self.event = TouchdownEvent(float(times[first]), k, gap, sample)
        return self.event


class StateRecord:
    """The samples of a nonlinear coupled run kept for its histories: time, displacements,
    velocities and internal states (those flagged ``keep``, and always the touchdown's),
    with the :class:`TouchdownWatch` of the contacts' ``clearances_m``."""

    def __init__(self, clearances_m: FloatArray) -> None:
        self.watch = TouchdownWatch(clearances_m)
        self._rows: list[tuple[float, FloatArray, FloatArray, FloatArray]] = []

    def add(
        self, t: float, d: FloatArray, v: FloatArray, e: FloatArray, gaps_m: FloatArray,
        keep: bool, t_sample: float | None = None,
    ) -> bool:  # fmt: skip
        """Add the sample at ``t`` (kept at ``t_sample``, default ``t``: a kink's right
        limit is kept just after it); False when it touched down (the run stops there)."""
        event = self.watch.check(t, gaps_m)
        if keep or event is not None:
            self._rows.append((t if t_sample is None else t_sample, d.copy(), v.copy(), e.copy()))
        return event is None

    @property
    def touchdown(self) -> TouchdownEvent | None:
        return self.watch.event

    def arrays(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Times ``(T,)``, displacements, velocities ``(T, n)`` and states ``(T, states)``."""
        t, d, v, e = zip(*self._rows, strict=True)
        return np.array(t), np.array(d), np.array(v), np.array(e)
