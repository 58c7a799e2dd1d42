"""Frequency weightings for whole-body vibration (ISO 2631-1:1997 Annex A, ISO 8041, EN 12299).

Every weighting is the product of four analogue filters in ``s = j 2 pi f``
(ISO 2631-1:1997 Annex A, equations A.1-A.5; ISO 8041:2005 Table 3.1)::

    band limiting, high pass  H_h = s^2 / (s^2 + s w1/Q1 + w1^2)
    band limiting, low pass   H_l = w2^2 / (s^2 + s w2/Q2 + w2^2)
    a-v transition            H_t = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
    upward step               H_s = (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2)
                                              / (1 + s/(Q6 w6) + s^2/w6^2)
    W(s) = K H_h H_l H_t H_s,   w_i = 2 pi f_i,   Q1 = Q2 = 1/sqrt(2)

``f3 = inf`` drops the numerator factor of ``H_t``; ``f3 = f4 = inf`` drops ``H_t``;
``f5 = f6 = inf`` drops ``H_s``.

Constants (Hz; ``K`` the gain), as tabulated in ISO 8041:2005 Table 3 (reproduced in the
Larson Davis HVM200 Reference Manual, Table 3.1, "source: ISO 8041") and, independently, in
the ISO 2631-1 / BS 6841 / ENV 12299 filter scripts of the public MATLAB repository
``janiex/SimulinkMatlab`` (``ISO2631.m``, ``bs6841.m``, ``env12299.m``):

======  =====  =====  =====  =====  =====  ======  =====  =====  =====  =====
name    f1     f2     f3     f4     Q4     f5      Q5     f6     Q6     K
======  =====  =====  =====  =====  =====  ======  =====  =====  =====  =====
Wk      0.4    100    12.5   12.5   0.63   2.37    0.91   3.35   0.91   1
Wd      0.4    100    2.0    2.0    0.63   -       -      -      -      1
Wc      0.4    100    8.0    8.0    0.63   -       -      -      -      1
We      0.4    100    1.0    1.0    0.63   -       -      -      -      1
Wf      0.08   0.63   inf    0.25   0.86   0.0625  0.80   0.10   0.80   1
Wj      0.4    100    -      -      -      3.75    0.91   5.32   0.91   1
Wb      0.4    100    16     16     0.55   2.5     0.90   4.0    0.95   1.024
======  =====  =====  =====  =====  =====  ======  =====  =====  =====  =====

``Wb`` is the railway vertical weighting of BS 6841:1987, ISO 2631-4:2001 and ISO 8041
(BS 6841 writes its gain as ``0.4`` on the step normalised at high frequency:
``0.4 (f6/f5)^2 = 1.024``). ``Wb_EN12299`` is the Wb of ENV 12299:1999 / EN 12299 (same
corner frequencies and gain, ``Q4 = 0.63``, ``Q5 = Q6 = 0.80``; ``env12299.m`` above).
``Wk``/``Wd``/``Wf`` are ISO 2631-1 Table 3's principal weightings, ``Wc``/``We``/``Wj``
Table 4's additional ones (``We`` is for rotation, in rad/s^2).
"""

from __future__ import annotations

import dataclasses
import difflib
import math

import numpy as np
import numpy.typing as npt
import scipy.signal

from guideway.errors import GuidewayValueError, check_positive
from guideway.models.linear_system import StateSpace

__all__ = [
    "WEIGHTINGS",
    "FrequencyWeighting",
    "frequency_weighting",
    "get_weighting",
]

FloatArray = npt.NDArray[np.float64]
_INF = math.inf
_Q_BAND = 1.0 / math.sqrt(2.0)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class FrequencyWeighting:
    """One frequency weighting: its analogue constants (Hz), gain and source.

    ``inf`` for an absent corner (see the module docstring for the four filters).
    """

    name: str
    f1_hz: float
    f2_hz: float
    f3_hz: float = _INF
    f4_hz: float = _INF
    q4: float = 1.0
    f5_hz: float = _INF
    q5: float = 1.0
    f6_hz: float = _INF
    q6: float = 1.0
    gain: float = 1.0
    source: str = ""
    description: str = ""

    def sections(self) -> list[tuple[FloatArray, FloatArray, float]]:
        """Second-order analogue sections ``(num, den, w_ref)`` in descending powers of s.

        ``w_ref`` [rad/s] is the section's characteristic frequency (used for pre-warping).
        """
        w1, w2 = 2 * math.pi * self.f1_hz, 2 * math.pi * self.f2_hz
        out: list[tuple[FloatArray, FloatArray, float]] = [
            (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / _Q_BAND, w1**2]), w1),
            (np.array([0.0, 0.0, w2**2]), np.array([1.0, w2 / _Q_BAND, w2**2]), w2),
        ]
        if math.isfinite(self.f4_hz):
            w4 = 2 * math.pi * self.f4_hz
            num = (
                np.array([0.0, w4**2 / (2 * math.pi * self.f3_hz), w4**2])
                if math.isfinite(self.f3_hz)
                else np.array([0.0, 0.0, w4**2])
            )
            out.append((num, np.array([1.0, w4 / self.q4, w4**2]), w4))
        if math.isfinite(self.f6_hz):
            w5, w6 = 2 * math.pi * self.f5_hz, 2 * math.pi * self.f6_hz
            # (w5/w6)^2 (s^2 + s w5/Q5 + w5^2)/w5^2 * w6^2/(s^2 + s w6/Q6 + w6^2)
            out.append(
                (
                    np.array([1.0, w5 / self.q5, w5**2]),
                    np.array([1.0, w6 / self.q6, w6**2]),
                    math.sqrt(w5 * w6),
                )
            )
        return out

    def transfer_function(self) -> tuple[FloatArray, FloatArray]:
        """``W(s) = num(s)/den(s)`` (coefficients in descending powers of ``s``)."""
        num, den = np.array([self.gain]), np.array([1.0])
        for b, a, _ in self.sections():
            num, den = np.polymul(num, b), np.polymul(den, a)
        return np.trim_zeros(num, "f"), den

    def state_space(self) -> StateSpace:
        """``W(s)`` as a SISO :class:`~guideway.models.linear_system.StateSpace` (batch of
        one), for series connection after a car's output
        (:meth:`~guideway.models.linear_system.StateSpace.series`).

        Built as the series connection of the second-order sections (each in controllable
        form), which keeps the realisation well conditioned across 0.4-100 Hz corners.
        """
        system = StateSpace.from_arrays(
            np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[self.gain]],
            input_labels=("input",), output_labels=(self.name,),
        )  # fmt: skip
        for i, (num, den, _) in enumerate(self.sections()):
            a2, b2, c2, d2 = scipy.signal.tf2ss(np.trim_zeros(num, "f"), den)
            section = StateSpace.from_arrays(
                a2, b2, c2, np.asarray(d2, dtype=float).reshape(1, 1),
                state_labels=(f"section{i}.x0", f"section{i}.x1")[: a2.shape[0]],
                input_labels=("input",), output_labels=(self.name,),
            )  # fmt: skip
            system = system.series(section)
        return system

    def response(self, frequency_hz: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Complex ``W(j 2 pi f)``."""
        f = _check_frequencies(frequency_hz)
        s = 2j * np.pi * f
        h = np.full(f.shape, self.gain, dtype=complex)
        for b, a, _ in self.sections():
            h *= np.polyval(b, s) / np.polyval(a, s)
        return h

    def magnitude(self, frequency_hz: npt.ArrayLike) -> FloatArray:
        """``|W(j 2 pi f)|``."""
        return np.abs(self.response(frequency_hz))

    def digital_sos(self, sampling_rate_hz: float) -> FloatArray:
        """Second-order sections of a digital filter at ``sampling_rate_hz``.

        Each analogue section is mapped by the bilinear transform with pre-warping at its
        own characteristic frequency (so every corner frequency lands exactly), the gain
        carried by the first section. Use with :func:`scipy.signal.sosfilt`.
        """
        fs = check_positive("sampling_rate_hz", sampling_rate_hz)
        nyquist = 0.5 * fs
        rows = []
        for b, a, w_ref in self.sections():
            f_ref = w_ref / (2 * math.pi)
            if f_ref >= nyquist:
                raise GuidewayValueError(
                    "sampling_rate_hz",
                    sampling_rate_hz,
                    f"weighting {self.name} has a corner at {f_ref:g} Hz; needs a sampling "
                    f"rate above {2 * f_ref:g} Hz (better 10x that)",
                )
            # pre-warp: the section evaluated at s' = s * w_ref / (2 fs tan(w_ref/(2 fs)))
            k = w_ref / (2 * fs * math.tan(w_ref / (2 * fs)))
            scale = np.array([k**2, k, 1.0])
            bz, az = scipy.signal.bilinear(b * scale, a * scale, fs)
            bz = np.concatenate([np.zeros(3 - len(bz)), bz])
            az = np.concatenate([np.zeros(3 - len(az)), az])
            rows.append(np.concatenate([bz / az[0], az / az[0]]))
        sos = np.array(rows)
        sos[0, :3] *= self.gain
        return sos

    def filter_history(self, signal: npt.ArrayLike, sampling_rate_hz: float) -> FloatArray:
        """The weighted time history (causal digital filter, zero initial state)."""
        x = np.asarray(signal, dtype=float)
        return np.asarray(scipy.signal.sosfilt(self.digital_sos(sampling_rate_hz), x, axis=-1))


_ISO8041 = "ISO 8041:2005 Table 3 (via Larson Davis HVM200 manual Table 3.1)"
_ISO2631 = "ISO 2631-1:1997 Annex A, Table A.2"

WEIGHTINGS: dict[str, FrequencyWeighting] = {
    w.name: w
    for w in (
        FrequencyWeighting(
            name="Wk", f1_hz=0.4, f2_hz=100.0, f3_hz=12.5, f4_hz=12.5, q4=0.63,
            f5_hz=2.37, q5=0.91, f6_hz=3.35, q6=0.91, source=f"{_ISO2631}; {_ISO8041}",
            description="vertical (z) seat/standing/recumbent, comfort and health",
        ),
        FrequencyWeighting(
            name="Wd", f1_hz=0.4, f2_hz=100.0, f3_hz=2.0, f4_hz=2.0, q4=0.63,
            source=f"{_ISO2631}; {_ISO8041}; EN 12299", description="horizontal (x, y)",
        ),
        FrequencyWeighting(
            name="Wc", f1_hz=0.4, f2_hz=100.0, f3_hz=8.0, f4_hz=8.0, q4=0.63,
            source=f"{_ISO2631}; {_ISO8041}; EN 12299", description="seat-back (x)",
        ),
        FrequencyWeighting(
            name="We", f1_hz=0.4, f2_hz=100.0, f3_hz=1.0, f4_hz=1.0, q4=0.63,
            source=f"{_ISO2631}; {_ISO8041}", description="rotational (rad/s^2)",
        ),
        FrequencyWeighting(
            name="Wf", f1_hz=0.08, f2_hz=0.63, f3_hz=_INF, f4_hz=0.25, q4=0.86,
            f5_hz=0.0625, q5=0.80, f6_hz=0.1, q6=0.80, source=f"{_ISO2631}; {_ISO8041}",
            description="motion sickness (z)",
        ),
        FrequencyWeighting(
            name="Wj", f1_hz=0.4, f2_hz=100.0, f5_hz=3.75, q5=0.91, f6_hz=5.32, q6=0.91,
            source=f"{_ISO2631}; {_ISO8041}", description="vertical, recumbent (head)",
        ),
        FrequencyWeighting(
            name="Wb", f1_hz=0.4, f2_hz=100.0, f3_hz=16.0, f4_hz=16.0, q4=0.55,
            f5_hz=2.5, q5=0.90, f6_hz=4.0, q6=0.95, gain=1.024,
            source=f"BS 6841:1987; ISO 2631-4:2001 Table A.1; {_ISO8041}",
            description="vertical (z), railway passengers",
        ),
        FrequencyWeighting(
            name="Wb_EN12299", f1_hz=0.4, f2_hz=100.0, f3_hz=16.0, f4_hz=16.0, q4=0.63,
            f5_hz=2.5, q5=0.80, f6_hz=4.0, q6=0.80, gain=1.024,
            source="ENV 12299:1999 / EN 12299 (janiex/SimulinkMatlab env12299.m)",
            description="vertical (z), EN 12299 comfort indices",
        ),
    )
}  # fmt: skip


def get_weighting(name: str) -> FrequencyWeighting:
    """The weighting called ``name``; an unknown name raises with the closest names."""
    if isinstance(name, FrequencyWeighting):
        return name
    if not isinstance(name, str) or name not in WEIGHTINGS:
        text = str(name)
        by_lower = {k.lower(): k for k in WEIGHTINGS}
        close = difflib.get_close_matches(text.lower(), list(by_lower), n=3, cutoff=0.4)
        hint = ", ".join(by_lower[c] for c in close)
        raise GuidewayValueError(
            "weighting",
            name,
            f"must be one of {', '.join(WEIGHTINGS)}",
            hint=f"did you mean {hint}?" if hint else "",
        )
    return WEIGHTINGS[name]


def _check_frequencies(frequency_hz: npt.ArrayLike) -> FloatArray:
    f = np.asarray(frequency_hz, dtype=float)
    bad = ~np.isfinite(f) | (f < 0)
    if np.any(bad):
        raise GuidewayValueError(
            "frequency_hz", f[bad].ravel()[0], "frequencies must be finite and >= 0 Hz"
        )
    return f


def frequency_weighting(name: str, frequency_hz: npt.ArrayLike) -> FloatArray:
    """``|W(j 2 pi f)|`` of weighting ``name`` (``Wk``, ``Wd``, ``Wb``, ...) at ``frequency_hz``.

    Same shape as ``frequency_hz``. See the module docstring for the definitions and the
    source of every constant.
    """
    return get_weighting(name).magnitude(frequency_hz)
