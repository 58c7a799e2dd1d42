"""The linear-system core: poles against closed forms, the series connection against the
product of frequency responses, the stability refusal, and the three realisations of a car
against each other and against the frequency-domain solver."""

from __future__ import annotations

import numpy as np
import pytest

import guideway as gw
from guideway.errors import GuidewayValueError, SolverError
from guideway.metrics.weighting import get_weighting
from guideway.models.equations import assemble
from guideway.models.linear_system import (
    StateSpace,
    check_stable,
    held_still_matrix,
    modal_state_space,
    momentum_state_space,
    vehicle_poles,
    vehicle_state_space,
    velocity_state_space,
)
from guideway.solvers.frequency import frequency_response_array

MASS = 2.0e4


def _model_i(f_s_hz: float, zeta_s: float) -> gw.Car:
    design = gw.SuspensionDesign(model="I", f_s_hz=f_s_hz, zeta_s=zeta_s)
    return gw.Car.heave_model(design=design, sprung_mass=MASS)


def _model_iv_car() -> gw.Car:
    return gw.Car.with_equal_shares(
        design=gw.SuspensionDesign(
            model="IV", f_s_hz=1.0, zeta_s=0.3, zeta_a=0.2, f_u_hz=8.0, zeta_u=0.4,
            mass_ratio=0.2,
        ),
        sprung_mass=MASS,
        positions_m=[5.0, -5.0],
        pitch_inertia=MASS * 4.0**2,
    )  # fmt: skip


@pytest.mark.parametrize(("f_s", "zeta"), [(1.0, 0.3), (2.5, 0.05), (0.8, 0.7)])
def test_poles_of_the_sprung_mass_are_the_closed_form(f_s, zeta):
    """Model I heave: m z'' + B_s z' + K_s z = ..., poles -zeta w +- j w sqrt(1 - zeta^2)."""
    w = 2 * np.pi * f_s
    expected = -zeta * w + np.array([1j, -1j]) * w * np.sqrt(1 - zeta**2)
    model = assemble(_model_i(f_s, zeta))
    for poles in (
        vehicle_poles(model)[0],
        vehicle_state_space(model).poles()[0],
        momentum_state_space(model).poles()[0],
        velocity_state_space(model).poles()[0],
    ):
        np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(expected), rtol=1e-12)


def test_poles_of_a_two_degree_of_freedom_oscillator():
    """x'' + 2 zeta w x' + w^2 x for two uncoupled modes, realised by hand."""
    w, z = np.array([3.0, 40.0]), np.array([0.1, 0.5])
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.diag(w**2), -np.diag(2 * z * w)]])
    ss = StateSpace.from_arrays(a, np.zeros((4, 1)), np.zeros((1, 4)))
    expected = np.concatenate([-z * w + 1j * w * np.sqrt(1 - z**2)] * 1)
    expected = np.concatenate([expected, expected.conj()])
    np.testing.assert_allclose(np.sort_complex(ss.poles()[0]), np.sort_complex(expected))
    assert ss.batch_size == 1
    assert ss.n_states == 4
    assert ss.n_inputs == 1
    assert ss.n_outputs == 1


def test_model_i_frequency_response_is_the_closed_form():
    """H_a(s) = s^2 (B_s s + K_s) / (m s^2 + B_s s + K_s) for the c.g. acceleration, from
    the elevation-and-rate realisation (H = H_u + s H_u')."""
    f_s, zeta = 1.2, 0.25
    w = 2 * np.pi * f_s
    k, b = MASS * w**2, 2 * zeta * w * MASS
    model = assemble(_model_i(f_s, zeta))
    ss = vehicle_state_space(model)
    f = np.geomspace(0.1, 50.0, 37)
    s = 2j * np.pi * f
    h = ss.frequency_response(f)[0]  # (F, p, 2 m)
    row = next(i for i, o in enumerate(model.outputs) if o.quantity == "heave_acceleration")
    m_in = model.n_inputs
    total = h[:, row, :m_in].sum(axis=1) + s * h[:, row, m_in:].sum(axis=1)
    expected = s**2 * (b * s + k) / (MASS * s**2 + b * s + k)
    np.testing.assert_allclose(total, expected, rtol=1e-10)


def test_realisations_agree_with_the_frequency_domain_solver():
    """A two-suspension Model IV car with pitch: every output of every realisation equals
    :func:`frequency_response_array` for a profile seen at one position (speed so large the
    delay is negligible is not needed: the velocity realisation needs one position, so the
    check of that one uses a car with both suspensions at the c.g.)."""
    car = _model_iv_car()
    model = assemble(car)
    f = np.geomspace(0.2, 40.0, 23)
    s = 2j * np.pi * f
    speed = 100.0
    ref = frequency_response_array(model, f, speed)[0]  # (F, p), delays included
    delays = np.exp(s[:, None] * model.input_positions_m[None, :] / speed)  # (F, m)
    h = vehicle_state_space(model).frequency_response(f)[0]
    m_in = model.n_inputs
    full = (h[..., :m_in] + s[:, None, None] * h[..., m_in:]) @ delays[..., None]
    np.testing.assert_allclose(full[..., 0], ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    mom = momentum_state_space(model).frequency_response(f)[0]
    np.testing.assert_allclose(
        (mom @ delays[..., None])[..., 0], ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max()
    )
    point = assemble(
        gw.Car.with_equal_shares(
            design=car.mounts[0].suspension.to_design(MASS / 2),
            sprung_mass=MASS,
            positions_m=[0.0, 0.0],
        )
    )
    ref0 = frequency_response_array(point, f, speed)[0]
    hv = velocity_state_space(point).frequency_response(f)[0, :, :, 0]  # per unit velocity
    np.testing.assert_allclose(hv * s[:, None], ref0, rtol=1e-9, atol=1e-12 * np.abs(ref0).max())


def test_series_connection_is_the_product_of_frequency_responses():
    model = assemble(_model_iv_car())
    car = velocity_state_space(model)
    weighting = get_weighting("Wb")
    filt = weighting.state_space()
    row = next(i for i, o in enumerate(model.outputs) if o.quantity == "acceleration")
    both = car.select_outputs([row]).series(filt)
    f = np.geomspace(0.1, 80.0, 41)
    expected = car.frequency_response(f)[0, :, row, 0] * weighting.response(f)
    np.testing.assert_allclose(both.frequency_response(f)[0, :, 0, 0], expected, rtol=1e-9)
    assert both.n_states == car.n_states + filt.n_states
    assert both.output_labels == filt.output_labels
    # the poles of a series connection are those of its parts
    np.testing.assert_allclose(
        np.sort_complex(both.poles()[0]),
        np.sort_complex(np.concatenate([car.poles()[0], filt.poles()[0]])),
        rtol=1e-9,
    )


def test_series_of_mimo_systems_and_batches():
    rng = np.random.default_rng(5)
    first = StateSpace.from_arrays(
        -np.eye(3)[None] * rng.uniform(1, 2, (4, 1, 1)),
        rng.normal(size=(4, 3, 2)),
        rng.normal(size=(4, 2, 3)),
        rng.normal(size=(4, 2, 2)),
    )
    second = StateSpace.from_arrays(-2 * np.eye(2), rng.normal(size=(2, 2)), np.eye(2))
    f = np.array([0.1, 1.0, 7.0])
    expected = second.frequency_response(f) @ first.frequency_response(f)
    np.testing.assert_allclose(first.series(second).frequency_response(f), expected, rtol=1e-10)
    with pytest.raises(GuidewayValueError, match="then"):
        first.series(StateSpace.from_arrays(-np.eye(1), np.ones((1, 3)), np.ones((1, 1))))


def test_stability_refusal_keeps_the_solver_messages():
    undamped = assemble(_model_i(1.0, 0.0))
    with pytest.raises(SolverError, match=r"undamped or unstable mode.*about 1 Hz"):
        vehicle_poles(undamped)
    with pytest.raises(SolverError, match="no steady state"):
        vehicle_state_space(undamped).check_stable()
    # a finite run of an undamped vehicle is allowed
    poles = vehicle_poles(undamped, finite_run=True)
    np.testing.assert_allclose(np.abs(poles[0]), 2 * np.pi, rtol=1e-12)
    growing = np.array([[0.5 + 3j, 0.5 - 3j]])
    with pytest.raises(SolverError, match="design 0 has an unstable mode"):
        check_stable(growing, finite_run=True)
    check_stable(np.array([[-0.5 + 3j, -0.5 - 3j]]))
    # the solvers refuse through the core, with the same message
    with pytest.raises(SolverError, match="undamped or unstable mode"):
        gw.RandomResponseSolver().solve(
            _model_i(1.0, 0.0),
            speed_m_per_s=100.0,
            roughness=gw.RandomRoughness(roughness_coefficient=1e-6),
        )


def test_held_still_matrix_of_selected_designs_is_the_state_matrix():
    cars = [_model_i(f, 0.3) for f in (0.8, 1.0, 1.5)]
    model = assemble(cars)
    full = model.state_matrix()
    np.testing.assert_array_equal(held_still_matrix(model), full)
    np.testing.assert_array_equal(held_still_matrix(model, [2, 0]), full[[2, 0]])
    np.testing.assert_array_equal(vehicle_poles(model, designs=[1]), np.linalg.eigvals(full[1:2]))


def test_shapes_and_labels_are_checked():
    with pytest.raises(GuidewayValueError, match=r"^b = "):
        StateSpace.from_arrays(np.eye(2), np.ones((3, 1)), np.ones((1, 2)))
    with pytest.raises(GuidewayValueError, match=r"^a = .*finite"):
        StateSpace.from_arrays([[np.nan]], [[1.0]], [[1.0]])
    with pytest.raises(GuidewayValueError, match="state_labels"):
        StateSpace.from_arrays(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), state_labels=["x"])
    model = assemble(_model_iv_car())
    ss = vehicle_state_space(model)
    assert ss.state_labels[: model.n_dof] == model.dof_labels
    assert len(ss.output_labels) == len(model.outputs)
    assert ss.input_labels[-1].endswith(".rate")


def test_beam_modes_realisation_poles_and_static_response():
    """Per mode: poles -zeta w +- j w sqrt(1 - zeta^2), static compliance 1/(m w^2)."""
    w = np.array([10.0, 40.0, 90.0])
    zeta = np.array([0.02, 0.05, 0.3])
    mass = 3.0e4
    ss = modal_state_space(w, zeta, mass)
    expected = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
    upper = np.sort_complex(ss.poles())[:, 1]  # the pole with Im > 0
    np.testing.assert_allclose(upper, expected, rtol=1e-12)
    h0 = ss.frequency_response([1e-9])[:, 0, 0, 0]
    np.testing.assert_allclose(h0.real, 1 / (mass * w**2), rtol=1e-9)
    check_stable(ss.poles())
