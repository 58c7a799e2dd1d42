"""Bad input is rejected with a GuidewayValueError (a ValueError) naming the field."""

from __future__ import annotations

import math

import pytest

import guideway as gw
from guideway.errors import GuidewayValueError, SolverError
from guideway.models.suspension import SuspensionModel

I, II, III, IV = SuspensionModel.I, SuspensionModel.II, SuspensionModel.III, SuspensionModel.IV
GOOD = gw.SuspensionDesign(model=II, f_s_hz=0.75, f_u_hz=1.0, zeta_s=0.25, mass_ratio=0.25)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_masses_must_be_positive_and_finite(value):
    with pytest.raises(GuidewayValueError, match="sprung_mass"):
        gw.Car.heave_model(design=GOOD, sprung_mass=value)
    with pytest.raises(GuidewayValueError, match="pitch_inertia"):
        gw.Car.with_equal_shares(
            design=GOOD, sprung_mass=1e4, positions_m=[5, -5], pitch_inertia=value
        )


@pytest.mark.parametrize("value", [0.0, -0.5, math.nan])
def test_frequencies_must_be_positive(value):
    with pytest.raises(GuidewayValueError, match="f_s_hz"):
        gw.SuspensionDesign(model=I, f_s_hz=value, zeta_s=0.1)
    with pytest.raises(GuidewayValueError, match="f_u_hz"):
        gw.SuspensionDesign(model=II, f_s_hz=1.0, f_u_hz=value, zeta_s=0.1, mass_ratio=0.25)


@pytest.mark.parametrize("field", ["zeta_s", "zeta_a"])
@pytest.mark.parametrize("value", [-0.01, 11.0, math.nan])
def test_damping_ratios_out_of_range(field, value):
    with pytest.raises(GuidewayValueError, match=field) as info:
        gw.SuspensionDesign(model=I, f_s_hz=1.0, **{field: value})
    assert "must be in [0, 10]" in str(info.value) or "finite" in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(model=II, zeta_u=0.2), "zeta_u"),
        (dict(model=III, zeta_a=0.2), "zeta_a"),
        (dict(model=IV, mass_ratio=1.0), "mass_ratio"),
        (dict(model=IV, mass_ratio=0.0), "mass_ratio"),
        (dict(model=IV, mass_ratio=None), "mass_ratio"),
    ],
)
def test_model_constraints(kwargs, field):
    base = dict(f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25)
    base.update(kwargs)
    with pytest.raises(GuidewayValueError, match=field):
        gw.SuspensionDesign(**base)


def test_model_i_has_no_magnet_module():
    with pytest.raises(GuidewayValueError, match="f_u_hz"):
        gw.SuspensionDesign(model=I, f_s_hz=1.0, f_u_hz=3.0)
    with pytest.raises(GuidewayValueError, match="model"):
        gw.SuspensionDesign(model="V", f_s_hz=1.0)  # type: ignore[arg-type]


def test_a_suspension_outside_the_car():
    with pytest.raises(GuidewayValueError, match=r"mounts\[0\].position_m") as info:
        gw.Car.with_equal_shares(
            design=GOOD,
            sprung_mass=1e4,
            positions_m=[14.0, -10.0],
            pitch_inertia=36e4,
            length_m=25.0,
        )
    assert "[-12.5, 12.5]" in str(info.value)


def test_pitch_needs_two_positions_and_heave_needs_the_cg():
    with pytest.raises(GuidewayValueError, match="pitch_inertia"):
        gw.Car.with_equal_shares(design=GOOD, sprung_mass=1e4, positions_m=[5.0, -5.0])
    with pytest.raises(GuidewayValueError, match="mounts"):
        gw.Car.with_equal_shares(design=GOOD, sprung_mass=1e4, positions_m=[5.0], pitch_inertia=1e5)


def test_wrong_types():
    with pytest.raises(GuidewayValueError, match="f_s_hz"):
        gw.SuspensionDesign(model=I, f_s_hz="fast", zeta_s=0.1)  # type: ignore[arg-type]
    with pytest.raises(GuidewayValueError, match="zeta_s"):
        gw.SuspensionDesign(model=I, f_s_hz=1.0, zeta_s=True)  # type: ignore[arg-type]
    with pytest.raises(GuidewayValueError, match="roughness"):
        gw.RandomResponseSolver().solve(
            gw.Car.heave_model(design=GOOD, sprung_mass=1e4),
            speed_m_per_s=125.0,
            roughness=6.1e-8,  # type: ignore[arg-type]
        )


def test_errors_are_value_errors():
    assert issubclass(GuidewayValueError, ValueError)
    assert issubclass(SolverError, ValueError)


def test_undamped_design_is_refused_not_nan():
    undamped = gw.SuspensionDesign(model=II, f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.0, mass_ratio=0.25)
    car = gw.Car.heave_model(design=undamped, sprung_mass=1e4)
    with pytest.raises(SolverError, match="undamped"):
        gw.RandomResponseSolver().solve(car, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS)


def test_bad_speed_and_band():
    car = gw.Car.heave_model(design=GOOD, sprung_mass=1e4)
    with pytest.raises(GuidewayValueError, match="speed_m_per_s"):
        gw.RandomResponseSolver().solve(car, speed_m_per_s=0.0, roughness=gw.NMI92_ROUGHNESS)
    with pytest.raises(GuidewayValueError, match="band_hz"):
        gw.RandomResponseSolver(band_hz=(10.0, 1.0))


def test_batch_of_different_structures_is_refused():
    a = gw.Car.heave_model(design=GOOD, sprung_mass=1e4)
    b = gw.Car.with_equal_shares(
        design=GOOD, sprung_mass=1e4, positions_m=[5, -5], pitch_inertia=1e5
    )
    with pytest.raises(GuidewayValueError, match=r"vehicles\[1\]"):
        gw.RandomResponseSolver().solve([a, b], speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS)
