"""Where the linear (equivalent-spring) model of a magnet suspension stops being accurate.

For a car on magnets over a harmonic guideway ``z = a cos(2 pi x / lambda)`` the
*difference* is the RMS of ``a_nonlinear(t) - a_linearised(t)`` over the settled part of
the run (``t >= settle_s``), relative to the RMS of ``a_linearised``, for the body
acceleration at each car's c.g. (the largest over the cars). The linearised run scales
exactly with ``a``, so it is computed once, at the smallest amplitude, and scaled.

:func:`amplitude_of_linear_error` finds the amplitude where the difference first exceeds a
threshold (default 10 %): doubling from ``start_m`` until it is exceeded, then geometric
bisection until the bracket ``hi/lo`` is within ``1 + rel_tol``. A touchdown counts as
exceeded (the linear model has no contact). The difference is assumed to grow with the
amplitude (the evaluations are returned so that a caller can check it did).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from guideway.errors import GuidewayValueError, check_positive
from guideway.models.span_profiles import HarmonicProfile
from guideway.solvers.magnet_time_domain import MagnetCar, simulate_magnet_train

__all__ = ["LinearErrorSearch", "amplitude_of_linear_error", "linearisation_difference"]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class _Case:
    cars: tuple[MagnetCar, ...]
    wavelength_m: float
    speed_m_per_s: float
    duration_s: float
    settle_s: float


def _acceleration(case: _Case, amplitude_m: float, model: str) -> np.ndarray | None:
    """Settled body accelerations (time, car), or None after a touchdown."""
    run = simulate_magnet_train(
        case.cars, HarmonicProfile(wavelength_m=case.wavelength_m, amplitude_m=amplitude_m),
        speed_m_per_s=case.speed_m_per_s, duration_s=case.duration_s, model=model,
    )  # fmt: skip
    if run.touchdown:
        return None
    acc = run.result["body_acceleration_m_s2"]
    return np.asarray(acc.sel(time=slice(case.settle_s, None)).values)


def _difference(nonlinear: np.ndarray | None, linear: np.ndarray) -> float:
    if nonlinear is None:
        return math.inf
    num = np.sqrt(np.mean((nonlinear - linear) ** 2, axis=0))
    return float(np.max(num / np.sqrt(np.mean(linear**2, axis=0))))


def linearisation_difference(
    cars: Sequence[MagnetCar], amplitudes_m: Sequence[float], *, wavelength_m: float = 25.0,
    speed_m_per_s: float = 125.0, duration_s: float = 3.0, settle_s: float | None = None,
) -> pd.DataFrame:  # fmt: skip
    """The difference (module docstring) at each amplitude: columns ``amplitude_m``,
    ``difference`` (``inf`` after a touchdown)."""
    case = _case(cars, wavelength_m, speed_m_per_s, duration_s, settle_s)
    amps = [check_positive(f"amplitudes_m[{i}]", a) for i, a in enumerate(amplitudes_m)]
    if not amps:
        raise GuidewayValueError("amplitudes_m", amplitudes_m, "needs at least one amplitude")
    unit = _acceleration(case, 1e-6, "linearised")
    assert unit is not None  # a linearised run never touches down at 1 micrometre
    rows = [
        {"amplitude_m": a,
         "difference": _difference(_acceleration(case, a, "nonlinear"), unit * (a / 1e-6))}
        for a in amps
    ]  # fmt: skip
    return pd.DataFrame(rows)


def _case(
    cars: Sequence[MagnetCar], wavelength_m: float, speed: float, duration: float,
    settle: float | None,
) -> _Case:  # fmt: skip
    d = check_positive("duration_s", duration)
    s = 0.5 * d if settle is None else float(settle)
    if not 0.0 <= s < d:
        raise GuidewayValueError("settle_s", settle, f"must lie in [0, duration_s = {d:g}) s")
    return _Case(cars=tuple(cars), wavelength_m=check_positive("wavelength_m", wavelength_m),
                 speed_m_per_s=check_positive("speed_m_per_s", speed), duration_s=d,
                 settle_s=s)  # fmt: skip


@dataclasses.dataclass(frozen=True, slots=True)
class LinearErrorSearch:
    """Result of :func:`amplitude_of_linear_error`: the bracket ``[below_m, above_m]``
    (difference at or under / over the threshold), its geometric middle ``amplitude_m``
    and every evaluation (``amplitude_m``, ``difference``, in the order made)."""

    below_m: float
    above_m: float
    threshold: float
    evaluations: pd.DataFrame

    @property
    def amplitude_m(self) -> float:
        return math.sqrt(self.below_m * self.above_m)


def amplitude_of_linear_error(
    cars: Sequence[MagnetCar], *, threshold: float = 0.10, start_m: float = 1e-3,
    rel_tol: float = 0.05, max_m: float = 0.1, wavelength_m: float = 25.0,
    speed_m_per_s: float = 125.0, duration_s: float = 3.0, settle_s: float | None = None,
) -> LinearErrorSearch:  # fmt: skip
    """The amplitude where the nonlinear-vs-linearised difference first exceeds
    ``threshold``, bracketed within ``1 + rel_tol`` (module docstring)."""
    check_positive("threshold", threshold)
    check_positive("rel_tol", rel_tol)
    case = _case(cars, wavelength_m, speed_m_per_s, duration_s, settle_s)
    unit = _acceleration(case, 1e-6, "linearised")
    assert unit is not None
    rows: list[dict[str, float]] = []

    def diff(a: float) -> float:
        d = _difference(_acceleration(case, a, "nonlinear"), unit * (a / 1e-6))
        rows.append({"amplitude_m": a, "difference": d})
        return d

    lo, hi = 0.0, check_positive("start_m", start_m)
    while diff(hi) <= threshold:
        lo, hi = hi, 2.0 * hi
        if hi > max_m:
            raise GuidewayValueError(
                "max_m", max_m, f"the difference stays within {threshold:g} up to {lo:g} m"
            )
    if lo == 0.0:
        raise GuidewayValueError(
            "start_m", start_m, f"the difference already exceeds {threshold:g} there; start lower"
        )
    while hi / lo > 1.0 + rel_tol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if diff(mid) <= threshold else (lo, mid)
    return LinearErrorSearch(below_m=lo, above_m=hi, threshold=threshold,
                             evaluations=pd.DataFrame(rows))  # fmt: skip
