"""The [PH] findings for a symmetric car with suspensions spread along its length (N >= 4).

Checks are exact identities of the model (tolerance: rounding, 1e-9) or sign statements
over a frequency interval, on the [PH Table 1] car (v = 134 m/s).
"""

from __future__ import annotations

import numpy as np
import pytest

import guideway as gw
from guideway.solvers.random import RandomResponseSolver

PH = gw.PH_TABLE_1
V = PH.speed_m_per_s
ROUGH = gw.RandomRoughness(roughness_coefficient=3.66e-7)  # C garbled in [PH]; any value
F = np.linspace(0.1, 5.0, 400)
HEAVE_DESIGN = gw.SuspensionDesign(
    model=gw.SuspensionModel.I, f_s_hz=PH.heave_frequency_hz, zeta_s=PH.heave_damping_ratio
)


def _psd(car: gw.Car) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    res = RandomResponseSolver().solve(car, speed_m_per_s=V, roughness=ROUGH)
    p = res.psd_at(F)
    front = gw.select_location(p, "acceleration", "front").values
    rear = gw.select_location(p, "acceleration", "rear").values
    center = gw.select_location(p, "acceleration", "center").values
    return front, rear, center


@pytest.mark.parametrize("n", [4, 6, 8])
def test_coincident_pitch_and_heave_frequencies_make_front_equal_rear(n):
    r2 = PH.coincident_r2(n)
    assert 0.9 < r2 < 1.0  # about 1, as [PH] says
    car = PH.car(r2=r2, n_suspensions=n)
    modes = gw.modal_analysis(car)
    np.testing.assert_allclose(
        modes.natural_frequency_hz[0], modes.natural_frequency_hz[1], rtol=1e-9
    )
    front, rear, _ = _psd(car)
    np.testing.assert_allclose(front, rear, rtol=1e-9)
    phase = gw.heave_pitch_phase(car, frequency_hz=F, speed_m_per_s=V)
    # [PH 20]: -pi/2 up to the sign of the real input sums, which flip at their zeros
    np.testing.assert_allclose(np.abs(phase.values), np.pi / 2, atol=1e-9)
    assert np.mean(phase.values < 0) > 0.3


def test_phase_is_not_constant_when_frequencies_differ():
    phase = gw.heave_pitch_phase(PH.car(r2=2.0), frequency_hz=F, speed_m_per_s=V)
    assert np.ptp(phase.values) > 0.5


@pytest.mark.parametrize(("r2", "front_worse"), [(2.0, True), (0.5, False)])
def test_front_versus_rear_between_the_pitch_and_heave_frequencies(r2, front_worse):
    car = PH.car(r2=r2)
    modes = gw.modal_analysis(car)
    f_lo, f_hi = np.sort(modes.natural_frequency_hz.values)
    front, rear, _ = _psd(car)
    inside = (f_lo < F) & (f_hi > F)
    assert inside.sum() > 10
    if front_worse:
        assert np.all(front[inside] > rear[inside])
    else:
        assert np.all(rear[inside] > front[inside])


@pytest.mark.parametrize("r2", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("n", [2, 4, 6])
def test_cg_acceleration_never_exceeds_the_one_dimensional_model(r2, n):
    car = PH.car(r2=r2, n_suspensions=n)
    one_d = gw.Car.heave_model(design=HEAVE_DESIGN, sprung_mass=PH.body_mass_kg)
    _, _, center = _psd(car)
    ref = RandomResponseSolver().solve(one_d, speed_m_per_s=V, roughness=ROUGH).psd_at(F)
    ref_c = gw.select_location(ref, "acceleration", "center").values
    assert np.all(center <= ref_c * (1 + 1e-12))
    assert np.any(center < 0.5 * ref_c)  # the wheelbase filter really acts


def test_contiguous_pads_give_the_same_cg_response_for_every_n():
    """[PH 22]: with N pads of length L_v/N covering the car, the c.g. response is that of a
    single pad of the car's length, whatever N."""
    single_pad = gw.Car.heave_model(
        design=HEAVE_DESIGN, sprung_mass=PH.body_mass_kg, pad_length_m=PH.length_m
    )
    res = RandomResponseSolver().solve(single_pad, speed_m_per_s=V, roughness=ROUGH)
    reference = gw.select_location(res.psd_at(F), "acceleration", "center").values
    for n in (2, 3, 6, 12):
        car = PH.car(r2=1.0, n_suspensions=n, pad_length_m=PH.length_m / n)
        _, _, center = _psd(car)
        np.testing.assert_allclose(center, reference, rtol=1e-9)
