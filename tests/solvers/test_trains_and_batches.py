"""Trains: uncoupled cars on one guideway, each seeing the same profile delayed."""

from __future__ import annotations

import numpy as np

import guideway as gw
from guideway.models.parameter_sets import NMI92_GEOMETRIES
from tests.conftest import model_iv

F = np.geomspace(0.1, 50.0, 200)


def test_each_car_of_a_train_is_the_single_car_delayed():
    car = NMI92_GEOMETRIES[2].car(model_iv())
    train = gw.Train.of_identical_cars(car, 3, spacing_m=25.0)
    solver = gw.FrequencyResponseSolver()
    h_train = solver.solve(train, frequency_hz=F, speed_m_per_s=125.0)
    h_car = solver.solve(car, frequency_hz=F, speed_m_per_s=125.0)
    assert h_train.sizes["point"] == 9
    assert h_train.sizes["suspension"] == 6
    for c in range(3):
        delay = np.exp(1j * 2 * np.pi * F * (-25.0 * c) / 125.0)
        pts = h_train.acceleration.isel(point=slice(3 * c, 3 * c + 3))
        np.testing.assert_allclose(
            pts.values, h_car.acceleration.values * delay[:, None], rtol=1e-10
        )
        np.testing.assert_array_equal(pts.point_car.values, c)


def test_random_rms_is_the_same_for_every_car_of_a_train():
    car = NMI92_GEOMETRIES[2].car(model_iv())
    train = gw.Train.of_identical_cars(car, 3, spacing_m=25.0)
    rms = (
        gw.RandomResponseSolver()
        .solve(train, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS)
        .rms
    )
    single = (
        gw.RandomResponseSolver().solve(car, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS).rms
    )
    np.testing.assert_allclose(
        rms.acceleration.values.reshape(3, 3),
        np.tile(single.acceleration.values, (3, 1)),
        rtol=1e-7,
    )
    np.testing.assert_allclose(
        rms.gap.values.reshape(3, 2), np.tile(single.gap.values, (3, 1)), rtol=1e-7
    )


def test_extra_body_points_interpolate_linearly_in_the_frequency_domain():
    car = NMI92_GEOMETRIES[2].car(model_iv())
    h = gw.FrequencyResponseSolver(points_m=(5.0,)).solve(car, frequency_hz=F, speed_m_per_s=125.0)
    center = gw.select_location(h, "acceleration", "center").values
    front = gw.select_location(h, "acceleration", "front").values
    mid = gw.select_location(h, "acceleration", "x+5m").values
    np.testing.assert_allclose(mid, 0.5 * (center + front), rtol=1e-10)
