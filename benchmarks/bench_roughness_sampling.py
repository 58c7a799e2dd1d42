"""Benchmark: one random roughness realisation, 12.5 km at 0.125 m, FFT vs sum of cosines.

Times ``RandomRoughness.sample`` (spectral synthesis with one inverse FFT) against the
previous implementation (kept below as the reference: a sum of cosines evaluated in chunks,
``O(samples x components)``), on the study's roughness ``A = 6.1e-8 m`` over wavelengths
0.25-1000 m (12,500 cosine components at ``dOmega = 1/12.5 km``), both in this run, and
checks that both reach the same mean square (the band integral of the PSD) to 1e-3.

The reference costs ``O(samples x components)``, linear in the samples: by default it is
timed on the first 1/50 of the samples (all components) and its time scaled by 50, and its
mean square checked only when whole (``--full`` times it whole, about 30-40 s idle).

Run: ``python benchmarks/bench_roughness_sampling.py [--full]``
"""

from __future__ import annotations

import gc
import time

import numpy as np

from guideway.models.profiles import RandomRoughness

LENGTH_M = 12_500.0
SPACING_M = 0.125
BAND_M = (0.25, 1000.0)


def sum_of_cosines(rough: RandomRoughness, seed: int, fraction: int = 1) -> np.ndarray:
    """The pre-FFT ``RandomRoughness.sample`` (reference implementation)."""
    d_omega = 1.0 / LENGTH_M
    lam_lo, lam_hi = BAND_M
    k = np.arange(max(1, int(np.ceil(1.0 / (lam_hi * d_omega)))), int(1.0 / (lam_lo * d_omega)) + 1)
    omega = k * d_omega
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2 * np.pi, omega.size)
    amp = np.sqrt(2.0 * rough.spatial_psd(omega) * d_omega)
    x = np.arange(0.0, LENGTH_M + 0.5 * SPACING_M, SPACING_M)
    x = x[: x.size // fraction]
    z = np.zeros_like(x)
    for chunk in range(0, omega.size, 512):
        sl = slice(chunk, chunk + 512)
        z += np.cos(2 * np.pi * np.outer(x, omega[sl]) + phase[sl]) @ amp[sl]
    return z


def best_of(fun, repeat: int) -> float:
    gc.disable()
    try:
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fun()
            times.append(time.perf_counter() - t0)
        return min(times)
    finally:
        gc.enable()


def main() -> None:
    import sys

    fraction = 1 if "--full" in sys.argv else 50
    rough = RandomRoughness(roughness_coefficient=6.1e-8)
    rough.sample(100.0, spacing_m=SPACING_M, wavelength_band_m=(0.25, 50.0), seed=0)  # warm up
    t_fft = best_of(
        lambda: rough.sample(LENGTH_M, spacing_m=SPACING_M, wavelength_band_m=BAND_M, seed=1), 5
    )
    t_ref = fraction * best_of(lambda: sum_of_cosines(rough, 1, fraction), 1)
    fft = rough.sample(LENGTH_M, spacing_m=SPACING_M, wavelength_band_m=BAND_M, seed=1)
    fft_ms = float(np.mean(fft.elevation_m**2))
    ref = sum_of_cosines(rough, 1, fraction)
    ref_ms = float(np.mean(ref**2))
    exact = rough.roughness_coefficient * (BAND_M[1] - BAND_M[0])  # int A/Omega^2 dOmega
    print(f"samples: {int(LENGTH_M / SPACING_M) + 1}, band {BAND_M[0]}-{BAND_M[1]} m")
    print(f"FFT synthesis:   {t_fft:8.3f} s   mean square {fft_ms:.6e} m^2")
    if fraction == 1:
        print(f"sum of cosines:  {t_ref:8.3f} s   mean square {ref_ms:.6e} m^2")
    else:  # a part of the record holds no whole periods of the long wavelengths
        print(f"sum of cosines:  {t_ref:8.3f} s   (timed on 1/{fraction} of the samples, "
              f"x{fraction}; mean square of that part {ref_ms:.6e} m^2, not comparable: "
              f"--full checks the whole record)")  # fmt: skip
    print(f"band integral:              mean square {exact:.6e} m^2")
    print(f"speed-up: {t_ref / t_fft:.0f}x (goal: FFT <= 0.5 s)")
    # both are exact to the rectangle rule over the whole record (a part of the reference
    # record does not hold whole periods of the long wavelengths: checked with --full only)
    assert abs(fft_ms / exact - 1) < 1e-3
    assert fraction > 1 or abs(ref_ms / exact - 1) < 1e-3
    assert t_fft <= 0.5, "FFT sampling slower than the 0.5 s goal"


if __name__ == "__main__":
    main()
