"""A research-grade reference implementation of the rigid-guideway tables (3.1-3.4, 4.1-4.9),
for ``bench_reference.py``.

What a careful researcher would write with numpy, independent of guideway's solvers: the
model matrices ``M, C, K, K_g, C_g`` and output rows come from
``guideway.models.equations.assemble`` (the physics being reproduced), and the case rows,
designs and car geometries from ``guideway.studies.reference`` (the tables' inputs);
everything else is here:

* frequency responses by a dense complex solve ``(K - w^2 M + j w C) X = (K_g + j w C_g) U``
  with the suspension inputs ``U_i = psi_i exp(j w X_i / v)`` (pads ``psi = sinc``),
  vectorised over designs and frequencies;
* random tables: the band mean square ``int |H|^2 A v / f^2 df`` over 0.1-80 Hz by composite
  Simpson on 12,001 log-spaced frequencies (no adaptivity, no closed form);
* span-periodic tables: exact periodic sums ``|Y_0|^2 + 2 sum_k |Y_k|^2`` over 8,192
  harmonics with the profiles' Fourier coefficients derived here (square wave, triangle
  wave, parabolic camber), the Dirac part of the accelerations at a step excluded as the
  study does (point contacts; docs/models.md §4.2), and the ``C/k^2`` tail of the sum
  added (``C`` from the last octave);
* tolerance tables 4.3/4.6/4.9: by linearity, the amplitude that brings the largest RMS
  acceleration along the six-suspension car to 0.04 g, ``a_0 0.04 g / max RMS acc``, and the
  largest RMS gap at that amplitude.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from guideway.models.equations import LinearModel, assemble
from guideway.models.parameter_sets import NMI92_SIX_SUSPENSION
from guideway.models.suspension import SuspensionModel
from guideway.studies.reference import (
    QUIRK_TABLES,
    TOLERANCE_TABLES,
    design_from_row,
    geometry_for,
    load_cases,
)

SPEED = 125.0  # m/s, the study's speed
ROUGHNESS_A = 6.1e-8  # m, A of S = A v / f^2 (docs/models.md §4.1)
G = 9.8  # m/s^2, the standard gravity of the study's tables
SPAN = 25.0  # m
STEP, SLOPE, CAMBER = 0.01, 1e-3, 0.01
N_FREQUENCIES = 12_001
N_HARMONICS = 8192
ACC_LIMIT_G = 0.04
#: reference amplitude a_0 of each input and its table unit per SI unit
AMPLITUDES = {"step": (STEP, 100.0), "ramp": (SLOPE, 1000.0), "camber": (CAMBER, 100.0)}
DESIGN_COLUMNS = ["model", "n_suspensions", "mass_ratio", "zeta_s", "zeta_u", "zeta_a",
                  "f_s_hz", "f_u_hz", "input"]  # fmt: skip


def responses(model: LinearModel, f: np.ndarray, v: float, chunk: int = 1024) -> np.ndarray:
    """``H`` (B, F, p): every output per unit guideway elevation at frequencies ``f`` [Hz]."""
    out = np.empty((model.batch_size, f.size, len(model.outputs)), dtype=complex)
    x, pads = model.input_positions_m, model.pad_lengths_m
    for start in range(0, f.size, chunk):
        w = 2 * np.pi * f[start : start + chunk]
        u = np.exp(1j * np.outer(w, x) / v) * np.sinc(np.outer(f[start : start + chunk], pads) / v)
        jw = (1j * w)[None, :, None, None]
        z = model.stiffness[:, None] + jw * model.damping[:, None] + jw**2 * model.mass[:, None]
        rhs = model.input_stiffness[:, None] + jw * model.input_damping[:, None]
        r = rhs @ u[None, :, :, None]
        q = np.linalg.solve(z, r)[..., 0]  # (B, F, n)
        y = model.y_q[:, None] + jw * model.y_v[:, None] + jw**2 * model.y_a[:, None]
        direct = (model.w_u[None] + (1j * w)[:, None, None] * model.w_v[None]) @ u[:, :, None]
        out[:, start : start + chunk] = (y @ q[..., None])[..., 0] + direct[None, :, :, 0]
    return out


def random_mean_squares(model: LinearModel) -> np.ndarray:
    """(B, p) band mean squares over 0.1-80 Hz, composite Simpson on a log grid."""
    s = np.linspace(np.log(0.1), np.log(80.0), N_FREQUENCIES)  # f = e^s, df = f ds
    f = np.exp(s)
    psd_df = ROUGHNESS_A * SPEED / f**2 * f  # S(f) df/ds
    integrand = np.abs(responses(model, f, SPEED)) ** 2 * psd_df[None, :, None]
    h = s[1] - s[0]
    weights = np.ones(N_FREQUENCIES)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    return np.einsum("f,bfp->bp", weights * h / 3.0, integrand)


def _piecewise_constant(levels: list[float], length: float, k: np.ndarray) -> np.ndarray:
    """Fourier coefficients ``(1/P) int z e^{-j 2 pi k x / P} dx`` of levels on spans."""
    period = length * len(levels)
    out = np.zeros(k.shape, dtype=complex)
    nz = k != 0
    for i, level in enumerate(levels):
        a = 2j * np.pi * k[nz] * i * length / period
        b = 2j * np.pi * k[nz] * (i + 1) * length / period
        out[nz] += level * (np.exp(-a) - np.exp(-b)) / (2j * np.pi * k[nz])
    out[~nz] = np.mean(levels)
    return out


def profile_terms(name: str, k: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Period [m], Fourier coefficients ``c_k`` and those of the jump train ``d_k``."""
    if name == "step":  # +h/2 on [0, L), -h/2 on [L, 2L): jumps +h at 0, -h at L
        period = 2 * SPAN
        c = _piecewise_constant([STEP / 2, -STEP / 2], SPAN, k)
        d = (STEP - STEP * np.exp(-2j * np.pi * k * SPAN / period)) / period
        return period, c, d
    if name == "ramp":  # piers at +-slope L / 2: slopes -slope, +slope
        period = 2 * SPAN
        c = _piecewise_constant([-SLOPE, SLOPE], SPAN, k)  # of z'
        nz = k != 0
        c[nz] = c[nz] / (2j * np.pi * k[nz] / period)
        c[~nz] = 0.0
        return period, c, np.zeros(k.shape, dtype=complex)
    if name == "camber":  # 4 h xi (1 - xi): 2h/3 - sum 4h/(pi k)^2 cos(2 pi k xi)
        c = np.where(k == 0, 2 * CAMBER / 3, -2 * CAMBER / (np.pi**2 * np.maximum(k, 1) ** 2))
        return SPAN, c.astype(complex), np.zeros(k.shape, dtype=complex)
    raise ValueError(name)


def periodic_mean_squares(model: LinearModel, name: str) -> np.ndarray:
    """(B, p) mean squares over a period: the harmonic sum plus its ``C/k^2`` tail."""
    k = np.arange(N_HARMONICS + 1)
    period, c, d = profile_terms(name, k)
    f = k * SPEED / period
    y = c[None, :, None] * responses(model, f, SPEED)
    if np.any(d):  # the Dirac part of the accelerations at a step (point contacts only)
        gain = model.y_a @ np.linalg.solve(model.mass, model.input_damping) + model.w_v[None]
        point = model.pad_lengths_m == 0.0
        u = np.exp(2j * np.pi * np.outer(f, model.input_positions_m) / SPEED) * point[None]
        y = y - np.einsum("bpm,km->bkp", gain, SPEED * d[:, None] * u)
    power = np.abs(y) ** 2
    last = k[N_HARMONICS // 2 + 1 :]
    c_tail = (last[None, :, None] ** 2 * power[:, N_HARMONICS // 2 + 1 :]).mean(axis=1)
    tail = 2 * c_tail / (N_HARMONICS + 0.5)  # sum_{k > K} 1/k^2 ~ 1/(K + 1/2)
    return power[:, 0] + 2 * power[:, 1:].sum(axis=1) + tail


def _value(model: LinearModel, ms: np.ndarray, position: str, quantity: str) -> float:
    labels = [(o.quantity, o.location) for o in model.outputs]
    want = "acceleration" if quantity == "acc_rms_g" else "gap"
    if quantity == "gap_rms_m" and position == "center":
        position = "s1"
    if position in ("front", "rear"):
        points = [loc for q, loc in labels if q == want and loc.startswith("s")]
        position = points[0] if position == "front" else points[-1]
    i = labels.index((want, position))
    return float(np.sqrt(ms[i]) / (G if quantity == "acc_rms_g" else 1.0))


def reference_table(table: str) -> pd.DataFrame:
    """The table's case rows with ``value`` computed by this module (publication conventions)."""
    cases = load_cases(table)
    designs = cases[DESIGN_COLUMNS].drop_duplicates().reset_index(drop=True)
    groups: dict[tuple[str, int, bool, str], list[int]] = {}
    cars = []
    for i in range(len(designs)):
        row = designs.iloc[i]
        design = design_from_row(row)
        model = SuspensionModel.parse(design.model)
        geometry = geometry_for(table, model, int(row["n_suspensions"]))
        cars.append(geometry.car(design))
        key = (geometry.name, int(row["n_suspensions"]), model.has_magnet_module, row["input"])
        groups.setdefault(key, []).append(i)
    results = {}
    for (_, n_susp, module, name), idx in groups.items():
        quirk = table in QUIRK_TABLES and not module and n_susp > 1
        model = assemble([cars[i] for i in idx], model_i_pitch_quirk=quirk)
        ms = random_mean_squares(model) if name == "random" else periodic_mean_squares(model, name)
        for j, i in enumerate(idx):
            results[tuple(designs.loc[i])] = (model, ms[j])
    out = cases.copy()
    out["value"] = [
        _value(*results[tuple(r[DESIGN_COLUMNS])], r["position"], r["quantity"])
        for _, r in cases.iterrows()
    ]
    return out


def reference_tolerance_table(table: str) -> pd.DataFrame:
    """Tables 4.3/4.6/4.9: tolerable amplitude [table unit] and the largest RMS gap [cm]
    there, for the six-suspension car (mass ratio 0.25 with a magnet module)."""
    name = TOLERANCE_TABLES[table]
    cases = load_cases(table)
    columns = ["model", "design", "zeta_s", "zeta_u", "zeta_a", "f_s_hz", "f_u_hz"]
    designs = cases[columns].drop_duplicates().reset_index(drop=True)
    groups: dict[str, list[int]] = {}
    cars = []
    for i in range(len(designs)):
        row = designs.iloc[i].copy()
        module = SuspensionModel.parse(row["model"]).has_magnet_module
        row["mass_ratio"] = "0.25" if module else ""
        cars.append(NMI92_SIX_SUSPENSION.car(design_from_row(row)))
        groups.setdefault(row["model"], []).append(i)
    a0, unit = AMPLITUDES[name]
    results = {}
    for idx in groups.values():
        model = assemble([cars[i] for i in idx])
        rms = np.sqrt(periodic_mean_squares(model, name))
        acc = [i for i, o in enumerate(model.outputs) if o.quantity == "acceleration"]
        gap = [i for i, o in enumerate(model.outputs) if o.quantity == "gap"]
        scale = ACC_LIMIT_G * G / rms[:, acc].max(axis=1)
        for j, i in enumerate(idx):
            results[tuple(designs.loc[i])] = {
                "amplitude_cm": a0 * scale[j] * unit,
                "slope_1e-3": a0 * scale[j] * unit,
                "gap_rms_cm": rms[j, gap].max() * scale[j] * 100.0,
            }
    out = cases.copy()
    out["value"] = [results[tuple(r[columns])][r["quantity"]] for _, r in cases.iterrows()]
    return out
