"""The compiled band integrals of small systems equal the eigen-decomposition path, flag the
designs they cannot handle, and the CarBatch route equals the Car route."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import guideway as gw
from guideway.errors import GuidewayValueError
from guideway.models.equations import assemble
from guideway.models.linear_system import velocity_state_space
from guideway.solvers.quadrature import rational_band_integral
from guideway.solvers.small_kernels import small_band_integrals

BAND = (np.array([2 * np.pi * 0.1, 2 * np.pi * 1.0]), np.array([2 * np.pi * 80.0, 2 * np.pi * 4.0]))


def _eig_integrals(a, b, c, d):
    poles, vecs = np.linalg.eig(a)
    vinv_b = np.linalg.solve(vecs, b[..., None])[..., 0]
    residues = (c @ vecs) * vinv_b[:, None, :]
    return rational_band_integral(poles, residues, d.astype(complex), *BAND), poles


def _survey(n, rng):
    models = [gw.SuspensionModel.I, gw.SuspensionModel.II, gw.SuspensionModel.III,
              gw.SuspensionModel.IV]  # fmt: skip
    cars = {m: [] for m in models}
    for _ in range(n):
        model = models[rng.integers(4)]
        module = model is not gw.SuspensionModel.I
        design = gw.SuspensionDesign(
            model=model,
            f_s_hz=rng.uniform(0.2, 3.0),
            zeta_s=rng.uniform(0.01, 1.5),
            f_u_hz=rng.uniform(0.5, 15.0) if module else None,
            zeta_u=rng.uniform(0.0, 1.5) if model in models[2:] else 0.0,
            zeta_a=rng.uniform(0.0, 1.5) if model in (models[0], models[3]) else 0.0,
            mass_ratio=rng.uniform(0.02, 0.6) if module else None,
        )
        cars[model].append(gw.Car.heave_model(design=design, sprung_mass=rng.uniform(1e3, 1e5)))
    return [c for c in cars.values() if c]


def test_kernel_equals_the_eigen_path_over_a_wide_survey():
    """2,000 designs of Models I-IV well beyond the study's range: the compiled integrals
    equal those from the eigen-decomposition to 1e-8 relative (observed: about 1e-10), on two
    bands, and the poles are the eigenvalues."""
    rng = np.random.default_rng(11)
    for cars in _survey(2000, rng):
        model = assemble(cars)
        system = velocity_state_space(model)
        a, b, c, d = system.a, system.b[..., 0], system.c, system.d[..., 0]
        got, poles, ok = small_band_integrals(a, b, c, d, *BAND)
        assert ok.mean() > 0.99
        want, ref_poles = _eig_integrals(a[ok], b[ok], c[ok], d[ok])
        significant = np.abs(want) > 1e-12 * np.abs(want).max(axis=2, keepdims=True)
        np.testing.assert_allclose(got[ok][significant], want[significant], rtol=1e-8)
        np.testing.assert_allclose(np.sort_complex(poles[ok]), np.sort_complex(ref_poles),
                                   rtol=1e-10)  # fmt: skip


def test_repeated_or_degenerate_systems_are_flagged():
    # double pole (critically damped 2-state system) and a zero matrix (all poles at 0)
    a = np.array([[[0.0, 1.0], [-1.0, -2.0]], [[0.0, 0.0], [0.0, 0.0]]])
    b = np.ones((2, 2))
    c = np.ones((2, 1, 2))
    d = np.zeros((2, 1))
    _, _, ok = small_band_integrals(a, b, c, d, *BAND)
    assert not ok.any()
    with pytest.raises(ValueError, match="state size 3"):
        small_band_integrals(np.zeros((1, 3, 3)), np.ones((1, 3)), np.ones((1, 1, 3)),
                             np.zeros((1, 1)), *BAND)  # fmt: skip


def test_known_second_order_band_integral():
    """H(s) = 1/(s^2 + 2 zeta w s + w^2) over w > 0: int_0^inf |H|^2 dw = pi/(4 zeta w^3);
    a band [1e-6, 1e6] w0 approaches it to 1e-6."""
    w0, zeta = 3.0, 0.2
    a = np.array([[[0.0, 1.0], [-(w0**2), -2 * zeta * w0]]])
    got, _, ok = small_band_integrals(a, np.array([[0.0, 1.0]]), np.array([[[1.0, 0.0]]]),
                                      np.zeros((1, 1)), np.array([1e-6 * w0]),
                                      np.array([1e6 * w0]))  # fmt: skip
    assert ok.all()
    np.testing.assert_allclose(got[0, 0, 0], np.pi / (4 * zeta * w0**3), rtol=1e-6)


def _template(model="IV", **kw):
    design = gw.SuspensionDesign(model=model, f_s_hz=1.0, f_u_hz=5.0, mass_ratio=0.2, **kw)
    return gw.Car.with_equal_shares(design=design, sprung_mass=3e4, positions_m=[6.0, -6.0],
                                    pitch_inertia=3e4 * 6.0**2)  # fmt: skip


def test_car_batch_equals_cars_built_one_by_one():
    rng = np.random.default_rng(5)
    n = 12
    values = {
        "f_s_hz": rng.uniform(0.5, 1.5, n),
        "f_u_hz": rng.uniform(2.0, 8.0, n),
        "zeta_s": rng.uniform(0.05, 0.8, n),
        "zeta_u": rng.uniform(0.05, 0.8, n),
        "zeta_a": rng.uniform(0.05, 0.8, n),
        "mass_ratio": rng.uniform(0.1, 0.3, n),
        "sprung_mass": rng.uniform(2e4, 5e4, n),
    }
    template = _template()
    batch = gw.CarBatch.from_designs(template, **values)
    cars = [
        gw.Car.with_equal_shares(
            design=gw.SuspensionDesign(
                model="IV", **{k: float(v[i]) for k, v in values.items() if k != "sprung_mass"}
            ),
            sprung_mass=float(values["sprung_mass"][i]),
            positions_m=[6.0, -6.0],
            pitch_inertia=template.pitch_inertia,
        )
        for i in range(n)
    ]
    assert batch.car(3) == cars[3]
    m_batch, m_cars = assemble(batch), assemble(cars)
    for name in ("mass", "damping", "stiffness", "input_stiffness", "input_damping", "y_q"):
        np.testing.assert_array_equal(getattr(m_batch, name), getattr(m_cars, name))
    solver = gw.RandomResponseSolver()
    kw = dict(speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS)
    full = solver.solve(cars, **kw)
    one = full.rms
    chunked = solver.solve_batch(batch, chunk_size=7, **kw)
    assert tuple(chunked.method.values) == full.method  # adaptive: suspensions apart
    for name in one.data_vars:
        np.testing.assert_allclose(chunked[name].values, one[name].values, rtol=1e-12)


def test_solve_batch_of_heave_cars_equals_solve():
    rng = np.random.default_rng(6)
    template = gw.Car.heave_model(
        design=gw.SuspensionDesign(model="II", f_s_hz=1.0, f_u_hz=5.0, mass_ratio=0.2),
        sprung_mass=4e4,
    )
    batch = gw.CarBatch.from_designs(
        template, f_s_hz=rng.uniform(0.5, 1.5, 300), zeta_s=rng.uniform(0.05, 0.8, 300),
        f_u_hz=4.0, mass_ratio=0.2,
    )  # fmt: skip
    kw = dict(speed_m_per_s=100.0, roughness=gw.NMI92_ROUGHNESS)
    solver = gw.RandomResponseSolver()
    whole = solver.solve(batch, **kw).rms
    chunked = solver.solve_batch(batch, chunk_size=64, **kw)
    for name in whole.data_vars:
        np.testing.assert_allclose(chunked[name].values, whole[name].values, rtol=1e-14)
    one = solver.solve(batch.car(17), **kw).rms
    np.testing.assert_allclose(chunked.gap.isel(design=17).values, one.gap.values, rtol=1e-12)


def test_car_batch_errors_name_the_field_and_design():
    template = _template()
    with pytest.raises(GuidewayValueError, match=r"zeta_s\[2\] = 11\.0"):
        gw.CarBatch.from_designs(template, f_s_hz=1.0, f_u_hz=5.0, mass_ratio=0.2,
                                 zeta_s=[0.1, 0.2, 11.0])  # fmt: skip
    with pytest.raises(GuidewayValueError, match=r"f_s_hz\[1\] = -1\.0"):
        gw.CarBatch.from_designs(template, f_s_hz=[1.0, -1.0], f_u_hz=5.0, mass_ratio=0.2)
    with pytest.raises(GuidewayValueError, match="mass_ratio"):
        gw.CarBatch.from_designs(template, f_s_hz=1.0, f_u_hz=5.0, mass_ratio=[0.2, 1.0])
    with pytest.raises(GuidewayValueError, match="one length"):
        gw.CarBatch.from_designs(template, f_s_hz=[1.0, 1.1], f_u_hz=[5.0, 5, 5], mass_ratio=0.2)
    with pytest.raises(GuidewayValueError, match="f_s_hz\\[0\\] = nan"):
        gw.CarBatch.from_designs(template, f_s_hz=[np.nan], f_u_hz=5.0, mass_ratio=0.2)
    with pytest.raises(GuidewayValueError, match=r"zeta_a.*Model II"):
        gw.CarBatch.from_designs(_template("II"), f_s_hz=1.0, f_u_hz=5.0, mass_ratio=0.2,
                                 zeta_a=0.3)  # fmt: skip
    good = gw.CarBatch.from_designs(template, f_s_hz=[1.0, 1.2], f_u_hz=5.0, mass_ratio=0.2)
    with pytest.raises(GuidewayValueError, match="shape"):
        gw.CarBatch(template=template, sprung_mass=good.sprung_mass,
                    elements={k: v[:, :1] for k, v in good.elements.items()},
                    pitch_inertia=good.pitch_inertia)  # fmt: skip
    with pytest.raises(GuidewayValueError, match="chunk_size"):
        next(good.chunks(0))
    with pytest.raises(GuidewayValueError, match="designs"):
        gw.RandomResponseSolver().solve_batch(
            [template], speed_m_per_s=100.0, roughness=gw.NMI92_ROUGHNESS
        )


def test_compiled_velocity_realisation_equals_the_state_space_one():
    """The compiled realisation of lumped-mass cars equals velocity_state_space (the same
    formulas) to rounding, for Models I-IV; cars with a coupled mass matrix are declined."""
    from guideway.solvers.small_kernels import lumped_velocity_realisation

    rng = np.random.default_rng(4)
    for cars in _survey(400, rng):
        model = assemble(cars, points_m=(0.0,))
        system = velocity_state_space(model)
        got = lumped_velocity_realisation(model)
        assert got is not None
        want = (system.a, system.b[..., 0], system.c, system.d[..., 0])
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w, rtol=1e-13, atol=1e-13 * np.abs(w).max())
    coupled = next(m for m in map(assemble, _survey(20, rng)) if m.n_dof == 2)
    coupled = dataclasses.replace(coupled, mass=coupled.mass + 0.1 * np.flip(coupled.mass, -1))
    assert lumped_velocity_realisation(coupled) is None
