"""Unit labels of results and files; the ways to give a span and a car's mass."""

from __future__ import annotations

import numpy as np
import pytest

import guideway as gw
from guideway.errors import ScenarioError
from guideway.io.scenario import GUIDEWAY_ALTERNATIVES, parse_scenario
from guideway.models.beams import Span

BASE = {
    "suspension": {"model": "II", "f_s_hz": 1.0, "zeta_s": 0.25, "f_u_hz": 3.5, "mass_ratio": 0.25},
    "vehicle": {"sprung_mass_kg": 40380.0, "suspension_positions_m": [10.0, -10.0],
                "pitch_inertia_kg_m2": 1.4537e6},
    "operation": {"speed_m_per_s": 125.0},
}  # fmt: skip
G = 9.81


def _span(guideway: dict, vehicle: dict | None = None) -> tuple[Span, float]:
    data = {**BASE, "guideway": guideway}
    if vehicle is not None:
        data["vehicle"] = vehicle
    sc = parse_scenario(data)
    weight = G * sc.vehicle_model().cars[0].total_mass
    return sc.guideway_model(weight).beam.span, weight


def test_every_span_alternative_gives_the_same_span():
    """The study's span (y* = 0.5 cm, f* = 9.4 Hz for a 53,840 kg car) from every valid
    pair of keys: the same EI and mass per length."""
    ref, weight = _span({"y_star_m": 0.005, "f_star_hz": 9.4})
    ei, rho = ref.bending_stiffness_n_m2, ref.mass_per_length_kg_m
    assert weight == pytest.approx(53_840 * G)
    known = {"y_star_m": 0.005, "f_star_hz": 9.4, "bending_stiffness_n_m2": ei,
             "mass_per_length_kg_m": rho}  # fmt: skip
    for pair in GUIDEWAY_ALTERNATIVES:
        span, _ = _span({k: known[k] for k in pair})
        assert span.bending_stiffness_n_m2 == pytest.approx(ei, rel=1e-12), pair
        assert span.mass_per_length_kg_m == pytest.approx(rho, rel=1e-12), pair
        assert span.f_star_hz == pytest.approx(9.4, rel=1e-12)
        assert span.y_star_m(weight) == pytest.approx(0.005, rel=1e-12)


@pytest.mark.parametrize(
    "guideway",
    [{}, {"y_star_m": 0.005}, {"y_star_m": 0.005, "f_star_hz": 9.4, "mass_per_length_kg_m": 2400.0},
     {"y_star_m": 0.005, "bending_stiffness_n_m2": 1e10}],
)  # fmt: skip
def test_a_bad_span_definition_lists_the_valid_alternatives(guideway):
    with pytest.raises(ScenarioError) as err:
        _span(guideway)
    text = str(err.value)
    assert err.value.field.startswith("guideway")
    for pair in GUIDEWAY_ALTERNATIVES:
        assert " + ".join(pair) in text
    assert "given:" in text


def test_a_car_can_be_given_by_its_total_mass():
    """total_mass_kg = m_s + m_u, converted with the mass ratio; y* uses the total."""
    total = {**BASE["vehicle"], "total_mass_kg": 53_840.0}
    del total["sprung_mass_kg"]
    _, w_total = _span({"y_star_m": 0.005, "f_star_hz": 9.4}, total)
    _, w_sprung = _span({"y_star_m": 0.005, "f_star_hz": 9.4})
    assert w_total == pytest.approx(w_sprung, rel=1e-12)  # 40,380 kg = 0.75 x 53,840 kg
    car = gw.Car.with_equal_shares(
        design=gw.SuspensionDesign(model=gw.SuspensionModel.II, f_s_hz=1.0, f_u_hz=3.5,
                                   zeta_s=0.25, mass_ratio=0.25),
        total_mass_kg=53_840.0, positions_m=[10.0, -10.0], pitch_inertia=1.4537e6,
    )  # fmt: skip
    assert car.sprung_mass == pytest.approx(40_380.0)
    assert car.total_mass == pytest.approx(53_840.0)
    both = {**BASE["vehicle"], "total_mass_kg": 53_840.0}
    with pytest.raises(ScenarioError, match="total_mass_kg"):
        _span({"y_star_m": 0.005, "f_star_hz": 9.4}, both)


def _random_response():
    design = gw.SuspensionDesign(
        model=gw.SuspensionModel.II, f_s_hz=0.75, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25
    )
    car = gw.Car.heave_model(design=design, sprung_mass=40_380.0)
    return gw.RandomResponseSolver().solve(car, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS)


def test_psd_and_band_datasets_say_what_they_hold():
    res = _random_response()
    psd = res.psd_at([1.0, 2.0])
    assert psd.attrs["quantity"] == "psd"
    assert psd.acceleration.attrs["units"] == "(m/s^2)^2/Hz"
    assert psd.gap.attrs["units"] == "(m)^2/Hz"
    assert res.rms.attrs["quantity"] == "rms"
    assert res.band_rms([(1.0, 2.0)]).attrs["quantity"] == "band_rms"


def test_values_in_g_are_labelled_g():
    res = _random_response()
    acc = gw.select_location(res.rms, "acceleration", "center")
    in_g = gw.in_g(acc, 9.80)
    assert in_g.attrs["units"] == "g"
    assert float(in_g) == pytest.approx(float(acc) / 9.80, rel=1e-15)
    ds = gw.in_g(res.rms, 9.80)
    assert ds.acceleration.attrs["units"] == "g"
    assert ds.gap.attrs["units"] == "m"  # untouched
    assert ds.pitch_acceleration.attrs["units"] == res.rms.pitch_acceleration.attrs["units"]
    np.testing.assert_allclose(ds.gap, res.rms.gap)
    psd = gw.in_g(res.psd_at([1.0]), 9.80)
    assert psd.acceleration.attrs["units"] == "g^2/Hz"
    with pytest.raises(gw.GuidewayValueError, match="units"):
        gw.in_g(res.rms.gap)
