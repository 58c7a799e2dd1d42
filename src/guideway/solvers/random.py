"""Response to stationary random roughness: PSDs, band RMS, one-third-octave RMS.

Mean square of output ``y`` over a band (docs/models.md §4.1)::

    sigma_y^2 = int_{f1}^{f2} |H_y(j 2 pi f)|^2 S_g(f) df,   S_g(f) = A v^(n-1) / f^n

Two integration schemes (see :mod:`guideway.solvers.quadrature`):

* ``"exact"`` — for ``n = 2`` the guideway *velocity* ``w = z_g'`` is white with one-sided PSD
  ``4 pi^2 A v``; when every suspension sees the same input (one suspension, or all at one
  position, and point contacts) the response is that of the state-space model ::

      q_r' = v_q - T w,   M v_q' = -K q_r - C v_q + (C_g 1) w        (q_r = q - T z_g)

  whose transfer ``H_w(s) = C (sI - A)^-1 B + D`` is rational; its band integral is computed
  in closed form from poles and residues: ``sigma^2 = 2 pi A v int |H_w(jw)|^2 dw``.
* ``"adaptive"`` — otherwise (delayed inputs along a finite car, pads, ``n != 2``):
  vectorised adaptive Gauss-Kronrod on panels seeded at the resonances.

``method="auto"`` picks the exact scheme where it applies, for designs whose eigenvector
matrix is well conditioned, and the adaptive one for the rest. For one-dimensional cars
(state size 2 or 4) the poles and residues come in closed form
(:mod:`guideway.solvers.small_systems`) and the eigen-solver only handles the designs that
path declines (repeated poles).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from typing import Literal, cast

import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.errors import GuidewayValueError, SolverError, check_positive
from guideway.models.design_batch import CarBatch
from guideway.models.equations import LinearModel, assemble
from guideway.models.linear_system import (
    check_stable,
    vehicle_poles,
    velocity_state_space,
)
from guideway.models.profiles import RandomRoughness
from guideway.models.spectra import IrregularitySpectrum, check_wavelength_band
from guideway.models.vehicle import Car, Train
from guideway.solvers.delayed_kernels import (
    OK,
    TOO_MANY_PANELS,
    compiled_model,
    delayed_band_integrals,
)
from guideway.solvers.frequency import check_speed, frequency_response_array
from guideway.solvers.quadrature import adaptive_band_integral, rational_band_integral
from guideway.solvers.results import (
    ResultAccessors,
    ResultDataset,
    callable_dataset,
    outputs_to_dataset,
)
from guideway.solvers.small_kernels import lumped_velocity_realisation, small_band_integrals
from guideway.solvers.small_systems import SIZES as SMALL_SIZES

__all__ = ["RandomResponse", "RandomResponseSolver", "band_mean_square", "system_poles"]

#: moved to :func:`guideway.models.linear_system.vehicle_poles`; kept importable here
system_poles = vehicle_poles

Method = Literal["auto", "exact", "adaptive"]
FloatArray = npt.NDArray[np.float64]

#: eigenvector matrices worse conditioned than this are integrated adaptively
_MAX_EIGENVECTOR_CONDITION = 1e7


def exact_applies(model: LinearModel, roughness: IrregularitySpectrum) -> bool:
    """True if the input is ``A/Omega^2`` (a :class:`RandomRoughness` with ``n = 2``),
    every suspension sees the same input and pads are points."""
    x = model.input_positions_m
    invariant = np.einsum("bpn,n->bp", model.y_q, model.translation) + model.w_u.sum(axis=1)[None]
    return bool(
        isinstance(roughness, RandomRoughness)
        and roughness.exponent == 2.0
        and np.ptp(x) == 0.0
        and not np.any(model.pad_lengths_m)
        and np.all(np.abs(invariant) < 1e-12)
    )


def _first_of_equal(
    n: int, same: Callable[[int, int], bool], zero: Callable[[int], bool] | None = None
) -> tuple[list[int], list[int]]:
    """Rows ``0..n-1`` to compute: the first of each set of rows that are ``same``, rows
    that are ``zero`` skipped; and per row the index in that list of the kept row it copies
    (-1: zero)."""
    keep: list[int] = []
    source: list[int] = []
    for o in range(n):
        if zero is not None and zero(o):
            source.append(-1)
            continue
        match = next((j for j, r in enumerate(keep) if same(o, r)), None)
        source.append(len(keep) if match is None else match)
        if match is None:
            keep.append(o)
    return keep, source


def _distinct_rows(model: LinearModel) -> tuple[list[int], list[int]]:
    """Output rows of the velocity model to compute: the first of each set of rows with
    equal ``Y_q, Y_v, Y_a`` (every design) and ``W_v 1``, identically zero rows skipped; and
    per output the kept row it copies (-1: zero)."""
    w_v = model.w_v.sum(axis=1)
    first = np.concatenate([model.y_q[0], model.y_v[0], model.y_a[0], w_v[:, None]], axis=1)

    def rows(o: int) -> tuple[FloatArray, ...]:
        return model.y_q[:, o], model.y_v[:, o], model.y_a[:, o], w_v[o : o + 1]

    def same(o: int, r: int) -> bool:
        return np.array_equal(first[o], first[r]) and all(
            np.array_equal(x, y) for x, y in zip(rows(o), rows(r), strict=True)
        )

    def zero(o: int) -> bool:
        return not np.any(first[o]) and not any(np.any(x) for x in rows(o))

    return _first_of_equal(first.shape[0], same, zero)


def _exact_mean_square(
    model: LinearModel,
    sel: npt.NDArray[np.intp],
    roughness: RandomRoughness,
    speed: float,
    bands: FloatArray,
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Band mean squares (B, nb, p) by the exact scheme, each distinct output row once."""
    keep, source = _distinct_rows(model)
    reduced = dataclasses.replace(
        model,
        y_q=model.y_q[:, keep],
        y_v=model.y_v[:, keep],
        y_a=model.y_a[:, keep],
        w_u=model.w_u[keep],
        w_v=model.w_v[keep],
        outputs=tuple(model.outputs[o] for o in keep),
    )
    n = 2 * model.n_dof
    compiled = lumped_velocity_realisation(reduced) if n in SMALL_SIZES else None
    if compiled is None:
        system = velocity_state_space(reduced, sel)
        a_mat, b_vec, c_mat, d_vec = system.a, system.b[..., 0], system.c, system.d[..., 0]
    else:  # the same realisation in one compiled loop
        a_mat, b_vec, c_mat, d_vec = compiled
    batch = a_mat.shape[0]
    omega = 2.0 * np.pi * bands
    integral = np.zeros((batch, bands.shape[0], len(keep) + 1))  # the last: zero rows
    if n in SMALL_SIZES:  # one-dimensional cars: closed form in one compiled loop
        values, poles, good = small_band_integrals(
            a_mat, b_vec, c_mat, d_vec, omega[:, 0], omega[:, 1]
        )
        integral[:, :, :-1] = values
    else:
        poles = np.zeros((batch, n), dtype=complex)
        good = np.zeros(batch, dtype=bool)
    rest = np.flatnonzero(~good)
    if rest.size:
        p_e, r_e, cond = velocity_state_space(reduced, sel[rest]).modal_residues()
        good[rest] = np.isfinite(cond) & (cond < _MAX_EIGENVECTOR_CONDITION)
        poles[rest] = p_e
    check_stable(poles)
    if rest.size:
        integral[rest, :, :-1] = rational_band_integral(
            p_e, r_e[:, :, 0], d_vec[rest].astype(complex), omega[:, 0], omega[:, 1]
        )
    integral *= 2.0 * np.pi * roughness.roughness_coefficient * abs(speed)
    return integral[:, :, source], good


def _breakpoints(poles: npt.NDArray[np.complex128]) -> FloatArray:
    """Damped frequencies of the modes and their half-power neighbours [Hz]."""
    p = poles[poles.imag > 0]
    fd = p.imag / (2 * np.pi)
    sigma = -p.real / (2 * np.pi)
    pts = [fd + k * sigma for k in (-4, -2, -1, -0.5, 0, 0.5, 1, 2, 4)]
    out = np.concatenate(pts)
    return np.asarray(out[out > 0], dtype=float)


def _adaptive_mean_square(
    model: LinearModel,
    d: int,
    roughness: IrregularitySpectrum,
    speed: float,
    bands: FloatArray,
    rtol: float,
) -> FloatArray:
    poles = vehicle_poles(model, designs=[d])

    def integrand(f: FloatArray) -> FloatArray:
        h = frequency_response_array(model, f, speed, designs=slice(d, d + 1))[0]
        return np.abs(h) ** 2 * roughness.temporal_psd(f, speed)[:, None]

    return adaptive_band_integral(integrand, bands, breakpoints=_breakpoints(poles[0]), rtol=rtol)


def _distinct_output_rows(model: LinearModel) -> tuple[list[int], list[int]]:
    """Output rows to integrate: the first of each set of rows equal in every matrix of
    (2) for every design; and per output the kept row it copies."""
    full = np.concatenate(
        [
            np.concatenate([model.y_q, model.y_v, model.y_a], axis=2)
            .transpose(1, 0, 2)
            .reshape(len(model.outputs), -1),
            model.w_u,
            model.w_v,
        ],
        axis=1,
    )
    return _first_of_equal(full.shape[0], lambda o, r: np.array_equal(full[o], full[r]))


def _compiled_adaptive_mean_square(
    model: LinearModel,
    designs: npt.NDArray[np.intp],
    roughness: RandomRoughness,
    speed: float,
    bands: FloatArray,
    rtol: float,
) -> FloatArray:
    """Band mean squares (len(designs), nb, p) by the adaptive scheme of
    :func:`_adaptive_mean_square` in one compiled loop over the designs
    (:mod:`guideway.solvers.delayed_kernels`: the same panels, the same stopping rule)."""
    keep, source = _distinct_output_rows(model)
    sub = model if designs.size == model.batch_size else _select_designs(model, designs)
    arrays = compiled_model(
        sub,
        keep,
        speed,
        roughness.roughness_coefficient * abs(speed) ** (roughness.exponent - 1.0),
        roughness.exponent,
    )
    values, status = delayed_band_integrals(arrays, len(keep), bands, rtol=rtol)
    if np.any(status == TOO_MANY_PANELS):
        raise SolverError(f"adaptive quadrature did not reach rtol={rtol:g} within 200000 panels")
    if np.any(status != OK):
        raise SolverError("the integrand is not finite in the band (undamped resonance?)")
    return values[:, :, source]


def _select_designs(model: LinearModel, designs: npt.NDArray[np.intp]) -> LinearModel:
    """``model`` restricted to ``designs`` (the per-design matrices indexed)."""
    batched = ("mass", "damping", "stiffness", "absolute_damping", "input_stiffness",
               "input_damping", "input_self_stiffness", "input_self_damping",
               "y_q", "y_v", "y_a")  # fmt: skip
    return dataclasses.replace(model, **{k: getattr(model, k)[designs] for k in batched})


def band_mean_square(
    model: LinearModel,
    *,
    speed_m_per_s: float,
    roughness: IrregularitySpectrum,
    bands_hz: npt.ArrayLike,
    method: Method = "auto",
    rtol: float = 1e-10,
) -> tuple[FloatArray, npt.NDArray[np.str_]]:
    """Mean squares (B, nb, p) of every output over each band, and the method used per design."""
    speed = check_speed(speed_m_per_s)
    bands = np.atleast_2d(np.asarray(bands_hz, dtype=float))
    if bands.shape[-1] != 2 or np.any(bands[:, 0] <= 0) or np.any(bands[:, 1] <= bands[:, 0]):
        raise GuidewayValueError(
            "band_hz", bands.tolist(), "needs [low, high] pairs with 0 < low < high (Hz)"
        )
    if method not in ("auto", "exact", "adaptive"):
        raise GuidewayValueError("method", method, "must be 'auto', 'exact' or 'adaptive'")
    n_designs = model.batch_size
    result = np.empty((n_designs, bands.shape[0], len(model.outputs)))
    used = np.full(n_designs, "adaptive", dtype="<U8")
    remaining = np.arange(n_designs)
    if method in ("auto", "exact"):
        if not exact_applies(model, roughness):
            if method == "exact":
                raise GuidewayValueError(
                    "method",
                    method,
                    "the exact scheme needs roughness exponent 2, point contacts and every "
                    "suspension at one position; use 'auto' or 'adaptive'",
                )
        else:
            exact = cast(RandomRoughness, roughness)  # exact_applies checked the type
            values, good = _exact_mean_square(model, remaining, exact, speed, bands)
            if good.all():
                return values, np.full(n_designs, "exact", dtype="<U8")
            result[good] = values[good]
            used[good] = "exact"
            remaining = remaining[~good]
    if remaining.size and isinstance(roughness, RandomRoughness):
        result[remaining] = _compiled_adaptive_mean_square(
            model, remaining, roughness, speed, bands, rtol
        )
        return result, used
    for d in remaining:
        result[d] = _adaptive_mean_square(model, int(d), roughness, speed, bands, rtol)
    return result, used


@dataclasses.dataclass(frozen=True, kw_only=True)
class RandomResponse(ResultAccessors):
    """Response of a vehicle (or a batch) to random roughness at one speed (the accessors
    of :class:`~guideway.solvers.results.SolverResult`; ``peak`` and ``history`` raise).

    Attributes
    ----------
    rms
        RMS of every output over ``band_hz`` (Dataset; ``design`` dim for a batch).
    method
        Integration scheme used for each design (``"exact"`` or ``"adaptive"``).
    """

    model: LinearModel
    speed_m_per_s: float
    roughness: IrregularitySpectrum
    band_hz: tuple[float, float]
    rms: xr.Dataset
    method: tuple[str, ...]
    single: bool
    rtol: float = 1e-10

    def band_rms(
        self, bands_hz: npt.ArrayLike, *, band_coords: dict[str, object] | None = None
    ) -> xr.Dataset:
        """RMS of every output over each ``[low, high]`` band [Hz] (dim ``band``)."""
        ms, _ = band_mean_square(
            self.model,
            speed_m_per_s=self.speed_m_per_s,
            roughness=self.roughness,
            bands_hz=bands_hz,
            rtol=self.rtol,
        )
        bands = np.atleast_2d(np.asarray(bands_hz, dtype=float))
        coords: dict[str, object] = {
            "band_low_hz": ("band", bands[:, 0]),
            "band_high_hz": ("band", bands[:, 1]),
        }
        coords.update(band_coords or {})
        return outputs_to_dataset(
            np.sqrt(np.maximum(ms, 0.0)),
            self.model,
            leading_dims=("design", "band"),
            leading_coords=coords,
            squeeze_design=self.single,
            attrs={**self.rms.attrs, "quantity": "band_rms"},
        )

    @functools.cached_property
    def psd(self) -> xr.Dataset:
        """One-sided response PSDs ``|H|^2 S_g`` [unit^2/Hz] at 400 frequencies spaced
        logarithmically over ``band_hz`` (:meth:`psd_at` for others); calling it with the
        frequencies, the method form of earlier versions, is deprecated."""
        f = np.geomspace(self.band_hz[0], self.band_hz[1], 400)
        return callable_dataset(self.psd_at(f), "RandomResponse.psd", "psd_at", self.psd_at)

    @property
    def peak(self) -> xr.Dataset:
        """Not defined: a stationary Gaussian response has no bounded peak (raises)."""
        raise SolverError(
            "a random response has no peak (a stationary Gaussian response is unbounded); "
            "use rms, or run TimeDomainSolver on a sampled profile "
            "(guideway.models.spectra.sample_profile) and take its peak"
        )

    @property
    def history(self) -> xr.Dataset:
        """Not defined: the response is a spectrum, not a time history (raises)."""
        raise SolverError(
            "a random response has no time history (it is computed as a spectrum); run "
            "TimeDomainSolver on a sampled profile (guideway.models.spectra.sample_profile)"
        )

    def psd_at(self, frequency_hz: npt.ArrayLike) -> ResultDataset:
        """One-sided response PSDs ``|H|^2 S_g`` [unit^2/Hz] at the given frequencies."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        h = frequency_response_array(self.model, f, self.speed_m_per_s)
        s = np.abs(h) ** 2 * self.roughness.temporal_psd(f, self.speed_m_per_s)[None, :, None]
        return outputs_to_dataset(
            s,
            self.model,
            leading_dims=("design", "frequency"),
            leading_coords={"frequency": ("frequency", f, {"units": "Hz"})},
            units_suffix="^2/Hz",
            squeeze_design=self.single,
            attrs={**self.rms.attrs, "quantity": "psd", "psd": "one-sided, per Hz"},
        )


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class RandomResponseSolver:
    """RMS response to stationary random roughness.

    Parameters
    ----------
    band_hz
        Frequency band of the total RMS [Hz]; 0.1-80 Hz in the study.
    method
        ``"auto"`` (default), ``"exact"`` or ``"adaptive"``; see the module docstring.
    rtol
        Relative tolerance of the adaptive scheme (the exact one is exact to rounding).
    points_m
        Extra body points [m from the c.g.] for acceleration.
    model_i_pitch_quirk
        Reproduce the published Model I point accelerations (docs/models.md §3).
    """

    band_hz: tuple[float, float] = (0.1, 80.0)
    method: Method = "auto"
    rtol: float = 1e-10
    points_m: tuple[float, ...] = ()
    model_i_pitch_quirk: bool = False

    def __post_init__(self) -> None:
        lo, hi = (check_positive("band_hz", v) for v in self.band_hz)
        if hi <= lo:
            raise GuidewayValueError("band_hz", self.band_hz, "needs low < high")
        check_positive("rtol", self.rtol)

    def _mean_squares(
        self,
        vehicle: Car | Train | CarBatch | Sequence[Car | Train],
        speed: float,
        roughness: IrregularitySpectrum,
    ) -> tuple[LinearModel, FloatArray, npt.NDArray[np.str_]]:
        """Check the inputs, assemble and integrate: the model, mean squares (B, p), methods."""
        _check_roughness(roughness)
        v_abs = abs(check_speed(speed))
        check_wavelength_band(roughness, (v_abs / self.band_hz[1], v_abs / self.band_hz[0]))
        model = assemble(
            vehicle, points_m=self.points_m, model_i_pitch_quirk=self.model_i_pitch_quirk
        )
        ms, used = band_mean_square(
            model,
            speed_m_per_s=speed,
            roughness=roughness,
            bands_hz=[self.band_hz],
            method=self.method,
            rtol=self.rtol,
        )
        return model, ms[:, 0, :], used

    def solve(
        self,
        vehicle: Car | Train | CarBatch | Sequence[Car | Train],
        *,
        speed_m_per_s: float,
        roughness: IrregularitySpectrum,
    ) -> RandomResponse:
        """RMS over ``band_hz`` of every output; a batch of same-structure vehicles at once
        (a sequence, or a :class:`~guideway.models.design_batch.CarBatch`).

        ``roughness`` is a :class:`RandomRoughness` or any irregularity spectrum with
        ``temporal_psd(f, v)`` (:mod:`guideway.models.spectra`); a band reaching outside
        the spectrum's validity (wavelengths ``v/f``) warns.
        """
        single = isinstance(vehicle, Car | Train)
        model, ms, used = self._mean_squares(vehicle, speed_m_per_s, roughness)
        rms = outputs_to_dataset(
            np.sqrt(np.maximum(ms, 0.0)),
            model,
            leading_dims=("design",),
            squeeze_design=single,
            attrs=_rms_attrs(roughness, speed_m_per_s, self.band_hz),
        )
        return RandomResponse(
            model=model,
            speed_m_per_s=float(speed_m_per_s),
            roughness=roughness,
            band_hz=(float(self.band_hz[0]), float(self.band_hz[1])),
            rms=rms,
            method=tuple(str(u) for u in used),
            single=single,
            rtol=self.rtol,
        )

    def solve_batch(
        self,
        designs: CarBatch,
        *,
        speed_m_per_s: float,
        roughness: IrregularitySpectrum,
        chunk_size: int = 2_500,
    ) -> xr.Dataset:
        """RMS over ``band_hz`` of every output of a large batch, ``chunk_size`` designs at a
        time (memory stays that of one chunk; 10^6 designs take a few seconds).

        Returns the ``rms`` Dataset of :meth:`solve` (dim ``design``) with the integration
        scheme of each design as the coordinate ``method``; the assembled models are not
        kept (use :meth:`solve` on ``designs.car(i)`` for the PSD of one design).
        """
        if not isinstance(designs, CarBatch):
            raise GuidewayValueError(
                "designs", type(designs).__name__, "must be a guideway.CarBatch (use solve())"
            )
        parts, methods = [], []
        model = None
        for chunk in designs.chunks(chunk_size):
            model, ms, used = self._mean_squares(chunk, speed_m_per_s, roughness)
            parts.append(np.sqrt(np.maximum(ms, 0.0)))
            methods.append(used)
        assert model is not None
        return outputs_to_dataset(
            np.concatenate(parts),
            model,
            leading_dims=("design",),
            leading_coords={"method": ("design", np.concatenate(methods))},
            attrs=_rms_attrs(roughness, speed_m_per_s, self.band_hz),
        )


def _check_roughness(roughness: object) -> None:
    if not callable(getattr(roughness, "temporal_psd", None)):
        raise GuidewayValueError(
            "roughness",
            roughness,
            "must be a guideway.RandomRoughness or a spectrum with temporal_psd(f, v) "
            "(guideway.models.spectra.get_spectrum)",
        )


def _rms_attrs(
    roughness: IrregularitySpectrum, speed_m_per_s: float, band_hz: tuple[float, float]
) -> dict[str, object]:
    attrs: dict[str, object] = {
        "speed_m_per_s": float(speed_m_per_s),
        "roughness": str(getattr(roughness, "name", type(roughness).__name__)),
        "band_low_hz": band_hz[0],
        "band_high_hz": band_hz[1],
        "quantity": "rms",
    }
    if isinstance(roughness, RandomRoughness):
        attrs["roughness_coefficient_m"] = roughness.roughness_coefficient
        attrs["roughness_exponent"] = roughness.exponent
    return attrs
