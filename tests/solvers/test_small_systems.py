"""Closed-form poles and residues of one-dimensional vehicles equal the eigen-decomposition,
and designs they cannot handle fall back to it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import guideway as gw
from guideway.errors import SolverError
from guideway.models.equations import assemble
from guideway.models.linear_system import velocity_state_space
from guideway.solvers.random import band_mean_square
from guideway.solvers.small_systems import (
    characteristic_polynomial,
    poles_and_residues,
    polynomial_roots,
)
from tests.properties.test_invariants import designs


def _eig_reference(a, b, c):
    poles, vecs = np.linalg.eig(a)
    vinv_b = np.linalg.solve(vecs, b[..., None])[..., 0]
    return poles, (c @ vecs) * vinv_b[:, None, :]


def _sorted(poles, residues):
    order = np.lexsort((poles.real, np.round(poles.imag, 6)))
    return poles[order], residues[:, order]


def _state_space(cars):
    model = assemble(cars)
    ss = velocity_state_space(model, np.arange(len(cars)))
    return model, (ss.a, ss.b[..., 0], ss.c, ss.d[..., 0])


@settings(max_examples=60, deadline=None)
@given(design=designs(), mass=st.floats(1e3, 1e5))
def test_closed_form_equals_the_eigen_decomposition(design, mass):
    _, (a, b, c, _) = _state_space([gw.Car.heave_model(design=design, sprung_mass=mass)])
    poles, residues, ok = poles_and_residues(a, b, c)
    ref_poles, ref_residues = _eig_reference(a, b, c)
    assert a.shape[1] == (2 if design.model is gw.SuspensionModel.I else 4)
    if not ok[0]:  # allowed only for (nearly) repeated poles
        gaps = np.abs(ref_poles[0][:, None] - ref_poles[0][None, :]) + np.eye(a.shape[1]) * 1e300
        assert gaps.min() < 1e-5 * np.abs(ref_poles[0]).max()
        return
    p, r = _sorted(poles[0], residues[0])
    rp, rr = _sorted(ref_poles[0], ref_residues[0])
    np.testing.assert_allclose(p, rp, rtol=1e-10)
    np.testing.assert_allclose(r, rr, rtol=1e-8, atol=1e-10 * np.abs(rr).max())


def test_characteristic_polynomial_is_det_of_si_minus_a():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 4, 4))
    coeffs, terms = characteristic_polynomial(a)
    for s in (0.3 + 1.1j, -2.0, 5j):
        det = np.linalg.det(s * np.eye(4) - a)
        np.testing.assert_allclose(np.polyval(coeffs.T, s), det, rtol=1e-12)
        adj = sum(s ** (3 - k) * m for k, m in enumerate(terms))
        np.testing.assert_allclose(adj @ (s * np.eye(4) - a), det[:, None, None] * np.eye(4),
                                   atol=1e-9 * np.abs(det).max())  # fmt: skip


def test_roots_of_known_polynomials():
    roots = np.array([[-1.0 + 2.0j, -1.0 - 2.0j, -0.1 + 30.0j, -0.1 - 30.0j],
                      [-3.0, -1.0, -0.5 + 1j, -0.5 - 1j]])  # fmt: skip
    coeffs = np.array([np.real(np.poly(r)) for r in roots])
    z, ok = polynomial_roots(coeffs)
    assert ok.all()
    for got, want in zip(z, roots, strict=True):
        by_imag = lambda r: r[np.lexsort((r.real, r.imag))]  # noqa: E731
        np.testing.assert_allclose(by_imag(got), by_imag(want), rtol=1e-12)
    z2, ok2 = polynomial_roots(np.array([[1.0, 3.0, 2.0], [1.0, 0.2, 100.0]]))
    assert ok2.all()
    np.testing.assert_allclose(np.sort_complex(z2[0]), [-2.0, -1.0], rtol=1e-14)
    np.testing.assert_allclose(np.abs(z2[1]), [10.0, 10.0], rtol=1e-14)
    with pytest.raises(ValueError, match="degree 3"):
        polynomial_roots(np.ones((1, 4)))


def test_repeated_poles_are_left_to_the_eigen_solver():
    # critically damped Model I (zeta_s + zeta_a = 1): a double pole at -omega_s
    design = gw.SuspensionDesign(model=gw.SuspensionModel.I, f_s_hz=1.0, zeta_s=0.5, zeta_a=0.5)
    cars = [gw.Car.heave_model(design=design, sprung_mass=1e4)]
    model, (a, b, c, _) = _state_space(cars)
    _, _, ok = poles_and_residues(a, b, c)
    assert not ok[0]
    # the solver still answers, through the eigen-decomposition or adaptive quadrature
    kw = dict(speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS, bands_hz=[[0.1, 80.0]])
    auto, _ = band_mean_square(model, **kw)
    adaptive, _ = band_mean_square(model, method="adaptive", **kw)
    np.testing.assert_allclose(auto, adaptive, rtol=1e-7)


def test_batch_mixing_handled_and_fallback_designs_matches_one_by_one():
    def model_i(zs, za):
        return gw.SuspensionDesign(model=gw.SuspensionModel.I, f_s_hz=1.0, zeta_s=zs, zeta_a=za)

    designs_ = [model_i(0.5, 0.5), model_i(0.2, 0.1), model_i(0.05, 0.3), model_i(1.0, 0.0)]
    cars = [gw.Car.heave_model(design=d, sprung_mass=2e4) for d in designs_]
    batch = gw.RandomResponseSolver().solve(cars, speed_m_per_s=100.0, roughness=gw.NMI92_ROUGHNESS)
    for i, car in enumerate(cars):
        one = gw.RandomResponseSolver(method="adaptive").solve(
            car, speed_m_per_s=100.0, roughness=gw.NMI92_ROUGHNESS
        )
        for name in ("acceleration", "gap"):
            np.testing.assert_allclose(
                batch.rms[name].isel(design=i).values, one.rms[name].values, rtol=1e-7
            )


def test_undamped_design_is_still_refused():
    design = gw.SuspensionDesign(
        model=gw.SuspensionModel.II, f_s_hz=1.0, f_u_hz=2.0, zeta_s=0.0, mass_ratio=0.25
    )
    with pytest.raises(SolverError, match="undamped or unstable"):
        gw.RandomResponseSolver().solve(
            gw.Car.heave_model(design=design, sprung_mass=1e4),
            speed_m_per_s=125.0,
            roughness=gw.NMI92_ROUGHNESS,
        )


def test_band_integrals_agree_with_the_eigen_path_over_a_wide_survey():
    """2,000 designs well beyond the study's range (damping up to 1.5, f_u up to 15 Hz, mass
    ratios 0.02-0.6): the band mean squares from the closed-form poles and residues equal
    those from the eigen-decomposition to 1e-8 relative (observed: below 1e-9)."""
    from guideway.solvers.quadrature import rational_band_integral

    rng = np.random.default_rng(7)
    models = [gw.SuspensionModel.II, gw.SuspensionModel.III, gw.SuspensionModel.IV]
    cars = []
    for _ in range(2000):
        model = models[rng.integers(3)]
        design = gw.SuspensionDesign(
            model=model,
            f_s_hz=rng.uniform(0.2, 3.0),
            zeta_s=rng.uniform(0.01, 1.5),
            f_u_hz=rng.uniform(0.5, 15.0),
            zeta_u=0.0 if model is gw.SuspensionModel.II else rng.uniform(0.0, 1.5),
            zeta_a=rng.uniform(0.0, 1.5) if model is gw.SuspensionModel.IV else 0.0,
            mass_ratio=rng.uniform(0.02, 0.6),
        )
        cars.append(gw.Car.heave_model(design=design, sprung_mass=rng.uniform(1e3, 1e5)))
    _, (a, b, c, d) = _state_space(cars)
    poles, residues, ok = poles_and_residues(a, b, c)
    assert ok.mean() > 0.99
    ref_poles, ref_residues = _eig_reference(a, b, c)
    band = (np.array([2 * np.pi * 0.1]), np.array([2 * np.pi * 80.0]))
    got = rational_band_integral(poles[ok], residues[ok], d[ok].astype(complex), *band)
    want = rational_band_integral(ref_poles[ok], ref_residues[ok], d[ok].astype(complex), *band)
    significant = np.abs(want) > 1e-12 * np.abs(want).max(axis=2, keepdims=True)
    np.testing.assert_allclose(got[significant], want[significant], rtol=1e-8)
