"""Property-based invariants (hypothesis) of the models and the random-response solver."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import guideway as gw
from guideway.models.equations import assemble
from guideway.models.topologies import lookup, registered
from guideway.solvers.random import RandomResponseSolver, system_poles


@st.composite
def designs(draw: st.DrawFn) -> gw.SuspensionDesign:
    """Any registered topology, each design parameter drawn from its typical range (the
    strategy follows the registry: a newly registered model is drawn too)."""
    topology = lookup(draw(st.sampled_from(registered())))
    values = {p.name: draw(st.floats(*p.typical_range())) for p in topology.design_parameters}
    return gw.SuspensionDesign.from_parameters(topology.name, values)


@st.composite
def cars(draw: st.DrawFn) -> gw.Car:
    design = draw(designs())
    n = draw(st.integers(2, 5))
    half = draw(st.floats(3.0, 12.0))
    offset = draw(st.floats(-2.0, 2.0))
    positions = list(np.linspace(half, -half, n) + offset)
    return gw.Car.with_equal_shares(
        design=design, sprung_mass=draw(st.floats(1e4, 6e4)), positions_m=positions,
        pitch_inertia=draw(st.floats(10.0, 80.0)) * 3e4,
    )  # fmt: skip


SOLVER = RandomResponseSolver()


@settings(max_examples=25, deadline=None)
@given(design=designs(), scale=st.floats(0.01, 100.0))
def test_rms_scales_with_the_square_root_of_the_roughness_coefficient(design, scale):
    car = gw.Car.heave_model(design=design, sprung_mass=3e4)
    base = SOLVER.solve(
        car, speed_m_per_s=125.0, roughness=gw.RandomRoughness(roughness_coefficient=6.1e-8)
    )
    scaled = SOLVER.solve(
        car, speed_m_per_s=125.0, roughness=gw.RandomRoughness(roughness_coefficient=6.1e-8 * scale)
    )
    for name in ("acceleration", "gap", "stroke"):
        np.testing.assert_allclose(scaled.rms[name], base.rms[name] * np.sqrt(scale), rtol=1e-9)


@settings(max_examples=15, deadline=None)
@given(car=cars())
def test_reversing_travel_is_driving_the_mirrored_car(car):
    rough = gw.NMI92_ROUGHNESS
    backward = SOLVER.solve(car, speed_m_per_s=-125.0, roughness=rough).rms
    mirrored = SOLVER.solve(car.mirrored(), speed_m_per_s=125.0, roughness=rough).rms
    # the mirrored car lists its suspensions in reverse order (s1 is the +x-most)
    np.testing.assert_allclose(
        backward.acceleration.values[1:], mirrored.acceleration.values[1:][::-1], rtol=1e-7
    )
    np.testing.assert_allclose(
        backward.acceleration.values[0], mirrored.acceleration.values[0], rtol=1e-7
    )
    np.testing.assert_allclose(backward.gap.values, mirrored.gap.values[::-1], rtol=1e-7)


@settings(max_examples=10, deadline=None)
@given(design=designs())
def test_reversing_travel_swaps_front_and_rear_of_a_symmetric_car(design):
    car = gw.Car.with_equal_shares(
        design=design, sprung_mass=3e4, positions_m=[10, -10], pitch_inertia=36 * 3e4
    )
    fwd = SOLVER.solve(car, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS).rms
    bwd = SOLVER.solve(car, speed_m_per_s=-125.0, roughness=gw.NMI92_ROUGHNESS).rms
    np.testing.assert_allclose(
        bwd.acceleration.values[[1, 2]], fwd.acceleration.values[[2, 1]], rtol=1e-7
    )
    np.testing.assert_allclose(bwd.gap.values, fwd.gap.values[::-1], rtol=1e-7)


@settings(max_examples=40, deadline=None)
@given(car=cars())
def test_energy_dissipation_is_never_negative(car):
    model = assemble(car)
    c = model.damping[0]
    np.testing.assert_allclose(c, c.T, atol=1e-9 * np.abs(c).max())
    assert np.linalg.eigvalsh(c).min() >= -1e-9 * np.abs(c).max()
    k = model.stiffness[0]
    assert np.linalg.eigvalsh(k).min() > 0  # every motion is restrained
    assert np.all(system_poles(model).real < 0)
    # power into a free vibration is -q'^T C q' <= 0 for random velocities
    rng = np.random.default_rng(0)
    v = rng.normal(size=(100, c.shape[0]))
    assert np.all(np.einsum("ki,ij,kj->k", v, c, v) >= -1e-9 * np.abs(c).max())


@settings(max_examples=60, deadline=None)
@given(design=designs(), mass=st.floats(100.0, 1e6))
def test_design_physical_round_trip(design, mass):
    back = design.to_physical(mass).to_design(mass)
    assert back.model == design.model
    assert back.parameters().keys() == design.parameters().keys()
    for name, value in design.parameters().items():
        assert back.parameters()[name] == pytest.approx(value, rel=1e-12, abs=1e-15)
    share = design.to_physical(mass).share(4)
    assert share.to_design(mass / 4).f_s_hz == pytest.approx(design.f_s_hz, rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(design=designs())
def test_batch_equals_one_by_one(design):
    cars = [gw.Car.heave_model(design=d, sprung_mass=3e4) for d in (design, design)]
    batch = SOLVER.solve(cars, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS).rms
    single = SOLVER.solve(cars[0], speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS).rms
    np.testing.assert_allclose(batch.acceleration.isel(design=1), single.acceleration, rtol=1e-12)
