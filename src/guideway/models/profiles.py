"""Guideway inputs: stationary random roughness [NMI92 §2.3, App. A3].

Span-periodic perturbations are in :mod:`guideway.models.span_profiles`, measured profiles
in :mod:`guideway.models.measured`; :meth:`RandomRoughness.sample` draws a realisation as a
measured profile for time-domain and coupled runs.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from guideway.errors import check_in_range, check_positive
from guideway.models.measured import MeasuredProfile
from guideway.models.synthesis import sample_profile

__all__ = ["GuidewayProfile", "RandomRoughness"]


@runtime_checkable
class GuidewayProfile(Protocol):
    """What a time-domain or coupled run needs of a guideway profile: the elevation
    ``z(x)`` [m, up] and its slope ``dz/dx`` away from jumps, at train-axis positions
    ``x`` [m] (span-periodic, measured and sampled random profiles all provide both)."""

    def elevation(self, x_m: npt.NDArray[np.float64], /) -> npt.NDArray[np.floating[Any]]: ...

    def gradient(self, x_m: npt.NDArray[np.float64], /) -> npt.NDArray[np.floating[Any]]: ...


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class RandomRoughness:
    """Spatial roughness PSD ``S(Omega) = A / Omega^n`` (one-sided, ``Omega`` in cycles/m).

    Parameters
    ----------
    roughness_coefficient
        ``A`` [m^(3-n)... m for n = 2]; 6.1e-8 m is the study's welded steel rail,
        2.4e-7 m a smooth highway [NMI92 §2.3].
    exponent
        ``n`` [-], 2 in the study (then the guideway *velocity* is white noise).

    Notes
    -----
    At speed ``v`` the temporal one-sided PSD in m^2/Hz is
    ``S_g(f) = A v^(n-1) / f^n`` (``f = v Omega``), i.e. ``A v / f^2`` for ``n = 2``.
    """

    roughness_coefficient: float
    exponent: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "roughness_coefficient",
            check_positive("roughness_coefficient", self.roughness_coefficient),
        )
        object.__setattr__(self, "exponent", check_in_range("exponent", self.exponent, 0.0, 6.0))

    def spatial_psd(self, wavenumber_cycles_per_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``S(Omega)`` [m^2/(cycle/m)]."""
        omega = np.asarray(wavenumber_cycles_per_m, dtype=float)
        return self.roughness_coefficient / omega**self.exponent

    def temporal_psd(
        self, frequency_hz: npt.ArrayLike, speed_m_per_s: float
    ) -> npt.NDArray[np.float64]:
        """``S_g(f) = A |v|^(n-1) / f^n`` [m^2/Hz] seen at speed ``v``."""
        f = np.asarray(frequency_hz, dtype=float)
        v = abs(speed_m_per_s)
        return self.roughness_coefficient * v ** (self.exponent - 1.0) / f**self.exponent

    def sample(
        self,
        length_m: float,
        *,
        spacing_m: float = 0.05,
        wavelength_band_m: tuple[float, float] = (0.5, 200.0),
        seed: int | None = None,
        start_m: float = 0.0,
    ) -> MeasuredProfile:
        """A random realisation of the roughness as a sampled profile.

        Spectral synthesis with one inverse FFT
        (:func:`guideway.models.synthesis.sample_profile`):
        ``sum_k sqrt(2 S(Omega_k) dOmega) cos(2 pi Omega_k x + phi_k)`` over the harmonics
        ``Omega_k = k dOmega`` of the record (``dOmega = 1/(N spacing_m)``) in the band
        ``1/wavelength_band_m`` with independent uniform phases: its mean square over the
        run equals ``int S(Omega) dOmega`` over the band (the discrete sum), and it is
        Gaussian in the limit of many components. ``seed`` makes it reproducible.
        """
        profile = sample_profile(
            self,
            length_m,
            spacing_m=spacing_m,
            wavelength_band_m=wavelength_band_m,
            seed=seed,
            start_m=start_m,
        )
        return MeasuredProfile(
            profile.distance_m,
            profile.elevation_m,
            name=f"random A={self.roughness_coefficient:g}",
        )

    @property
    def name(self) -> str:
        """``"A/Omega^n, A=..."`` (the spectrum protocol's label)."""
        return f"A/Omega^{self.exponent:g}, A={self.roughness_coefficient:g} m"

    @property
    def validity_wavelength_m(self) -> None:
        """No validity band: the power law is a model, not a fit to a measured band."""
        return None

    def velocity_psd_level(self, speed_m_per_s: float) -> float:
        """For ``n = 2``: the white PSD of the guideway velocity, ``4 pi^2 A v`` [m^2/s^2/Hz]."""
        return float(4.0 * np.pi**2 * self.roughness_coefficient * abs(speed_m_per_s))
