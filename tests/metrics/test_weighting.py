"""Frequency weightings against tabulated factors and an independent filter form."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from guideway.errors import GuidewayValueError
from guideway.metrics import frequency_weighting
from guideway.metrics.weighting import WEIGHTINGS, get_weighting

# ISO 2631-1:1997 Table 3 (Wk, Wd, Wf) and Table 4 (Wc, We): weighting factors x 1000 at the
# nominal one-third-octave centres, as transcribed in the public `ISO2631Analyzer` class
# (GitHub, "Exact frequency weightings from ISO 2631-1 Tables 3 and 4"; found with the code
# search). That transcription has Wd(10 Hz) = 212, a typo for the standard's 202 (the
# neighbours 253 and 161 fall by 2 dB a band), corrected here.
NOMINAL = [0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0,
           12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0]  # fmt: skip
TABLE = {
    "Wk": [418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036, 988, 902,
           768, 636, 513, 405, 314, 246, 186, 132],
    "Wd": [853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409, 323, 253, 202, 161,
           125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1],
    "Wc": [843, 929, 972, 991, 1000, 1007, 1012, 1017, 1022, 1024, 1013, 974, 891, 776,
           647, 512, 409, 325, 256, 199, 156, 118, 84.4],
    "We": [862, 939, 941, 880, 772, 632, 512, 409, 323, 253, 202, 160, 125, 100, 80.1,
           62.5, 50.0, 39.9, 31.6, 24.7, 19.4, 14.8, 10.5],
}  # fmt: skip
WF_NOMINAL = [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0]
WF_TABLE = [695, 895, 1006, 992, 854, 619, 384, 224, 116, 53.0, 23.5, 9.98, 3.77, 1.55]


@pytest.mark.parametrize("name", sorted(TABLE))
def test_matches_iso2631_tables_within_2_percent(name):
    got = frequency_weighting(name, NOMINAL)
    want = np.array(TABLE[name]) / 1000.0
    np.testing.assert_allclose(got, want, rtol=0.02)


def test_wf_matches_its_table():
    got = frequency_weighting("Wf", WF_NOMINAL)
    np.testing.assert_allclose(got, np.array(WF_TABLE) / 1000.0, rtol=0.02)


def _bs6841_form(f, f3, f4, q4, f5, q5, f6, q6, k):
    """The Wb of janiex/SimulinkMatlab bs6841.m / env12299.m: a third-order weighting
    numerator k' (s + w3)(s^2 + s w5/Q5 + w5^2) with k' = 2 pi k f4^2 f6^2 / (f3 f5^2),
    written independently of guideway's sections."""
    s = 2j * np.pi * np.asarray(f)
    w = {i: 2 * np.pi * v for i, v in {1: 0.4, 2: 100.0, 3: f3, 4: f4, 5: f5, 6: f6}.items()}
    q1 = 0.71
    band = (
        w[2] ** 2 * s**2 / ((s**2 + w[1] / q1 * s + w[1] ** 2) * (s**2 + w[2] / q1 * s + w[2] ** 2))
    )
    kk = 2 * np.pi * k * f4**2 * f6**2 / (f3 * f5**2)
    num = kk * (s + w[3]) * (s**2 + w[5] / q5 * s + w[5] ** 2)
    den = (s**2 + w[4] / q4 * s + w[4] ** 2) * (s**2 + w[6] / q6 * s + w[6] ** 2)
    return np.abs(band * num / den)


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("Wb", (16, 16, 0.55, 2.5, 0.9, 4, 0.95, 0.4)),
        ("Wb_EN12299", (16, 16, 0.63, 2.5, 0.8, 4, 0.8, 0.4)),
    ],
)
def test_wb_agrees_with_the_bs6841_filter_form(name, params):
    f = np.array(NOMINAL)
    # Q1 = 0.71 there (rounded 1/sqrt 2), hence 1 %
    np.testing.assert_allclose(frequency_weighting(name, f), _bs6841_form(f, *params), rtol=0.01)


def test_wb_peak_and_gain():
    f = np.geomspace(0.5, 80, 2000)
    w = frequency_weighting("Wb", f)
    assert 4.0 < f[np.argmax(w)] < 16.0
    assert 1.0 < w.max() < 1.1


def test_shape_follows_input():
    f = np.array([[1.0, 2.0], [4.0, 8.0]])
    assert frequency_weighting("Wk", f).shape == (2, 2)
    assert np.ndim(frequency_weighting("Wk", 4.0)) == 0


def test_unknown_name_suggests_closest():
    with pytest.raises(GuidewayValueError, match="did you mean Wk") as err:
        frequency_weighting("wk", [1.0])
    assert "Wb" in str(err.value)
    with pytest.raises(GuidewayValueError, match="must be one of"):
        frequency_weighting("Sperling", [1.0])


def test_bad_frequencies_rejected():
    with pytest.raises(GuidewayValueError, match="frequency_hz"):
        frequency_weighting("Wk", [1.0, np.nan])
    with pytest.raises(GuidewayValueError, match="frequency_hz"):
        frequency_weighting("Wk", [-1.0])


@pytest.mark.parametrize("name", sorted(WEIGHTINGS))
def test_rational_and_state_space_forms_agree(name):
    w = get_weighting(name)
    f = np.geomspace(0.05, 200, 60)
    num, den = w.transfer_function()
    s = 2j * np.pi * f
    np.testing.assert_allclose(
        np.abs(np.polyval(num, s) / np.polyval(den, s)), w.magnitude(f), rtol=1e-9
    )
    ss = w.state_space()
    a, b, c, d = ss.a[0], ss.b[0, :, 0], ss.c[0, 0], ss.d[0, 0, 0]
    h = np.array([c @ np.linalg.solve(si * np.eye(a.shape[0]) - a, b) + d for si in s])
    np.testing.assert_allclose(np.abs(h), w.magnitude(f), rtol=1e-7)
    np.testing.assert_allclose(ss.frequency_response(f)[0, :, 0, 0], w.response(f), rtol=1e-7)
    assert np.all(ss.poles().real < 0)
    with pytest.warns(DeprecationWarning, match="unpacking a StateSpace"):
        a_old, b_old, c_old, d_old = ss  # the tuple form of earlier versions
    np.testing.assert_array_equal(a_old, a)
    np.testing.assert_array_equal(b_old, b)
    np.testing.assert_array_equal(c_old, c)
    assert d_old == d


@pytest.mark.parametrize("name", ["Wk", "Wb", "Wd", "Wf"])
def test_digital_filter_follows_the_analogue_one(name):
    w = get_weighting(name)
    fs = 1000.0
    sos = w.digital_sos(fs)
    f = np.geomspace(0.1 if name != "Wf" else 0.02, 80.0, 40)
    _, h = scipy.signal.sosfreqz(sos, worN=f, fs=fs)
    # bilinear sections pre-warped at their corners: within 2 % up to fs/12
    np.testing.assert_allclose(
        np.abs(h), w.magnitude(f), rtol=0.02, atol=1e-4 * w.magnitude(f).max()
    )


def test_digital_filter_needs_a_fast_enough_sampling_rate():
    with pytest.raises(GuidewayValueError, match="sampling_rate_hz"):
        get_weighting("Wk").digital_sos(150.0)
