"""Closed-form checks of the model and the integrators.

* One-suspension transfer functions equal the printed [NMI92 A.1.1-A.1.12] (docs/models.md §2,
  with the appendix's ``w_u = sqrt(K_u/m_u)`` and the ``s^1`` term of DEN restored): to
  1e-10 relative, i.e. rounding.
* RMS over 0.1-80 Hz equals ``scipy.integrate.quad`` to 1e-6 relative (the accuracy the
  study needs; both schemes are in fact good to ~1e-10).
* A two-suspension car at infinite speed (and at long wavelengths) is the one-dimensional
  model; a symmetric car's modes are [PH 11-17]; the [PH Table 1] car with ``r^2 = 2`` has
  its heave mode at 0.75 Hz at ``eta = 0``; c.g. offsets follow [PH 21].
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import guideway as gw
from guideway.models.equations import assemble
from guideway.models.parameter_sets import NMI92_GEOMETRIES, NMI92_ROUGHNESS
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.solvers.frequency import frequency_response_array
from guideway.solvers.random import RandomResponseSolver

F = np.geomspace(0.05, 200.0, 301)


def _h1(design: SuspensionDesign) -> dict[str, np.ndarray]:
    car = gw.Car.heave_model(design=design, sprung_mass=30_000.0)
    model = assemble(car)
    h = frequency_response_array(model, F, 125.0)[0]
    return {
        o.quantity: h[:, i] for i, o in enumerate(model.outputs) if o.location in ("center", "s1")
    }


def _printed_model_i(d: SuspensionDesign, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ws, zs, za = 2 * np.pi * d.f_s_hz, d.zeta_s, d.zeta_a
    den = s**2 + 2 * (zs + za) * ws * s + ws**2
    return (-(s**2) - 2 * za * ws * s) / den, s**2 * (2 * zs * ws * s + ws**2) / den


def _printed_models_ii_iv(d: SuspensionDesign, s: np.ndarray) -> tuple[np.ndarray, ...]:
    assert d.mass_ratio is not None
    assert d.f_u_hz is not None
    r = (1 - d.mass_ratio) / d.mass_ratio
    ws = 2 * np.pi * d.f_s_hz
    wu = 2 * np.pi * d.f_u_hz * math.sqrt(1 + r)  # sqrt(K_u/m_u) from omega_u^2 = K_u/(m_u+m_s)
    zs, zu, za = d.zeta_s, d.zeta_u, d.zeta_a
    num1 = (
        -(s**4) - ((1 + r) * 2 * zs * ws + 2 * za * wu) * s**3
        - (4 * zs * ws * za * wu + (1 + r) * ws**2) * s**2 - 2 * za * wu * ws**2 * s
    )  # fmt: skip
    num2 = (
        4 * zs * ws * zu * wu * s**4 + (2 * zs * ws * wu**2 + 2 * zu * wu * ws**2) * s**3
        + ws**2 * wu**2 * s**2
    )  # fmt: skip
    num3 = (
        2 * zu * wu * s**5 + (wu**2 + 4 * zs * ws * zu * wu) * s**4
        + (2 * zu * wu * ws**2 + 2 * zs * ws * wu**2) * s**3 + ws**2 * wu**2 * s**2
    )  # fmt: skip
    den = (
        s**4 + ((1 + r) * 2 * zs * ws + 2 * za * wu + 2 * zu * wu) * s**3
        + ((1 + r) * ws**2 + 4 * zs * ws * za * wu + 4 * zs * ws * zu * wu + wu**2) * s**2
        + (2 * za * wu * ws**2 + 2 * zu * wu * ws**2 + 2 * zs * ws * wu**2) * s + ws**2 * wu**2
    )  # fmt: skip
    return num1 / den, num2 / den, num3 / den


@pytest.mark.parametrize(
    ("zeta_s", "zeta_a", "f_s"), [(0.0, 0.125, 0.5), (0.25, 0.0, 1.0), (0.3, 0.7, 1.5)]
)
def test_model_i_transfer_functions_equal_nmi92_a1(zeta_s, zeta_a, f_s):
    d = SuspensionDesign(model=SuspensionModel.I, f_s_hz=f_s, zeta_s=zeta_s, zeta_a=zeta_a)
    h = _h1(d)
    gap, acc = _printed_model_i(d, 2j * np.pi * F)
    np.testing.assert_allclose(h["gap"], gap, rtol=1e-10)
    np.testing.assert_allclose(h["acceleration"], acc, rtol=1e-10)


@pytest.mark.parametrize(
    "design",
    [
        SuspensionDesign(model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25),
        SuspensionDesign(model=SuspensionModel.III, f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25, zeta_u=0.5, mass_ratio=0.1),
        SuspensionDesign(
            model=SuspensionModel.IV, f_s_hz=0.75, f_u_hz=2.5, zeta_s=0.25, zeta_u=0.25,
            zeta_a=0.75, mass_ratio=0.25,
        ),
    ],
)  # fmt: skip
def test_models_ii_iv_transfer_functions_equal_nmi92_a1(design):
    h = _h1(design)
    gap, acc, module = _printed_models_ii_iv(design, 2j * np.pi * F)
    np.testing.assert_allclose(h["gap"], gap, rtol=1e-10)
    np.testing.assert_allclose(h["acceleration"], acc, rtol=1e-10)
    np.testing.assert_allclose(h["module_acceleration"], module, rtol=1e-10)


def _quad_rms(psd, poles_hz) -> float:
    pts = [p for p in poles_hz if 0.1 < p < 80]
    val, _ = quad(psd, 0.1, 80.0, points=pts or None, limit=1000, epsrel=1e-11, epsabs=0.0)
    return math.sqrt(val)


@pytest.mark.parametrize("method", ["exact", "adaptive"])
@pytest.mark.parametrize(
    "design",
    [
        SuspensionDesign(model=SuspensionModel.I, f_s_hz=1.0, zeta_a=0.125),
        SuspensionDesign(model=SuspensionModel.II, f_s_hz=1.0, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25),
        SuspensionDesign(
            model=SuspensionModel.IV, f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25, zeta_u=0.25,
            zeta_a=0.25, mass_ratio=0.25,
        ),
    ],
)  # fmt: skip
def test_rms_integrators_equal_adaptive_quadrature(design, method):
    car = gw.Car.heave_model(design=design, sprung_mass=40_000.0)
    res = RandomResponseSolver(method=method).solve(
        car, speed_m_per_s=125.0, roughness=NMI92_ROUGHNESS
    )
    assert res.method == (method,)
    modes = gw.modal_analysis(car)
    poles_hz = list(modes.damped_frequency_hz.values)
    for quantity, dim in (("acceleration", "point"), ("gap", "suspension")):

        def psd(f: float, quantity: str = quantity, dim: str = dim) -> float:
            return float(res.psd_at([f])[quantity].isel({dim: 0})[0])

        expected = _quad_rms(psd, poles_hz)
        assert float(res.rms[quantity].isel({dim: 0})) == pytest.approx(expected, rel=1e-6)


def test_adaptive_integrator_on_a_delayed_two_suspension_car(two_suspension_model_ii):
    res = RandomResponseSolver().solve(
        two_suspension_model_ii, speed_m_per_s=125.0, roughness=NMI92_ROUGHNESS
    )
    assert res.method == ("adaptive",)
    poles_hz = list(gw.modal_analysis(two_suspension_model_ii).damped_frequency_hz.values)
    for k, loc in enumerate(("center", "s1", "s2")):

        def psd(f: float, k: int = k) -> float:
            return float(res.psd_at([f])["acceleration"].isel(point=k)[0])

        assert float(res.rms.acceleration.isel(point=k)) == pytest.approx(
            _quad_rms(psd, poles_hz), rel=1e-6
        ), loc


def test_two_suspension_car_at_long_wavelengths_is_the_one_dimensional_model():
    design = SuspensionDesign(
        model=SuspensionModel.IV, f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25, zeta_u=0.25,
        zeta_a=0.25, mass_ratio=0.25,
    )  # fmt: skip
    car2 = NMI92_GEOMETRIES[2].car(design)
    car1 = NMI92_GEOMETRIES[1].car(design)
    # infinite wavelength (no delay between suspensions): identical to rounding
    h2 = frequency_response_array(assemble(car2), F, 1e12)[0]
    h1 = frequency_response_array(assemble(car1), F, 1e12)[0]
    m2, m1 = assemble(car2), assemble(car1)
    i2 = next(
        i
        for i, o in enumerate(m2.outputs)
        if o.quantity == "acceleration" and o.location == "center"
    )
    i1 = next(i for i, o in enumerate(m1.outputs) if o.quantity == "acceleration")
    np.testing.assert_allclose(h2[:, i2], h1[:, i1], rtol=1e-9)
    # long wavelengths at the study's speed: wavelength >= 50 car lengths
    low = F[F <= 125.0 / (50 * 20.0)]
    h2 = frequency_response_array(m2, low, 125.0)[0]
    h1 = frequency_response_array(m1, low, 125.0)[0]
    np.testing.assert_allclose(np.abs(h2[:, i2]), np.abs(h1[:, i1]), rtol=5e-3)
    gap2 = [i for i, o in enumerate(m2.outputs) if o.quantity == "gap"]
    gap1 = next(i for i, o in enumerate(m1.outputs) if o.quantity == "gap")
    for i in gap2:
        np.testing.assert_allclose(np.abs(h2[:, i]), np.abs(h1[:, gap1]), rtol=5e-2)


@pytest.mark.parametrize("n", [2, 4, 6])
@pytest.mark.parametrize("r2", [0.5, 1.0, 2.0])
def test_symmetric_car_modes_equal_ph_11_17(n, r2):
    ph = gw.PH_TABLE_1
    car = ph.car(r2=r2, n_suspensions=n)
    modes = gw.modal_analysis(car)
    k_b = (2 * np.pi * ph.heave_frequency_hz) ** 2 * ph.body_mass_kg
    b_b = 2 * ph.heave_damping_ratio * math.sqrt(k_b * ph.body_mass_kg)
    inertia = r2 * ph.body_mass_kg * ph.length_m**2 / 12
    g2n = ph.gamma2_over_n(n)
    omega_h = math.sqrt(k_b / ph.body_mass_kg)
    xi_h = b_b / (2 * math.sqrt(k_b * ph.body_mass_kg))
    omega_p = math.sqrt(g2n * k_b / inertia)
    xi_p = (b_b * g2n) / (2 * math.sqrt(g2n * k_b * inertia))
    heave = int(np.argmax(modes.heave_participation.values))
    pitch = 1 - heave
    assert float(modes.natural_frequency_hz[heave]) == pytest.approx(
        omega_h / (2 * np.pi), rel=1e-10
    )
    assert float(modes.damping_ratio[heave]) == pytest.approx(xi_h, rel=1e-10)
    assert float(modes.natural_frequency_hz[pitch]) == pytest.approx(
        omega_p / (2 * np.pi), rel=1e-10
    )
    assert float(modes.damping_ratio[pitch]) == pytest.approx(xi_p, rel=1e-10)
    ratio = (1 / math.sqrt(r2)) * math.sqrt(12 * g2n / ph.length_m**2)
    assert omega_p / omega_h == pytest.approx(ratio, rel=1e-12)
    assert xi_p / xi_h == pytest.approx(ratio, rel=1e-12)


def test_ph_table_1_car_with_r2_2_has_heave_at_0_75_hz():
    modes = gw.modal_analysis(gw.PH_TABLE_1.car(r2=2.0, eta=0.0))
    heave = int(np.argmax(modes.heave_participation.values))
    assert float(modes.natural_frequency_hz[heave]) == pytest.approx(0.75, rel=1e-12)
    assert float(modes.heave_participation[heave]) > 0.999
    assert gw.PH_TABLE_1.coincident_r2(4) == pytest.approx(
        0.9375
    )  # 0.985^2-ish, [PH] "0.985 under the root"


@pytest.mark.parametrize("eta", [-0.2, 0.1, 0.2])
def test_cg_offset_characteristic_polynomial_ph_21(eta):
    ph = gw.PH_TABLE_1
    r2 = 2.0
    car = ph.car(r2=r2, eta=eta)
    m = ph.body_mass_kg
    k_b = (2 * np.pi * ph.heave_frequency_hz) ** 2 * m
    b_b = 2 * ph.heave_damping_ratio * math.sqrt(k_b * m)
    inertia = r2 * m * ph.length_m**2 / 12
    # gamma^2/N is the mean square distance of the suspensions from the c.g.
    g2n = ph.gamma2_over_n() + (eta * ph.length_m) ** 2
    e2 = g2n - (eta * ph.length_m) ** 2
    coeffs = [
        m * inertia,
        b_b * (inertia + m * g2n),
        k_b * m * g2n + k_b * inertia + b_b**2 * e2,
        2 * b_b * k_b * e2,
        k_b**2 * e2,
    ]
    roots = np.roots(coeffs)
    roots = roots[roots.imag > 0]
    modes = gw.modal_analysis(car)
    np.testing.assert_allclose(
        np.sort(np.abs(roots)) / (2 * np.pi), np.sort(modes.natural_frequency_hz.values), rtol=1e-9
    )
    mirrored = gw.modal_analysis(ph.car(r2=r2, eta=-eta))  # depends on eta^2 only
    np.testing.assert_allclose(
        mirrored.natural_frequency_hz, modes.natural_frequency_hz, rtol=1e-10
    )
    centred = gw.modal_analysis(ph.car(r2=r2, eta=0.0)).natural_frequency_hz.values
    spread = np.ptp(modes.natural_frequency_hz.values)
    assert spread > np.ptp(centred)  # frequencies spread apart as |eta| grows
