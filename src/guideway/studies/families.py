"""Design families for the study's figures: ride/gap trade-off [NMI92 Fig. 3.1] and
one-third-octave spectra against the ISO 2631 boundary [NMI92 Fig. 3.2]."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from guideway.metrics.ride import comfort_assessment, third_octave_rms
from guideway.models.parameter_sets import (
    NMI92_GEOMETRIES,
    NMI92_ROUGHNESS,
    NMI92_SPEED_M_PER_S,
    NMI92_STANDARD_GRAVITY,
)
from guideway.models.profiles import RandomRoughness
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.solvers.random import RandomResponseSolver

__all__ = ["FIGURE_3_2_DESIGNS", "third_octave_spectra", "tradeoff_family"]

DAMPING_SWEEP = tuple(float(z) for z in np.round(np.geomspace(0.05, 1.0, 13), 4))


def _family_designs(damping: Sequence[float]) -> list[tuple[str, SuspensionDesign]]:
    out: list[tuple[str, SuspensionDesign]] = []
    for f_s in (0.5, 1.0, 1.5):
        out += [
            (
                f"I relative, f_s={f_s:g} Hz",
                SuspensionDesign(model=SuspensionModel.I, f_s_hz=f_s, zeta_s=z),
            )
            for z in damping
        ]
        out += [
            (
                f"I absolute, f_s={f_s:g} Hz",
                SuspensionDesign(model=SuspensionModel.I, f_s_hz=f_s, zeta_a=z),
            )
            for z in damping
        ]
    for f_u in (1.0, 5.0):
        out += [
            (
                f"II, f_s=0.75, f_u={f_u:g} Hz",
                SuspensionDesign(
                    model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=f_u, zeta_s=z, mass_ratio=0.25
                ),
            )
            for z in damping
        ]
    out += [
        (
            "IV, f_s=0.75, f_u=2.5 Hz, zeta_s=zeta_u=0.25",
            SuspensionDesign(
                model=SuspensionModel.IV,
                f_s_hz=0.75,
                f_u_hz=2.5,
                zeta_s=0.25,
                zeta_u=0.25,
                zeta_a=z,
                mass_ratio=0.25,
            ),
        )
        for z in damping
    ]
    return out


def tradeoff_family(
    *,
    damping: Sequence[float] = DAMPING_SWEEP,
    speed_m_per_s: float = NMI92_SPEED_M_PER_S,
    roughness: RandomRoughness = NMI92_ROUGHNESS,
    standard_gravity: float = NMI92_STANDARD_GRAVITY,
) -> pd.DataFrame:
    """RMS c.g. acceleration [g] and RMS gap [m] of one-dimensional designs whose damping
    ratio is swept (one curve per ``family``), as in [NMI92 Fig. 3.1]."""
    rows = []
    geometry = NMI92_GEOMETRIES[1]
    by_family: dict[object, list[tuple[str, SuspensionDesign]]] = {}
    for fam, design in _family_designs(damping):
        by_family.setdefault(design.topology.structure, []).append((fam, design))
    for items in by_family.values():
        cars = [geometry.car(d) for _, d in items]
        res = RandomResponseSolver().solve(cars, speed_m_per_s=speed_m_per_s, roughness=roughness)
        acc = res.rms.acceleration.isel(point=0).values / standard_gravity
        gap = res.rms.gap.isel(suspension=0).values
        for (fam, d), a, g in zip(items, acc, gap, strict=True):
            rows.append(
                {
                    "family": fam,
                    "model": str(d.model),
                    "f_s_hz": d.f_s_hz,
                    "f_u_hz": d.f_u_hz,
                    "zeta_s": d.zeta_s,
                    "zeta_u": d.zeta_u,
                    "zeta_a": d.zeta_a,
                    "acc_rms_g": float(a),
                    "gap_rms_m": float(g),
                }
            )
    return _labelled(pd.DataFrame(rows), speed_m_per_s, roughness)


def _labelled(frame: pd.DataFrame, speed: float, roughness: RandomRoughness) -> pd.DataFrame:
    """The case in ``frame.attrs`` (figure titles are made from it)."""
    frame.attrs.update(
        vehicle="one-dimensional car",
        speed_m_per_s=float(speed),
        roughness_coefficient_m=float(roughness.roughness_coefficient),
    )
    return frame


FIGURE_3_2_DESIGNS = {
    "Model I, f_s=1 Hz, zeta_a=0.5": SuspensionDesign(
        model=SuspensionModel.I, f_s_hz=1.0, zeta_a=0.5
    ),
    "Model II, f_s=0.75, f_u=5 Hz, zeta_s=0.25": SuspensionDesign(
        model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25
    ),
    "Model IV, f_s=0.75, f_u=2.5 Hz": SuspensionDesign(
        model=SuspensionModel.IV,
        f_s_hz=0.75,
        f_u_hz=2.5,
        zeta_s=0.25,
        zeta_u=0.25,
        zeta_a=0.25,
        mass_ratio=0.25,
    ),
}


def third_octave_spectra(
    designs: dict[str, SuspensionDesign] | None = None,
    *,
    speed_m_per_s: float = NMI92_SPEED_M_PER_S,
    roughness: RandomRoughness = NMI92_ROUGHNESS,
) -> pd.DataFrame:
    """One-third-octave RMS c.g. acceleration [m/s^2] and gap [m] of one-dimensional designs,
    with the ISO 2631 reduced-comfort boundary and the ratio to it [NMI92 Fig. 3.2]."""
    rows = []
    for label, design in (designs or FIGURE_3_2_DESIGNS).items():
        res = RandomResponseSolver().solve(
            NMI92_GEOMETRIES[1].car(design), speed_m_per_s=speed_m_per_s, roughness=roughness
        )
        bands = third_octave_rms(res)
        comfort = comfort_assessment(bands)
        for b in range(bands.sizes["band"]):
            rows.append(
                {
                    "design": label,
                    "nominal_hz": float(bands.nominal_hz[b]),
                    "center_hz": float(bands.center_hz[b]),
                    "acc_rms_m_s2": float(bands.acceleration.isel(band=b, point=0)),
                    "gap_rms_m": float(bands.gap.isel(band=b, suspension=0)),
                    "iso2631_boundary_m_s2": float(comfort.boundary[b]),
                    "ratio_to_boundary": float(comfort.ratio.isel(band=b, point=0)),
                }
            )
    return _labelled(pd.DataFrame(rows), speed_m_per_s, roughness)
