"""Comfort metrics: exact series integrals, time-domain metrics, agreement of both."""

from __future__ import annotations

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.metrics.comfort import (
    comfort_frequency_domain,
    comfort_time_domain,
    en12299_label,
    en12299_mean_comfort,
    iso2631_comfort_label,
    sperling_label,
    sperling_wz,
    time_history_metrics,
    weighted_mean_square,
)
from guideway.metrics.weighting import frequency_weighting
from guideway.models.measured import MeasuredProfile
from guideway.models.parameter_sets import NMI92_GEOMETRIES, NMI92_ROUGHNESS
from guideway.models.spectra import get_spectrum
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.solvers.random import RandomResponseSolver
from guideway.solvers.time_domain import TimeDomainSolver

V = 125.0
DESIGN = SuspensionDesign(
    model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25
)


def test_exact_series_integral_equals_adaptive_quadrature():
    car = NMI92_GEOMETRIES[1].car(DESIGN)  # one suspension: the exact scheme applies
    r = RandomResponseSolver().solve(car, speed_m_per_s=V, roughness=NMI92_ROUGHNESS)
    for name in ("Wk", "Wb", "Wd", "Wf"):
        exact, _, used = weighted_mean_square(r, name)
        quad, _, used_q = weighted_mean_square(r, name, method="adaptive")
        assert (used, used_q) == ("exact", "adaptive")
        np.testing.assert_allclose(exact, quad, rtol=1e-7)


def test_weighted_rms_by_a_plain_grid_integral():
    car = NMI92_GEOMETRIES[2].car(DESIGN)
    r = RandomResponseSolver(band_hz=(0.5, 80.0)).solve(
        car, speed_m_per_s=V, roughness=NMI92_ROUGHNESS
    )
    ms, _, _ = weighted_mean_square(r, "Wk")
    f = np.geomspace(0.5, 80.0, 200_001)
    psd = r.psd_at(f)["acceleration"].values  # (nf, point)
    grid = np.trapezoid(psd * frequency_weighting("Wk", f)[:, None] ** 2, f, axis=0)
    np.testing.assert_allclose(ms[0, 0], grid, rtol=1e-5)


def test_any_spectrum_in_the_frequency_domain():
    car = NMI92_GEOMETRIES[2].car(DESIGN)
    r = RandomResponseSolver(band_hz=(2.0, 40.0)).solve(
        car, speed_m_per_s=V, roughness=get_spectrum("german_low")
    )
    ds = comfort_frequency_domain(r)
    assert np.all(ds.iso2631_wk_rms.values > 0)
    with pytest.warns(UserWarning, match="valid for wavelengths 1-80 m"):
        RandomResponseSolver(band_hz=(0.5, 40.0)).solve(
            car, speed_m_per_s=V, roughness=get_spectrum("german_low")
        )


def test_comfort_labels():
    assert iso2631_comfort_label(0.2) == "not uncomfortable"
    assert iso2631_comfort_label(0.55) == "a little uncomfortable / fairly uncomfortable"
    assert iso2631_comfort_label(3.0) == "extremely uncomfortable"
    assert en12299_label(1.5) == "comfortable"
    assert en12299_label(4.5) == "uncomfortable"
    assert sperling_label(2.4) == "more pronounced but not unpleasant"
    with pytest.raises(GuidewayValueError, match="a_w"):
        iso2631_comfort_label(float("nan"))


def test_sperling_single_sinusoid_is_sperlings_formula():
    # one sinusoid of amplitude 50 cm/s^2 at 4 Hz (band RMS 0.5/sqrt 2 m/s^2): (A B)^0.3
    f = 4.0
    b = 0.588 * np.sqrt(
        (1.911 * f**2 + (0.25 * f**2) ** 2)
        / ((1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2)
    )
    assert sperling_wz([0.5 / np.sqrt(2)], [f]) == pytest.approx((50.0 * b) ** 0.3)


def test_time_history_metrics_of_a_sinusoid():
    fs, f0, amp = 1000.0, 4.0, 1.0
    t = np.arange(0, 60.0, 1 / fs)
    x = amp * np.sin(2 * np.pi * f0 * t)
    m = time_history_metrics(x, t, "Wk", start_s=10.0)
    w = frequency_weighting("Wk", f0)
    assert m["rms"] == pytest.approx(w * amp / np.sqrt(2), rel=0.01)
    assert m["crest_factor"] == pytest.approx(np.sqrt(2), rel=0.01)
    assert m["mtvv"] == pytest.approx(m["rms"], rel=0.01)
    # VDV of a sinusoid: (int a^4)^1/4 = a_pk (3 T / 8)^1/4
    assert m["vdv"] == pytest.approx(w * amp * (3 * 50.0 / 8) ** 0.25, rel=0.01)
    with pytest.raises(GuidewayValueError, match="uniformly"):
        time_history_metrics(x[:100], np.r_[t[:99], 5.0], "Wk")


def test_en12299_standard_method_and_vertical_variant():
    fs = 500.0
    t = np.arange(0, 60.0, 1 / fs)
    rng = np.random.default_rng(0)
    z = rng.normal(size=t.size)
    x = 0.5 * rng.normal(size=t.size)
    vert = en12299_mean_comfort(z, t, start_s=5.0)
    full = en12299_mean_comfort(z, t, x=x, y=x, start_s=5.0)
    assert vert["variant"].startswith("simplified vertical-only")
    assert full["variant"].startswith("standard")
    assert full["n_mv"] > vert["n_mv"]
    assert vert["cc_z"].size == vert["cc_time"].size
    with pytest.raises(GuidewayValueError, match="x/y"):
        en12299_mean_comfort(z, t, x=x)


def _periodic_profile(duration_s: float, seed: int) -> MeasuredProfile:
    """The sampled study roughness, tiled 3 times (period = the record, v * duration)."""
    dx = 0.125
    base = NMI92_ROUGHNESS.sample(
        V * duration_s - dx, spacing_m=dx, wavelength_band_m=(V / 80, V / 0.1), seed=seed
    )
    period = base.distance_m.size * dx
    z = base.elevation_m
    return MeasuredProfile(np.arange(3 * z.size) * dx - period, np.tile(z, 3))


def test_time_and_frequency_domain_agree_on_a_long_stationary_run():
    """Two-suspension Model II car at 125 m/s on the study's roughness (0.1-80 Hz).

    The profile is one 12.5 km sampled record repeated, the run 20 s of warm-up plus one
    whole record (100 s): the steady response is then periodic and its mean square over
    the record is the frequency integral sampled every v/P = 0.01 Hz, so the weighted RMS
    must agree closely; N_MV (95th percentile of twenty 5-s RMS values) carries its own
    sampling scatter and is compared within 15 %.
    """
    car = NMI92_GEOMETRIES[2].car(DESIGN)
    duration, warm = 100.0, 20.0
    r = RandomResponseSolver(band_hz=(0.1, 80.0)).solve(
        car, speed_m_per_s=V, roughness=NMI92_ROUGHNESS
    )
    fd = comfort_frequency_domain(r)
    run = TimeDomainSolver(time_step_s=1e-3).solve(
        car,
        profile=_periodic_profile(duration, 1),
        speed_m_per_s=V,
        duration_s=duration + warm,
        start_m=-warm * V,
    )
    td = comfort_time_domain(run.history["acceleration"], start_s=warm)
    np.testing.assert_allclose(td.iso2631_wk_rms, fd.iso2631_wk_rms, rtol=0.02)
    np.testing.assert_allclose(td.en12299_wb_rms, fd.en12299_wb_rms, rtol=0.02)
    np.testing.assert_allclose(td.sperling_wz, fd.sperling_wz, rtol=0.02)
    np.testing.assert_allclose(td.en12299_nmv_vertical, fd.en12299_nmv_vertical, rtol=0.15)
    assert td.iso2631_wk_rms.attrs["units"] == "m/s^2"
    assert list(td.iso2631_label.values) == list(fd.iso2631_label.values)
