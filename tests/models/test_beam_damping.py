"""Per-mode and Rayleigh beam damping (issue 9 item 4), in the API and scenario files."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.io.scenario import load_scenario
from guideway.models.beams import ContinuousBeam, Guideway, RayleighDamping, Span
from guideway.solvers.moving_load import MovingLoad, MovingLoadSolver

SPAN = Span(span_length_m=25.0, bending_stiffness_n_m2=4.865e10, mass_per_length_kg_m=18_358.0)


def test_rayleigh_from_two_target_ratios():
    beam = ContinuousBeam(
        span=SPAN, n_modes=6, rayleigh=RayleighDamping.from_ratios(1, 0.02, 3, 0.05)
    )
    modes = beam.modes()
    np.testing.assert_allclose(modes.damping_ratio[[0, 2]], [0.02, 0.05], rtol=1e-12)
    w = modes.omega
    # the other modes follow zeta = alpha/(2w) + beta w/2 through the two targets
    beta = 2 * (0.05 * w[2] - 0.02 * w[0]) / (w[2] ** 2 - w[0] ** 2)
    alpha = 2 * w[0] * (0.02 - beta * w[0] / 2)
    np.testing.assert_allclose(modes.damping_ratio, alpha / (2 * w) + beta * w / 2, rtol=1e-10)
    assert modes.damping_ratio[5] > modes.damping_ratio[2]  # stiffness-proportional growth


def test_rayleigh_coefficients_and_two_span_beams():
    beam = ContinuousBeam(span=SPAN, n_spans=2, n_modes=4,
                          rayleigh=RayleighDamping(alpha_per_s=0.5, beta_s=1e-4))  # fmt: skip
    w = beam.modes().omega
    np.testing.assert_allclose(beam.modes().damping_ratio, 0.5 / (2 * w) + 1e-4 * w / 2)


def test_per_mode_ratios_drive_the_modal_equations():
    """A constant force on a beam with a different ratio per mode equals the damped
    closed-form modal series [Fryba] mode by mode."""
    ratios = (0.01, 0.05, 0.02, 0.1)
    beam = ContinuousBeam(span=SPAN, n_modes=4, damping_ratios=ratios)
    modes = beam.modes()
    np.testing.assert_array_equal(modes.damping_ratio, ratios)
    v, force, length, rho = 30.0, 5e4, 25.0, SPAN.mass_per_length_kg_m
    res = MovingLoadSolver(time_step_s=length / v / 20_000).solve(
        [MovingLoad(force_n=force)], Guideway(beam=beam, n_beams=1), speed_m_per_s=v,
        duration_s=length / v, points_m=[12.5],
    )  # fmt: skip
    t = res.history.time.values
    want = np.zeros_like(t)
    for m in range(1, 5):
        w, z = modes.omega[m - 1], ratios[m - 1]
        big_w = m * math.pi * v / length
        f0 = math.sqrt(2.0) * force / (rho * length)
        a_mat = np.array(
            [[w**2 - big_w**2, -2 * z * w * big_w], [2 * z * w * big_w, w**2 - big_w**2]]
        )
        a, b = np.linalg.solve(a_mat, [f0, 0.0])
        wd = w * math.sqrt(1 - z**2)
        c1 = -b
        c2 = (z * w * c1 - a * big_w) / wd
        eta = (a * np.sin(big_w * t) + b * np.cos(big_w * t)
               + np.exp(-z * w * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t)))  # fmt: skip
        want += eta * math.sqrt(2.0) * math.sin(m * math.pi / 2)
    np.testing.assert_allclose(
        res.history.deflection.values[:, 0], want, atol=1e-6 * np.abs(want).max()
    )
    # and the ratios matter: one ratio for all modes gives a different history
    uniform = MovingLoadSolver(time_step_s=length / v / 20_000).solve(
        [MovingLoad(force_n=force)], Guideway(beam=ContinuousBeam(span=SPAN, n_modes=4), n_beams=1),
        speed_m_per_s=v, duration_s=length / v, points_m=[12.5],
    )  # fmt: skip
    assert np.abs(uniform.history.deflection.values[:, 0] - want).max() > 1e-4 * np.abs(want).max()


def test_bad_beam_damping():
    with pytest.raises(GuidewayValueError, match="damping_ratios"):
        ContinuousBeam(span=SPAN, n_modes=4, damping_ratios=(0.02, 0.02))
    with pytest.raises(GuidewayValueError, match=r"damping_ratios\[1\]"):
        ContinuousBeam(span=SPAN, n_modes=2, damping_ratios=(0.02, -0.1))
    with pytest.raises(GuidewayValueError, match="not both"):
        ContinuousBeam(span=SPAN, n_modes=2, damping_ratios=(0.02, 0.02),
                       rayleigh=RayleighDamping(alpha_per_s=1.0))  # fmt: skip
    with pytest.raises(GuidewayValueError, match="different modes"):
        RayleighDamping.from_ratios(2, 0.02, 2, 0.03)
    with pytest.raises(GuidewayValueError, match="retained"):
        ContinuousBeam(
            span=SPAN, n_modes=3, rayleigh=RayleighDamping.from_ratios(1, 0.02, 5, 0.03)
        ).modes()
    with pytest.raises(GuidewayValueError, match="must be >= 0"):
        # falling ratios with frequency need a negative beta
        ContinuousBeam(
            span=SPAN, n_modes=4, rayleigh=RayleighDamping.from_ratios(1, 0.05, 4, 0.001)
        ).modes()


SCENARIO = """
[suspension]
model = "II"
f_s_hz = 1.0
zeta_s = 0.25
f_u_hz = 3.5
mass_ratio = 0.25

[vehicle]
sprung_mass_kg = 40380.0
suspension_positions_m = [10.0, -10.0]
pitch_inertia_kg_m2 = 1453680.0

[operation]
speed_m_per_s = 125.0

[guideway]
y_star_m = 0.005
f_star_hz = 9.4
n_modes = 4
n_beams = 3
"""


@pytest.mark.parametrize(
    ("lines", "check"),
    [
        (
            "damping_ratios = [0.01, 0.02, 0.03, 0.04]",
            lambda z, w: np.allclose(z, [0.01, 0.02, 0.03, 0.04]),
        ),
        (
            "rayleigh_ratios = [[1, 0.02], [4, 0.04]]",
            lambda z, w: np.allclose(z[[0, 3]], [0.02, 0.04]),
        ),
        (
            "rayleigh_alpha_per_s = 1.0\nrayleigh_beta_s = 2e-4",
            lambda z, w: np.allclose(z, 1.0 / (2 * w) + 2e-4 * w / 2),
        ),
        ("damping_ratio = 0.03", lambda z, w: np.allclose(z, 0.03)),
        ("", lambda z, w: np.allclose(z, 0.02)),
    ],
)
def test_scenario_beam_damping(tmp_path, lines, check):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO + lines + "\n", encoding="utf-8")
    sc = load_scenario(path)
    modes = sc.guideway_model(53_840 * 9.81).beam.modes()
    assert check(modes.damping_ratio, modes.omega)


@pytest.mark.parametrize(
    ("lines", "needle"),
    [
        (
            "damping_ratio = 0.02\ndamping_ratios = [0.01, 0.02, 0.03, 0.04]",
            "guideway.damping_ratios",
        ),
        ("damping_ratios = [0.01, 0.02]", "damping_ratios"),
        ("rayleigh_ratios = [[1, 0.02]]", "rayleigh_ratios"),
        ("rayleigh_ratios = [[1, 0.02], [2, 0.03]]\nrayleigh_beta_s = 1e-4", "rayleigh_ratios"),
    ],
)
def test_scenario_beam_damping_errors(tmp_path, lines, needle):
    from guideway.errors import GuidewayValueError as GuidewayError

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO + lines + "\n", encoding="utf-8")
    with pytest.raises(GuidewayError, match=needle):
        load_scenario(path).guideway_model(53_840 * 9.81)
