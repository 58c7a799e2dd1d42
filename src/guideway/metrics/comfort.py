"""Ride comfort by today's standards: ISO 2631-1:1997, EN 12299 and Sperling's Wz.

Frequency domain (stationary random roughness, :class:`~guideway.solvers.random.RandomResponse`)::

    a_w^2 = int_{f1}^{f2} |W(j 2 pi f)|^2 |H_a(j 2 pi f)|^2 S_g(f) df

For the study's ``A/Omega^2`` roughness and a car whose suspensions all see the same input
(the exact case of :mod:`guideway.solvers.random`), the weighting's state space
(:meth:`~guideway.metrics.weighting.FrequencyWeighting.state_space`) is connected in series
with the car's velocity-driven state space and the band integral is taken in closed form
from the poles and residues of the combined rational system; otherwise the integrand is
integrated adaptively (G7/K15).

Time domain (a sampled history ``a(t)``): weighted by the digital filter
(:meth:`~guideway.metrics.weighting.FrequencyWeighting.digital_sos`), then (ISO 2631-1:1997
clause 6)::

    a_w     = sqrt(mean(a_w(t)^2))                       weighted RMS
    a_w,tau(t0) = sqrt(1/tau int_{t0-tau}^{t0} a_w^2 dt) running RMS (tau = 1 s)
    MTVV    = max_t0 a_w,tau(t0)
    VDV     = (int a_w^4 dt)^(1/4)                       [m/s^1.75]
    CF      = max |a_w| / a_w                            crest factor

ISO 2631-1:1997 Annex C comfort scale (``a_w`` m/s^2; the ranges overlap, every label
whose range contains the value is given): < 0.315 not uncomfortable; 0.315-0.63 a little
uncomfortable; 0.5-1 fairly uncomfortable; 0.8-1.6 uncomfortable; 1.25-2.5 very
uncomfortable; > 2 extremely uncomfortable.

EN 12299 mean comfort, standard method (floor, 5-minute evaluation)::

    N_MV = 6 sqrt((a_XP95^Wd)^2 + (a_YP95^Wd)^2 + (a_ZP95^Wb)^2)

with ``a_P95`` the 95th percentile of the consecutive 5-s RMS values of the weighted
accelerations (``Wb`` = ``Wb_EN12299``). guideway's vehicles are vertical-only, so
:func:`en12299_mean_comfort` without ``x``/``y`` histories returns the **simplified
vertical-only variant** ``N_MV,z = 6 a_ZP95^Wb`` — a lower bound of the standard ``N_MV``
(the lateral and longitudinal terms are missing), labelled as such in the result. In the
frequency domain ``a_ZP95`` is the 95th percentile of the 5-s RMS of the stationary
Gaussian weighted response, from the two moments of the 5-s mean square (its variance
from the weighted autocorrelation) and a gamma law (Satterthwaite); for the study's
low-frequency body motion it lies 20-50 % above the stationary RMS. Continuous comfort
``C_C(t)``: the running 5-s RMS of the weighted acceleration, one value per second.
EN 12299 scale: < 1 very comfortable, 1-2 comfortable, 2-4 medium, 4-5 uncomfortable,
>= 5 very uncomfortable.

Sperling ride index, band method (vertical)::

    Wz = (sum_i (A_i B(f_i))^3)^(1/10),   A_i = sqrt(2) a_i   [cm/s^2]
    B(f) = 0.588 sqrt((1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f - 0.0368 f^3)^2))

over one-third-octave bands (``a_i`` band RMS, ``A_i`` the equivalent sinusoid amplitude,
``f_i`` the band centre); for one sinusoid of amplitude ``A`` it is Sperling's
``(A B(f))^0.3``. Constants of ``B``: Sperling's vertical comfort weighting as implemented
in ``janiex/SimulinkMatlab`` ``sperling.m`` (``0.737/1.25 = 0.5896``); lateral is
``1.25 B``. Scale: 1 just noticeable, 2 clearly noticeable, 2.5 more pronounced but not
unpleasant, 3 strong, irregular but tolerable, 3.25 very irregular, 3.5 extremely
irregular, unpleasant, 4 extremely unpleasant (prolonged exposure harmful).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.errors import GuidewayValueError, check_positive
from guideway.metrics.ride import third_octave_bands
from guideway.metrics.weighting import FrequencyWeighting, get_weighting
from guideway.models.linear_system import StateSpace, vehicle_poles, velocity_state_space
from guideway.models.profiles import RandomRoughness
from guideway.solvers.frequency import frequency_response_array
from guideway.solvers.quadrature import adaptive_band_integral, rational_band_integral
from guideway.solvers.random import RandomResponse, exact_applies

__all__ = [
    "EN12299_SCALE",
    "ISO2631_COMFORT_SCALE",
    "SPERLING_SCALE",
    "comfort_frequency_domain",
    "comfort_time_domain",
    "en12299_label",
    "en12299_mean_comfort",
    "iso2631_comfort_label",
    "sperling_label",
    "sperling_weighting",
    "sperling_wz",
    "time_history_metrics",
    "weighted_mean_square",
]

FloatArray = npt.NDArray[np.float64]

#: ISO 2631-1:1997 Annex C: (low, high, label) in m/s^2 (overlapping ranges)
ISO2631_COMFORT_SCALE = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, np.inf, "extremely uncomfortable"),
)
#: EN 12299 mean comfort scale: (upper bound of N_MV, label)
EN12299_SCALE = (
    (1.0, "very comfortable"),
    (2.0, "comfortable"),
    (4.0, "medium"),
    (5.0, "uncomfortable"),
    (np.inf, "very uncomfortable"),
)
#: Sperling comfort scale: (Wz, description)
SPERLING_SCALE = (
    (1.0, "just noticeable"),
    (2.0, "clearly noticeable"),
    (2.5, "more pronounced but not unpleasant"),
    (3.0, "strong, irregular, but still tolerable"),
    (3.25, "very irregular"),
    (3.5, "extremely irregular, unpleasant, annoying"),
    (4.0, "extremely unpleasant; prolonged exposure harmful"),
)


def iso2631_comfort_label(a_w: float) -> str:
    """ISO 2631-1 Annex C label(s) for a weighted RMS ``a_w`` [m/s^2]."""
    a = float(a_w)
    if not np.isfinite(a) or a < 0:
        raise GuidewayValueError("a_w", a_w, "must be a finite RMS >= 0 (m/s^2)")
    labels = [lab for lo, hi, lab in ISO2631_COMFORT_SCALE if lo <= a < hi]
    return " / ".join(labels)


def en12299_label(n_mv: float) -> str:
    """EN 12299 comfort label of a mean comfort index ``N_MV``."""
    n = float(n_mv)
    if not np.isfinite(n) or n < 0:
        raise GuidewayValueError("n_mv", n_mv, "must be finite and >= 0")
    return next(lab for hi, lab in EN12299_SCALE if n < hi)


def sperling_label(wz: float) -> str:
    """Sperling comfort description: the first scale value not below ``wz``."""
    w = float(wz)
    if not np.isfinite(w) or w < 0:
        raise GuidewayValueError("wz", wz, "must be finite and >= 0")
    for level, text in SPERLING_SCALE:
        if w <= level:
            return text
    return "beyond the scale (> 4): " + SPERLING_SCALE[-1][1]


def sperling_weighting(frequency_hz: npt.ArrayLike) -> FloatArray:
    """Sperling's vertical comfort weighting ``B(f)`` (module docstring)."""
    f = np.asarray(frequency_hz, dtype=float)
    num = 1.911 * f**2 + (0.25 * f**2) ** 2
    den = (1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2
    return np.asarray(0.588 * np.sqrt(num / den), dtype=float)


def sperling_wz(band_rms_m_per_s2: npt.ArrayLike, center_hz: npt.ArrayLike) -> FloatArray:
    """Band-method Wz from band RMS accelerations [m/s^2] (band axis last)."""
    a = np.asarray(band_rms_m_per_s2, dtype=float)
    amp_cm = np.sqrt(2.0) * 100.0 * a
    return np.asarray(
        np.sum((amp_cm * sperling_weighting(center_hz)) ** 3, axis=-1) ** 0.1, dtype=float
    )


# ------------------------------------------------------------------ frequency domain


def _series_exact(
    response: RandomResponse, weighting: FrequencyWeighting, idx: list[int], bands: FloatArray
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    car = velocity_state_space(response.model)
    filt = weighting.state_space()
    nb, p = car.batch_size, len(idx)
    # one weighted system per (output, design): batch index i * nb + d
    flat = StateSpace.concatenate([car.select_outputs([i]).series(filt) for i in idx])
    poles, residues, cond = flat.modal_residues()
    good = np.asarray((np.isfinite(cond) & (cond < 1e8)).reshape(p, nb).all(axis=0))
    omega = 2 * np.pi * bands
    integral = rational_band_integral(
        poles, residues[:, :, 0], flat.d[:, :, 0].astype(complex), omega[:, 0], omega[:, 1]
    )  # (p*nb, n_bands, 1)
    roughness = cast(RandomRoughness, response.roughness)  # exact_applies checked the type
    scale = 2 * np.pi * roughness.roughness_coefficient * abs(response.speed_m_per_s)
    ms = scale * integral[..., 0].reshape(p, nb, -1).transpose(1, 2, 0)
    return np.asarray(ms, dtype=float), good


def _adaptive(
    response: RandomResponse,
    weighting: FrequencyWeighting | None,
    idx: list[int],
    bands: FloatArray,
    design: int,
    extra_weight: Any = None,
) -> FloatArray:
    model = response.model
    poles = vehicle_poles(model, designs=[design])[0]
    fd = np.abs(poles.imag) / (2 * np.pi)
    breaks = [fd[fd > 0]]
    if weighting is not None:
        breaks.append(
            np.array(
                [
                    f
                    for f in (weighting.f1_hz, weighting.f2_hz, weighting.f4_hz, weighting.f6_hz)
                    if np.isfinite(f)
                ]
            )
        )

    def integrand(f: FloatArray) -> FloatArray:
        h = frequency_response_array(
            model, f, response.speed_m_per_s, designs=slice(design, design + 1)
        )[0][:, idx]
        s = np.abs(h) ** 2 * response.roughness.temporal_psd(f, response.speed_m_per_s)[:, None]
        if weighting is not None:
            s = s * weighting.magnitude(f)[:, None] ** 2
        if extra_weight is not None:
            s = s * extra_weight(f)[:, None] ** 2
        return np.asarray(s, dtype=float)

    return adaptive_band_integral(
        integrand, bands, breakpoints=np.concatenate(breaks), rtol=max(response.rtol, 1e-9)
    )


def _acceleration_rows(response: RandomResponse) -> list[int]:
    idx = [i for i, o in enumerate(response.model.outputs) if o.quantity == "acceleration"]
    if not idx:
        raise GuidewayValueError(
            "response", "no acceleration outputs", "comfort needs body accelerations"
        )
    return idx


def weighted_mean_square(
    response: RandomResponse,
    weighting: str | FrequencyWeighting,
    *,
    bands_hz: npt.ArrayLike | None = None,
    method: str = "auto",
) -> tuple[FloatArray, list[int], str]:
    """Weighted mean-square accelerations ``(B, n_bands, n_points)``, the output rows, and
    the method (``"exact"`` series state space or ``"adaptive"``)."""
    w = get_weighting(weighting) if isinstance(weighting, str) else weighting
    idx = _acceleration_rows(response)
    bands = np.atleast_2d(
        np.asarray(response.band_hz if bands_hz is None else bands_hz, dtype=float)
    )
    if bands.shape[-1] != 2 or np.any(bands[:, 0] <= 0) or np.any(bands[:, 1] <= bands[:, 0]):
        raise GuidewayValueError("band_hz", bands.tolist(), "needs 0 < low < high (Hz)")
    if method not in ("auto", "exact", "adaptive"):
        raise GuidewayValueError("method", method, "must be 'auto', 'exact' or 'adaptive'")
    n_designs = response.model.batch_size
    out = np.empty((n_designs, bands.shape[0], len(idx)))
    todo = list(range(n_designs))
    used = "adaptive"
    if method != "adaptive" and exact_applies(response.model, response.roughness):
        ms, good = _series_exact(response, w, idx, bands)
        out[good] = ms[good]
        todo = [d for d in todo if not good[d]]
        used = "exact" if not todo else "exact+adaptive"
    elif method == "exact":
        raise GuidewayValueError(
            "method", method, "the exact scheme needs A/Omega^2 roughness and one input position"
        )
    for d in todo:
        out[d] = _adaptive(response, w, idx, bands, d)
    return out, idx, used


def _p95_of_5s_rms(
    response: RandomResponse,
    weighting: str,
    idx: list[int],
    band: tuple[float, float],
    design: int,
    rms: FloatArray,
    window_s: float = 5.0,
) -> FloatArray:
    """95th percentile of the 5-s RMS of the weighted stationary Gaussian response.

    The 5-s mean square ``m_T`` has mean ``sigma^2`` and variance
    ``(4/T^2) int_0^T (T - tau) R(tau)^2 dtau`` (``R`` the weighted autocorrelation,
    ``int G(f) cos(2 pi f tau) df``); it is taken gamma-distributed with those two moments
    (Satterthwaite) and the percentile of ``sqrt(m_T)`` returned.
    """
    import scipy.stats

    w = get_weighting(weighting)
    df_hz = 0.2 / (8 * window_s)  # >= 8 points per period of cos(2 pi f tau), tau <= T
    f = np.arange(band[0], band[1] + df_hz, df_hz)
    h = frequency_response_array(
        response.model, f, response.speed_m_per_s, designs=slice(design, design + 1)
    )[0][:, idx]
    g = (
        np.abs(h) ** 2
        * response.roughness.temporal_psd(f, response.speed_m_per_s)[:, None]
        * w.magnitude(f)[:, None] ** 2
    )  # (nf, p)
    tau = np.linspace(0.0, window_s, 401)
    r = np.stack([np.trapezoid(g * np.cos(2 * np.pi * f * t)[:, None], f, axis=0) for t in tau])
    var = 4.0 / window_s**2 * np.trapezoid((window_s - tau)[:, None] * r**2, tau, axis=0)
    sigma2 = np.asarray(rms, dtype=float) ** 2
    shape = sigma2**2 / var
    return np.asarray(np.sqrt(scipy.stats.gamma.ppf(0.95, shape, scale=var / sigma2)), dtype=float)


def _point_coords(response: RandomResponse, idx: list[int]) -> dict[str, Any]:
    outs = [response.model.outputs[i] for i in idx]
    return {
        "point_car": ("point", np.array([o.car for o in outs])),
        "point_location": ("point", np.array([o.location for o in outs])),
        "point_x_m": ("point", np.array([o.x_m for o in outs])),
    }


def comfort_frequency_domain(
    response: RandomResponse,
    *,
    standards: Sequence[str] = ("iso2631", "en12299", "sperling"),
    band_hz: tuple[float, float] | None = None,
) -> xr.Dataset:
    """Comfort of every body point from a random response (exact band integrals).

    Variables (dims ``point`` and ``design`` for a batch): ``iso2631_wk_rms`` [m/s^2] and
    ``iso2631_label`` (Annex C); ``en12299_wb_rms`` [m/s^2], ``en12299_azp95`` and
    ``en12299_nmv_vertical`` (simplified vertical-only ``6 aZP95``) with its label;
    ``sperling_wz`` (band method over the one-third octaves in ``band_hz``) and its label.
    """
    allowed = ("iso2631", "en12299", "sperling")
    for s in standards:
        if s not in allowed:
            raise GuidewayValueError("standards", s, f"must be among {', '.join(allowed)}")
    band = response.band_hz if band_hz is None else band_hz
    data: dict[str, Any] = {}
    idx = _acceleration_rows(response)
    methods: dict[str, str] = {}
    if "iso2631" in standards:
        ms, _, used = weighted_mean_square(response, "Wk", bands_hz=[band])
        rms = np.sqrt(np.maximum(ms[:, 0], 0.0))
        data["iso2631_wk_rms"] = (("design", "point"), rms, {"units": "m/s^2", "method": used})
        data["iso2631_label"] = (
            ("design", "point"),
            np.vectorize(iso2631_comfort_label, otypes=[object])(rms),
        )
        methods["iso2631"] = used
    if "en12299" in standards:
        ms, _, used = weighted_mean_square(response, "Wb_EN12299", bands_hz=[band])
        rms = np.sqrt(np.maximum(ms[:, 0], 0.0))
        data["en12299_wb_rms"] = (("design", "point"), rms, {"units": "m/s^2", "method": used})
        p95 = np.stack(
            [
                _p95_of_5s_rms(response, "Wb_EN12299", idx, band, d, rms[d])
                for d in range(response.model.batch_size)
            ]
        )
        nmv = 6.0 * p95
        data["en12299_azp95"] = (("design", "point"), p95, {"units": "m/s^2"})
        data["en12299_nmv_vertical"] = (
            ("design", "point"),
            nmv,
            {
                "units": "1",
                "variant": "simplified vertical-only: 6 aZP95 (Wb), aZP95 from the gamma "
                "law of the 5-s mean square",
            },
        )
        data["en12299_label"] = (
            ("design", "point"),
            np.vectorize(en12299_label, otypes=[object])(nmv),
        )
    if "sperling" in standards:
        bands = third_octave_bands(*band)
        edges = np.stack([bands.low_hz.values, bands.high_hz.values], axis=1)
        ms = np.stack(
            [_adaptive(response, None, idx, edges, d) for d in range(response.model.batch_size)]
        )  # (B, nb, p)
        band_rms = np.sqrt(np.maximum(ms, 0.0)).transpose(0, 2, 1)
        wz = sperling_wz(band_rms, bands.center_hz.values)
        data["sperling_wz"] = (("design", "point"), wz, {"units": "1", "method": "band"})
        data["sperling_label"] = (
            ("design", "point"),
            np.vectorize(sperling_label, otypes=[object])(wz),
        )
    ds = xr.Dataset(data, coords=_point_coords(response, idx), attrs=dict(response.rms.attrs))
    ds.attrs["comfort_band_low_hz"], ds.attrs["comfort_band_high_hz"] = (
        float(band[0]),
        float(band[1]),
    )
    if response.single:
        ds = ds.isel(design=0, drop=True)
    return ds


# ------------------------------------------------------------------ time domain


def _uniform_dt(time_s: FloatArray) -> float:
    t = np.asarray(time_s, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise GuidewayValueError("time", t.shape, "needs a 1-D time axis of >= 3 samples")
    dt = np.diff(t)
    if np.any(dt <= 0) or np.ptp(dt) > 1e-6 * dt.mean():
        raise GuidewayValueError("time", "non-uniform", "needs uniformly sampled times")
    return float(dt.mean())


def _running_rms(aw2: FloatArray, dt: float, tau_s: float) -> FloatArray:
    """Linear running RMS over ``tau_s`` (trailing window), along the last axis."""
    n = max(1, round(tau_s / dt))
    c = np.cumsum(aw2, axis=-1) * dt
    out = np.full(aw2.shape, np.nan)
    out[..., n - 1] = c[..., n - 1]
    out[..., n:] = c[..., n:] - c[..., :-n]
    return np.asarray(np.sqrt(np.maximum(out, 0.0) / (n * dt)), dtype=float)


def time_history_metrics(
    signal: npt.ArrayLike,
    time_s: npt.ArrayLike,
    weighting: str | FrequencyWeighting,
    *,
    start_s: float = 0.0,
    tau_s: float = 1.0,
) -> dict[str, Any]:
    """Weighted RMS, running RMS, MTVV, VDV, crest factor of ``signal`` (time axis last).

    The whole record is filtered (from rest); the metrics use ``t >= start_s`` (discard
    the start-up transient of the vehicle and of the filter).
    """
    w = get_weighting(weighting) if isinstance(weighting, str) else weighting
    t = np.asarray(time_s, dtype=float)
    dt = _uniform_dt(t)
    tau = check_positive("tau_s", tau_s)
    x = np.asarray(signal, dtype=float)
    aw = w.filter_history(x, 1.0 / dt)
    keep = t >= start_s - 1e-9 * dt
    if keep.sum() * dt < tau:
        raise GuidewayValueError(
            "start_s", start_s, f"leaves less than tau_s = {tau:g} s of the record"
        )
    aw = aw[..., keep]
    rms = np.sqrt(np.mean(aw**2, axis=-1))
    running = _running_rms(aw**2, dt, tau)
    return {
        "weighted": aw,
        "time": t[keep],
        "rms": rms,
        "running_rms": running,
        "mtvv": np.nanmax(running, axis=-1),
        "vdv": (np.sum(aw**4, axis=-1) * dt) ** 0.25,
        "crest_factor": np.max(np.abs(aw), axis=-1) / rms,
    }


def en12299_mean_comfort(
    z: npt.ArrayLike,
    time_s: npt.ArrayLike,
    *,
    x: npt.ArrayLike | None = None,
    y: npt.ArrayLike | None = None,
    start_s: float = 0.0,
) -> dict[str, Any]:
    """EN 12299 mean comfort from floor accelerations [m/s^2] (time axis last).

    With ``x`` and ``y`` (longitudinal, lateral): the standard method
    ``N_MV = 6 sqrt(aXP95^2 + aYP95^2 + aZP95^2)`` (``Wd``, ``Wd``, ``Wb``). With ``z``
    only: the simplified vertical-only ``N_MV,z = 6 aZP95`` (a lower bound). ``a_P95`` is
    the 95th percentile of the consecutive 5-s RMS values after ``start_s`` (over the
    whole record; EN 12299 evaluates one ``N_MV`` per 5 minutes). Also the continuous
    comfort ``C_Cz(t)`` (running 5-s RMS of the Wb-weighted ``z``, every second).
    """
    if (x is None) != (y is None):
        raise GuidewayValueError(
            "x/y", "one given", "the standard method needs both x and y (or neither)"
        )
    t = np.asarray(time_s, dtype=float)
    dt = _uniform_dt(t)

    def p95(sig: npt.ArrayLike, name: str) -> tuple[FloatArray, FloatArray, FloatArray]:
        aw = get_weighting(name).filter_history(np.asarray(sig, dtype=float), 1.0 / dt)
        keep = t >= start_s - 1e-9 * dt
        aw = aw[..., keep]
        n5 = round(5.0 / dt)
        blocks = aw.shape[-1] // n5
        if blocks < 1:
            raise GuidewayValueError("time", float(t[-1]), "needs at least 5 s after start_s")
        b = aw[..., : blocks * n5].reshape(*aw.shape[:-1], blocks, n5)
        rms5 = np.sqrt(np.mean(b**2, axis=-1))
        run = _running_rms(aw**2, dt, 5.0)
        step = max(1, round(1.0 / dt))
        cc = run[..., n5 - 1 :: step]
        return np.percentile(rms5, 95, axis=-1), cc, t[keep][n5 - 1 :: step]

    az, cc_z, t_cc = p95(z, "Wb_EN12299")
    out: dict[str, Any] = {"a_zp95": az, "cc_z": cc_z, "cc_time": t_cc}
    if x is None:
        out["n_mv"] = 6.0 * az
        out["variant"] = "simplified vertical-only (6 aZP95)"
    else:
        assert y is not None
        ax, _, _ = p95(x, "Wd")
        ay, _, _ = p95(y, "Wd")
        out["n_mv"] = 6.0 * np.sqrt(ax**2 + ay**2 + az**2)
        out["variant"] = "standard (6 sqrt(aXP95^2 + aYP95^2 + aZP95^2))"
    return out


def comfort_time_domain(
    acceleration: xr.DataArray,
    *,
    start_s: float = 0.0,
    tau_s: float = 1.0,
    band_hz: tuple[float, float] = (0.5, 80.0),
) -> xr.Dataset:
    """Comfort from an acceleration history (``time`` dim, e.g.
    ``TimeResponse.history["acceleration"]``) for every other coordinate (``point``).

    ``iso2631_wk_rms``, ``iso2631_mtvv`` (tau = ``tau_s``), ``iso2631_vdv``
    [m/s^1.75], ``iso2631_crest_factor``, ``iso2631_label``; ``en12299_nmv_vertical``
    (simplified vertical-only) and its label; ``sperling_wz`` (band method on the
    one-third-octave band RMS of the record's periodogram in ``band_hz``).
    """
    if "time" not in acceleration.dims:
        raise GuidewayValueError("acceleration", acceleration.dims, "needs a 'time' dimension")
    da = acceleration.transpose(..., "time")
    t = np.asarray(da["time"].values, dtype=float)
    other = [d for d in da.dims if d != "time"]
    vals = np.asarray(da.values, dtype=float)
    iso = time_history_metrics(vals, t, "Wk", start_s=start_s, tau_s=tau_s)
    en = en12299_mean_comfort(vals, t, start_s=start_s)
    wb = time_history_metrics(vals, t, "Wb_EN12299", start_s=start_s, tau_s=tau_s)
    dt = _uniform_dt(t)
    keep = t >= start_s - 1e-9 * dt
    seg = vals[..., keep]
    # one-sided periodogram of the whole record: band powers are sums of its lines
    spec = np.fft.rfft(seg - seg.mean(axis=-1, keepdims=True), axis=-1)
    f = np.fft.rfftfreq(seg.shape[-1], dt)
    power = 2.0 * np.abs(spec) ** 2 / seg.shape[-1] ** 2
    bands = third_octave_bands(*band_hz)
    band_rms = [
        np.sqrt(power[..., (f >= lo) & (f < hi)].sum(axis=-1))
        for lo, hi in zip(bands.low_hz.values, bands.high_hz.values, strict=True)
    ]
    wz = sperling_wz(np.stack(band_rms, axis=-1), bands.center_hz.values)
    coords = {k: v for k, v in da.coords.items() if "time" not in v.dims}
    label = np.vectorize(iso2631_comfort_label, otypes=[object])
    ds = xr.Dataset(
        {
            "iso2631_wk_rms": (other, iso["rms"], {"units": "m/s^2"}),
            "iso2631_mtvv": (other, iso["mtvv"], {"units": "m/s^2", "tau_s": tau_s}),
            "iso2631_vdv": (other, iso["vdv"], {"units": "m/s^1.75"}),
            "iso2631_crest_factor": (other, iso["crest_factor"], {"units": "1"}),
            "iso2631_label": (other, label(iso["rms"])),
            "en12299_wb_rms": (other, wb["rms"], {"units": "m/s^2"}),
            "en12299_azp95": (other, en["a_zp95"], {"units": "m/s^2"}),
            "en12299_nmv_vertical": (
                other,
                en["n_mv"],
                {"units": "1", "variant": en["variant"]},
            ),
            "en12299_label": (other, np.vectorize(en12299_label, otypes=[object])(en["n_mv"])),
            "sperling_wz": (other, wz, {"units": "1", "method": "band (periodogram)"}),
        },
        coords=coords,
        attrs={"start_s": float(start_s), "duration_s": float(t[keep][-1] - t[keep][0])},
    )
    return ds
