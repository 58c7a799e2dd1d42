"""Span-periodic and measured profiles: exact Fourier series, superposition, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from guideway.errors import GuidewayValueError
from guideway.models.measured import MeasuredProfile
from guideway.models.span_profiles import (
    CamberProfile,
    HarmonicProfile,
    RampProfile,
    StepProfile,
    superpose,
)

PROFILES = [
    StepProfile(),
    StepProfile(pattern=(0.3, -0.1, 0.7)),
    RampProfile(),
    RampProfile(pattern=(0.0, 1.0, 0.5)),
    CamberProfile(),
    CamberProfile(shape="sine"),
    HarmonicProfile(wavelength_m=12.5),
    superpose(StepProfile(), CamberProfile(camber_m=0.02)),
]


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: type(p).__name__)
def test_fourier_coefficients_equal_the_fourier_integral(profile):
    """c_k = (1/P) int_0^P z(x) exp(-j 2 pi k x / P) dx, by adaptive quadrature with the
    span ends as break points."""
    period = profile.period_m
    points = np.arange(0.0, period + 1e-9, 12.5)
    for k in (0, 1, 2, 3, 7, 40):
        re = quad(lambda x, k=k: profile.elevation(x) * np.cos(2 * np.pi * k * x / period), 0, period,
                  points=points, limit=400, epsabs=1e-14)[0]  # fmt: skip
        im = quad(lambda x, k=k: -profile.elevation(x) * np.sin(2 * np.pi * k * x / period), 0, period,
                  points=points, limit=400, epsabs=1e-14)[0]  # fmt: skip
        c = profile.fourier(np.array([k]))[0]
        assert c == pytest.approx((re + 1j * im) / period, abs=1e-12)
    k = np.arange(-50, 51)
    np.testing.assert_allclose(profile.fourier(k), np.conj(profile.fourier(-k)), atol=1e-15)


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: type(p).__name__)
def test_gradient_is_the_derivative(profile):
    x = np.linspace(0.3, 3 * profile.period_m, 997)
    h = 1e-6
    numeric = (profile.elevation(x + h) - profile.elevation(x - h)) / (2 * h)
    jumps_x, _ = profile.jumps()
    pts = (
        np.concatenate([jumps_x + k * profile.period_m for k in range(4)])
        if jumps_x.size
        else np.zeros(0)
    )
    far = (
        np.all(np.abs(x[:, None] - pts[None, :]) > 1e-3, axis=1)
        if pts.size
        else np.ones(x.size, bool)
    )
    kinks = np.arange(0, 4 * profile.period_m + 1, 12.5)
    far &= np.all(np.abs(x[:, None] - kinks[None, :]) > 1e-3, axis=1)
    np.testing.assert_allclose(profile.gradient(x)[far], numeric[far], atol=1e-6)


def test_study_profiles_have_the_published_shapes():
    step, ramp, camber = StepProfile(), RampProfile(), CamberProfile()
    assert step.period_m == 50.0
    np.testing.assert_allclose(step.elevation([1.0, 26.0]), [0.005, -0.005])
    jx, js = step.jumps()
    np.testing.assert_allclose(jx, [0.0, 25.0])
    np.testing.assert_allclose(js, [0.01, -0.01])
    np.testing.assert_allclose(ramp.elevation([0.0, 12.5, 25.0]), [0.0125, 0.0, -0.0125])
    np.testing.assert_allclose(np.abs(ramp.gradient([3.0, 30.0])), 1e-3)
    np.testing.assert_allclose(camber.elevation([0.0, 12.5, 25.0]), [0.0, 0.01, 0.0], atol=1e-15)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: StepProfile(span_length_m=-25.0), "span_length_m"),
        (lambda: RampProfile(span_length_m=0.0), "span_length_m"),
        (lambda: CamberProfile(camber_m=0.0), "camber_m"),
        (lambda: CamberProfile(shape="hump"), "shape"),  # type: ignore[arg-type]
        (lambda: RampProfile(slope=float("nan")), "slope"),
        (lambda: StepProfile(pattern=()), "pattern"),
        (
            lambda: (
                superpose(StepProfile(), CamberProfile(span_length_m=25.0 * np.sqrt(2))).period_m
            ),
            "profiles",
        ),
    ],
)
def test_bad_profiles(build, field):
    with pytest.raises(GuidewayValueError, match=field):
        build()


def test_measured_profile_from_csv(tmp_path):
    p = tmp_path / "track.csv"
    p.write_text("distance_m,elevation_m\n0,0\n1,0.001\n2,0.0\n3,-0.002\n", encoding="utf-8")
    prof = MeasuredProfile.from_csv(p)
    np.testing.assert_allclose(prof.elevation([0.5, 2.5]), [0.0005, -0.001])
    np.testing.assert_allclose(prof.gradient([0.5, 2.5]), [0.001, -0.002])
    with pytest.raises(GuidewayValueError, match="leaves the measured profile"):
        prof.elevation([3.5])


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("0,0\n2,0.001\n1,0\n3,0\n", "unsorted"),
        ("0,0\n1,0.001\n1,0\n3,0\n", "duplicate"),
        ("0,0\n1,nan\n2,0\n3,0\n", "NaN"),
        ("0,0\n1,0\n", "too few points"),
        ("0,0\n1,abc\n2,0\n", "two numbers"),
    ],
)
def test_bad_measured_profiles(tmp_path, text, needle):
    p = tmp_path / "bad.csv"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(GuidewayValueError, match=needle):
        MeasuredProfile.from_csv(p)


def test_random_roughness_sample_has_the_band_mean_square():
    from scipy.integrate import quad

    from guideway.models.profiles import RandomRoughness

    rough = RandomRoughness(roughness_coefficient=6.1e-8)
    band = (2.0, 50.0)
    profile = rough.sample(2000.0, spacing_m=0.2, wavelength_band_m=band, seed=11)
    expected = quad(rough.spatial_psd, 1 / band[1], 1 / band[0])[0]
    got = float(np.mean(profile.elevation_m**2))
    assert got == pytest.approx(expected, rel=0.1)  # random phases: within sampling error
    again = rough.sample(2000.0, spacing_m=0.2, wavelength_band_m=band, seed=11)
    np.testing.assert_array_equal(again.elevation_m, profile.elevation_m)
    with pytest.raises(GuidewayValueError, match="wavelength_band_m"):
        rough.sample(100.0, spacing_m=1.0, wavelength_band_m=(1.0, 10.0))
