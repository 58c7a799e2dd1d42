"""Span-periodic guideway geometry [NMI92 §4, Fig. 2.4; docs/models.md §4.2].

Elevated guideways are built from spans of length ``L_s`` between piers at ``x = k L_s``;
construction leaves a periodic geometry. Each profile here is exactly periodic with period
``period_m`` and gives

* ``elevation(x)`` — ``z_g(x)`` [m];
* ``fourier(k)`` — the exact complex Fourier coefficients ``c_k`` of
  ``z_g(x) = sum_k c_k exp(j 2 pi k x / P)`` (two-sided, ``c_-k = conj(c_k)``);
* ``jumps()`` — positions in ``[0, P)`` and sizes of the discontinuities of ``z_g`` (a
  relative damper transmits an impulse there; see :mod:`guideway.solvers.periodic`);
* ``polynomial_pieces()`` (steps, ramps, the parabolic camber and their superpositions) —
  the profile over one period as a :class:`PiecewisePolynomial`, for the exact periodic
  steady state of :mod:`guideway.solvers.periodic_exact`.

Profiles (default parameters = the study's: ``L_s = 25 m``, ``h = 1 cm``, ``s = 1e-3``):

* :class:`StepProfile` — span misalignment: span ``i`` of a repeating pattern sits at
  ``pattern[i] h``; default ``(+1/2, -1/2)``, the square wave of period ``2 L_s`` with a jump
  of ``h`` at every pier.
* :class:`RampProfile` — pier misalignment: pier ``i`` at ``pattern[i] s L_s`` and straight
  spans between; default ``(+1/2, -1/2)``, the triangle wave of slope ``+-s``.
* :class:`CamberProfile` — the same arch on every span: ``4 h xi (1 - xi)`` (parabolic) or
  ``h sin(pi xi)`` (sine), ``xi = (x mod L_s)/L_s``.
* :class:`HarmonicProfile` — a sinusoid of given wavelength (closed-form checks, Table 1.1).
* :class:`CompositeProfile` — a superposition (:func:`superpose`), period the least common
  multiple of the parts' periods.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from fractions import Fraction
from typing import ClassVar, Literal, Protocol, Self, runtime_checkable

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError, check_finite, check_positive

__all__ = [
    "CamberProfile",
    "CompositeProfile",
    "HarmonicProfile",
    "PeriodicProfile",
    "PiecewisePolynomial",
    "RampProfile",
    "StepProfile",
    "polynomial_pieces",
    "superpose",
]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]


@runtime_checkable
class PeriodicProfile(Protocol):
    """What every span-periodic profile provides."""

    @property
    def period_m(self) -> float: ...

    def elevation(self, x_m: npt.ArrayLike) -> FloatArray: ...

    def gradient(self, x_m: npt.ArrayLike) -> FloatArray: ...

    def fourier(self, k: npt.ArrayLike) -> ComplexArray: ...

    def jumps(self) -> tuple[FloatArray, FloatArray]: ...

    def scaled(self, factor: float) -> PeriodicProfile: ...


@dataclasses.dataclass(frozen=True, eq=False)
class PiecewisePolynomial:
    """A periodic function given piece by piece over one period ``[0, P)``::

        z(x) = sum_j coefficients[i, j] (x - breaks_m[i])^j,   breaks_m[i] <= x < breaks_m[i+1]

    ``breaks_m`` rises from 0 to ``P`` (``n + 1`` values), ``coefficients`` is ``(n, d + 1)``
    (powers of metres); outside ``[0, P)`` the function repeats. Values at a break are right
    limits.
    """

    breaks_m: FloatArray
    coefficients: FloatArray

    def __post_init__(self) -> None:
        breaks = np.asarray(self.breaks_m, dtype=float)
        coeffs = np.atleast_2d(np.asarray(self.coefficients, dtype=float))
        if breaks.ndim != 1 or breaks.size < 2 or breaks[0] != 0.0 or np.any(np.diff(breaks) <= 0):
            raise GuidewayValueError("breaks_m", self.breaks_m, "must rise strictly from 0")
        if coeffs.shape[0] != breaks.size - 1 or not np.all(np.isfinite(coeffs)):
            raise GuidewayValueError(
                "coefficients", coeffs.shape, f"must be finite, {breaks.size - 1} rows (pieces)"
            )
        object.__setattr__(self, "breaks_m", breaks)
        object.__setattr__(self, "coefficients", coeffs)

    @property
    def period_m(self) -> float:
        return float(self.breaks_m[-1])

    @property
    def degree(self) -> int:
        return int(self.coefficients.shape[1] - 1)

    def taylor(self, x_m: npt.ArrayLike, *, tol: float = 1e-10) -> FloatArray:
        """Coefficients ``t[..., r]`` of ``z(x + xi) = sum_r t[r] xi^r`` for small ``xi >= 0``
        (the piece starting at or after ``x``: right limits; a break within ``tol P`` of
        ``x`` counts as at ``x``)."""
        x = np.asarray(x_m, dtype=float)
        period = self.period_m
        xm = np.mod(x, period)
        xm = np.where(xm > period * (1.0 - tol), xm - period, xm)
        piece = np.searchsorted(self.breaks_m, xm + tol * period, side="right") - 1
        piece = np.clip(piece, 0, self.breaks_m.size - 2)
        delta = xm - self.breaks_m[piece]
        c = self.coefficients[piece]  # (..., d + 1)
        out = np.zeros_like(c)
        for r in range(self.degree + 1):
            for j in range(r, self.degree + 1):
                out[..., r] += c[..., j] * math.comb(j, r) * delta ** (j - r)
        return out

    def __call__(self, x_m: npt.ArrayLike) -> FloatArray:
        """``z(x)`` (right limits at the breaks)."""
        return np.asarray(self.taylor(x_m)[..., 0], dtype=float)

    def integral(self, x_m: npt.ArrayLike) -> FloatArray:
        """``int_0^x z dx'`` for any ``x`` (whole periods add ``int_0^P z``)."""
        x = np.asarray(x_m, dtype=float)
        period, breaks, coeffs = self.period_m, self.breaks_m, self.coefficients
        turns = np.floor(x / period)
        xm = x - turns * period
        powers = np.arange(self.degree + 1) + 1.0
        per_piece = (coeffs * np.diff(breaks)[:, None] ** powers / powers).sum(axis=1)
        cumulative = np.concatenate([[0.0], np.cumsum(per_piece)])
        piece = np.clip(np.searchsorted(breaks, xm, side="right") - 1, 0, breaks.size - 2)
        delta = (xm - breaks[piece])[..., None]
        inside = (coeffs[piece] * delta**powers / powers).sum(axis=-1)
        return np.asarray(turns * cumulative[-1] + cumulative[piece] + inside, dtype=float)

    def box_average(self, length_m: float) -> PiecewisePolynomial:
        """``(1/L) int_{x-L/2}^{x+L/2} z`` (what a pad of length ``L`` sees): one degree more,
        breaks at every break ``+-L/2``. On each piece from ``x_0`` its coefficients are the
        window integral and ``(t_r(x_0 + L/2) - t_r(x_0 - L/2)) / (L (r + 1))``."""
        length = check_positive("pad_length_m", length_m)
        period = self.period_m
        ends = np.concatenate(
            [self.breaks_m[:-1] - 0.5 * length, self.breaks_m[:-1] + 0.5 * length]
        )
        breaks = np.unique(np.append(np.mod(ends, period), 0.0))
        breaks = breaks[np.append(True, np.diff(breaks) > 1e-10 * period)]
        breaks = breaks[breaks < period * (1.0 - 1e-10)]
        x0 = breaks
        coeffs = np.zeros((x0.size, self.degree + 2))
        coeffs[:, 0] = (
            self.integral(x0 + 0.5 * length) - self.integral(x0 - 0.5 * length)
        ) / length
        rises = self.taylor(x0 + 0.5 * length) - self.taylor(x0 - 0.5 * length)
        coeffs[:, 1:] = rises / (length * np.arange(1, self.degree + 2))
        return PiecewisePolynomial(np.append(x0, period), coeffs)

    def tiled(self, period_m: float) -> PiecewisePolynomial:
        """The same function over ``period_m``, a whole multiple of this period."""
        reps = round(period_m / self.period_m)
        starts = (self.breaks_m[:-1][None, :] + self.period_m * np.arange(reps)[:, None]).ravel()
        return PiecewisePolynomial(
            np.append(starts, reps * self.period_m), np.tile(self.coefficients, (reps, 1))
        )


def polynomial_pieces(profile: object) -> PiecewisePolynomial | None:
    """The profile as a :class:`PiecewisePolynomial` over its period, or None where it is not
    piecewise polynomial (a sine camber, a sinusoid) or does not say."""
    pieces = getattr(profile, "polynomial_pieces", None)
    return None if pieces is None else pieces()


def _pattern(field: str, values: Sequence[float]) -> tuple[float, ...]:
    out = tuple(check_finite(field, v) for v in values)
    if not out:
        raise GuidewayValueError(field, values, "needs at least one entry")
    return out


def _amplitude(field: str, value: float) -> float:
    v = check_finite(field, value)
    if v == 0.0:
        raise GuidewayValueError(field, value, "must be non-zero (use no profile instead)")
    return v


def _piecewise_constant_fourier(
    levels: Sequence[float], span: float, k: npt.NDArray[np.int64]
) -> ComplexArray:
    """Coefficients of a function equal to ``levels[i]`` on span ``i`` (period ``n span``)."""
    n = len(levels)
    kk = np.asarray(k, dtype=float)
    out = np.zeros(kk.shape, dtype=complex)
    zero = kk == 0
    out[zero] = np.mean(levels)
    kz = kk[~zero]
    theta = 2.0 * np.pi * kz / n  # phase advance per span
    # (1/n) sum_i levels_i int_0^1 exp(-j theta (i + u)) du
    per_span = (1.0 - np.exp(-1j * theta)) / (1j * theta)
    phases = np.exp(-1j * np.outer(kz, 2.0 * np.pi * np.arange(n) / n))
    out[~zero] = per_span * (phases @ np.asarray(levels, dtype=float)) / n
    return out


def _piers_between(span_length_m: float, lo: float, hi: float) -> FloatArray:
    first, last = math.ceil(lo / span_length_m), math.floor(hi / span_length_m)
    return np.asarray(np.arange(first, last + 1) * span_length_m, dtype=float)


class _RepeatingSpans:
    """What step and ramp profiles share: a pattern repeated every ``len(pattern)`` spans and
    one amplitude field (named by ``_amplitude_field``)."""

    __slots__ = ()
    _amplitude_field: ClassVar[str]
    span_length_m: float
    pattern: tuple[float, ...]

    def _validate(self) -> None:
        object.__setattr__(
            self, "span_length_m", check_positive("span_length_m", self.span_length_m)
        )
        name = self._amplitude_field
        object.__setattr__(self, name, _amplitude(name, getattr(self, name)))
        object.__setattr__(self, "pattern", _pattern("pattern", self.pattern))

    @property
    def period_m(self) -> float:
        return self.span_length_m * len(self.pattern)

    @property
    def amplitude(self) -> float:
        return float(getattr(self, self._amplitude_field))

    def breakpoints_m(self, lo: float, hi: float) -> FloatArray:
        """Piers in ``[lo, hi]`` (steps jump and ramps kink there)."""
        return _piers_between(self.span_length_m, lo, hi)

    def scaled(self, factor: float) -> Self:
        name = self._amplitude_field
        return dataclasses.replace(self, **{name: getattr(self, name) * factor})  # type: ignore[type-var]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class StepProfile(_RepeatingSpans):
    """Span misalignment: span ``i`` (of a repeating pattern) at ``pattern[i] * step_height_m``.

    The default pattern ``(0.5, -0.5)`` gives successive spans at ``+h/2`` and ``-h/2``
    [NMI92 §4]: a square wave of period ``2 L_s``, a jump of ``h`` at every pier, span 1
    on ``[0, L_s)``.
    """

    span_length_m: float = 25.0
    step_height_m: float = 0.01
    pattern: tuple[float, ...] = (0.5, -0.5)

    _amplitude_field: ClassVar[str] = "step_height_m"

    def __post_init__(self) -> None:
        self._validate()

    def elevation(self, x_m: npt.ArrayLike) -> FloatArray:
        x = np.asarray(x_m, dtype=float)
        span = np.floor(x / self.span_length_m).astype(int) % len(self.pattern)
        return np.asarray(self.pattern, dtype=float)[span] * self.step_height_m

    def gradient(self, x_m: npt.ArrayLike) -> FloatArray:
        """``dz/dx`` away from the jumps (0)."""
        return np.zeros(np.shape(x_m))

    def fourier(self, k: npt.ArrayLike) -> ComplexArray:
        levels = [p * self.step_height_m for p in self.pattern]
        return _piecewise_constant_fourier(levels, self.span_length_m, np.asarray(k))

    def jumps(self) -> tuple[FloatArray, FloatArray]:
        levels = np.asarray(self.pattern) * self.step_height_m
        sizes = levels - np.roll(levels, 1)  # jump at the start of each span
        where = np.arange(len(levels)) * self.span_length_m
        keep = sizes != 0.0
        return where[keep], sizes[keep]

    def polynomial_pieces(self) -> PiecewisePolynomial:
        """One constant piece per span."""
        levels = np.asarray(self.pattern, dtype=float) * self.step_height_m
        breaks = self.span_length_m * np.arange(len(levels) + 1, dtype=float)
        return PiecewisePolynomial(breaks, levels[:, None])


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class RampProfile(_RepeatingSpans):
    """Pier misalignment: pier ``i`` (of a repeating pattern) at ``pattern[i] * slope * L_s``,
    straight spans between.

    The default ``(0.5, -0.5)`` gives piers alternately high and low, a triangle wave of
    period ``2 L_s`` with slope ``+-slope`` on successive spans [NMI92 §4].
    """

    span_length_m: float = 25.0
    slope: float = 1e-3
    pattern: tuple[float, ...] = (0.5, -0.5)

    _amplitude_field: ClassVar[str] = "slope"

    def __post_init__(self) -> None:
        self._validate()

    def _piers(self) -> FloatArray:
        return np.asarray(self.pattern, dtype=float) * self.slope * self.span_length_m

    def elevation(self, x_m: npt.ArrayLike) -> FloatArray:
        x = np.asarray(x_m, dtype=float)
        piers = self._piers()
        n = len(piers)
        u = x / self.span_length_m
        i = np.floor(u).astype(int)
        frac = u - i
        a = piers[i % n]
        b = piers[(i + 1) % n]
        return np.asarray(a + (b - a) * frac, dtype=float)

    def gradient(self, x_m: npt.ArrayLike) -> FloatArray:
        piers = self._piers()
        n = len(piers)
        i = np.floor(np.asarray(x_m, dtype=float) / self.span_length_m).astype(int)
        return np.asarray((piers[(i + 1) % n] - piers[i % n]) / self.span_length_m, dtype=float)

    def fourier(self, k: npt.ArrayLike) -> ComplexArray:
        kk = np.asarray(k)
        piers = self._piers()
        slopes = (np.roll(piers, -1) - piers) / self.span_length_m
        d = _piecewise_constant_fourier(list(slopes), self.span_length_m, kk)  # of z'
        out = np.zeros(np.shape(kk), dtype=complex)
        nz = kk != 0
        out[nz] = d[nz] / (1j * 2.0 * np.pi * kk[nz] / self.period_m)
        out[~nz] = 0.5 * (piers + np.roll(piers, -1)).mean()  # mean of straight spans
        return out

    def polynomial_pieces(self) -> PiecewisePolynomial:
        """One straight piece per span, from pier to pier."""
        piers = self._piers()
        slopes = (np.roll(piers, -1) - piers) / self.span_length_m
        breaks = self.span_length_m * np.arange(len(piers) + 1, dtype=float)
        return PiecewisePolynomial(breaks, np.stack([piers, slopes], axis=1))

    def jumps(self) -> tuple[FloatArray, FloatArray]:
        return np.zeros(0), np.zeros(0)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class CamberProfile:
    """Thermal or creep camber: the same arch of height ``camber_m`` on every span.

    ``shape="parabolic"``: ``z = 4 h xi (1 - xi)``; ``shape="sine"``: ``z = h sin(pi xi)``;
    ``xi = (x mod L_s)/L_s`` [NMI92 §4]. Period ``L_s``.
    """

    span_length_m: float = 25.0
    camber_m: float = 0.01
    shape: Literal["parabolic", "sine"] = "parabolic"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "span_length_m", check_positive("span_length_m", self.span_length_m)
        )
        object.__setattr__(self, "camber_m", _amplitude("camber_m", self.camber_m))
        if self.shape not in ("parabolic", "sine"):
            raise GuidewayValueError("shape", self.shape, "must be 'parabolic' or 'sine'")

    @property
    def period_m(self) -> float:
        return self.span_length_m

    @property
    def amplitude(self) -> float:
        return self.camber_m

    def scaled(self, factor: float) -> CamberProfile:
        return dataclasses.replace(self, camber_m=self.camber_m * factor)

    def elevation(self, x_m: npt.ArrayLike) -> FloatArray:
        xi = np.mod(np.asarray(x_m, dtype=float), self.span_length_m) / self.span_length_m
        if self.shape == "parabolic":
            return 4.0 * self.camber_m * xi * (1.0 - xi)
        return np.asarray(self.camber_m * np.sin(np.pi * xi), dtype=float)

    def gradient(self, x_m: npt.ArrayLike) -> FloatArray:
        xi = np.mod(np.asarray(x_m, dtype=float), self.span_length_m) / self.span_length_m
        if self.shape == "parabolic":
            return 4.0 * self.camber_m * (1.0 - 2.0 * xi) / self.span_length_m
        return np.asarray(
            self.camber_m * np.pi * np.cos(np.pi * xi) / self.span_length_m, dtype=float
        )

    def fourier(self, k: npt.ArrayLike) -> ComplexArray:
        kk = np.asarray(k, dtype=float)
        h = self.camber_m
        if self.shape == "parabolic":
            # 4 xi (1 - xi) = 2/3 - sum_k 4/(pi^2 k^2) cos(2 pi k xi)
            with np.errstate(divide="ignore"):
                out = np.where(kk == 0, 2.0 * h / 3.0, -2.0 * h / (np.pi**2 * kk**2))
        else:
            # sin(pi xi) on [0, 1): c_k = 2 / (pi (1 - 4 k^2))
            out = 2.0 * h / (np.pi * (1.0 - 4.0 * kk**2))
        return np.asarray(out, dtype=complex)

    def breakpoints_m(self, lo: float, hi: float) -> FloatArray:
        """Piers in ``[lo, hi]`` (the arches meet at a kink there)."""
        return _piers_between(self.span_length_m, lo, hi)

    def polynomial_pieces(self) -> PiecewisePolynomial | None:
        """The parabolic arch ``(4h/L) x - (4h/L^2) x^2`` on one span; None for the sine."""
        if self.shape != "parabolic":
            return None
        length, h = self.span_length_m, self.camber_m
        return PiecewisePolynomial(
            np.array([0.0, length]), np.array([[0.0, 4.0 * h / length, -4.0 * h / length**2]])
        )

    def jumps(self) -> tuple[FloatArray, FloatArray]:
        return np.zeros(0), np.zeros(0)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class HarmonicProfile:
    """A sinusoidal guideway ``z = a cos(2 pi x / wavelength + phase)`` [NMI92 Table 1.1]."""

    wavelength_m: float
    amplitude_m: float = 0.01
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "wavelength_m", check_positive("wavelength_m", self.wavelength_m))
        object.__setattr__(self, "amplitude_m", _amplitude("amplitude_m", self.amplitude_m))
        object.__setattr__(self, "phase_rad", check_finite("phase_rad", self.phase_rad))

    @property
    def period_m(self) -> float:
        return self.wavelength_m

    @property
    def amplitude(self) -> float:
        return self.amplitude_m

    def scaled(self, factor: float) -> HarmonicProfile:
        return dataclasses.replace(self, amplitude_m=self.amplitude_m * factor)

    def elevation(self, x_m: npt.ArrayLike) -> FloatArray:
        x = np.asarray(x_m, dtype=float)
        return np.asarray(
            self.amplitude_m * np.cos(2 * np.pi * x / self.wavelength_m + self.phase_rad),
            dtype=float,
        )

    def gradient(self, x_m: npt.ArrayLike) -> FloatArray:
        x = np.asarray(x_m, dtype=float)
        w = 2 * np.pi / self.wavelength_m
        return np.asarray(-self.amplitude_m * w * np.sin(w * x + self.phase_rad), dtype=float)

    def fourier(self, k: npt.ArrayLike) -> ComplexArray:
        kk = np.asarray(k)
        half = 0.5 * self.amplitude_m
        out = np.zeros(np.shape(kk), dtype=complex)
        out[kk == 1] = half * np.exp(1j * self.phase_rad)
        out[kk == -1] = half * np.exp(-1j * self.phase_rad)
        return out

    def jumps(self) -> tuple[FloatArray, FloatArray]:
        return np.zeros(0), np.zeros(0)


def _common_period(periods: Sequence[float]) -> float:
    base = periods[0]
    ratios = [Fraction(p / base).limit_denominator(1000) for p in periods]
    for p, r in zip(periods, ratios, strict=True):
        if not math.isclose(float(r) * base, p, rel_tol=1e-9):
            raise GuidewayValueError(
                "profiles", periods, "periods must be commensurate (ratios of small integers)"
            )
    lcm_num = math.lcm(*(r.numerator for r in ratios))
    gcd_den = math.gcd(*(r.denominator for r in ratios))
    return base * lcm_num / gcd_den


@dataclasses.dataclass(frozen=True, slots=True)
class CompositeProfile:
    """The sum of span-periodic profiles (exact superposition)."""

    parts: tuple[PeriodicProfile, ...]

    def __post_init__(self) -> None:
        if not self.parts:
            raise GuidewayValueError("profiles", (), "needs at least one profile")
        for i, p in enumerate(self.parts):
            if not isinstance(p, PeriodicProfile):
                raise GuidewayValueError(f"profiles[{i}]", p, "must be a span-periodic profile")

    @property
    def period_m(self) -> float:
        return _common_period([p.period_m for p in self.parts])

    def scaled(self, factor: float) -> CompositeProfile:
        return CompositeProfile(tuple(p.scaled(factor) for p in self.parts))

    def elevation(self, x_m: npt.ArrayLike) -> FloatArray:
        return np.asarray(sum(p.elevation(x_m) for p in self.parts), dtype=float)

    def gradient(self, x_m: npt.ArrayLike) -> FloatArray:
        return np.asarray(sum(p.gradient(x_m) for p in self.parts), dtype=float)

    def fourier(self, k: npt.ArrayLike) -> ComplexArray:
        kk = np.asarray(k)
        period = self.period_m
        out = np.zeros(np.shape(kk), dtype=complex)
        for p in self.parts:
            ratio = round(period / p.period_m)
            hit = kk % ratio == 0
            out[hit] += p.fourier(kk[hit] // ratio)
        return out

    def breakpoints_m(self, lo: float, hi: float) -> FloatArray:
        """Every part's breakpoints in ``[lo, hi]``."""
        parts = [p.breakpoints_m(lo, hi) for p in self.parts if hasattr(p, "breakpoints_m")]
        return np.unique(np.concatenate([np.zeros(0), *parts]))

    def jumps(self) -> tuple[FloatArray, FloatArray]:
        period = self.period_m
        xs, sizes = [], []
        for p in self.parts:
            x, s = p.jumps()
            reps = round(period / p.period_m)
            for r in range(reps):
                xs.append(x + r * p.period_m)
                sizes.append(s)
        if not xs:
            return np.zeros(0), np.zeros(0)
        return np.concatenate(xs), np.concatenate(sizes)

    def polynomial_pieces(self) -> PiecewisePolynomial | None:
        """The sum of the parts' pieces over the common period (None if a part has none)."""
        parts = [polynomial_pieces(p) for p in self.parts]
        if any(p is None for p in parts):
            return None
        period = self.period_m
        tiled = [p.tiled(period) for p in parts if p is not None]
        breaks = np.unique(np.concatenate([t.breaks_m for t in tiled]))
        keep = np.append(np.diff(breaks) > 1e-10 * period, True)  # merge coincident breaks
        breaks = breaks[keep]
        breaks[-1] = period
        degree = max(t.degree for t in tiled)
        coeffs = np.zeros((breaks.size - 1, degree + 1))
        for t in tiled:
            coeffs[:, : t.degree + 1] += t.taylor(breaks[:-1])
        return PiecewisePolynomial(breaks, coeffs)


def superpose(*profiles: PeriodicProfile) -> CompositeProfile:
    """The sum of span-periodic profiles."""
    return CompositeProfile(tuple(profiles))
