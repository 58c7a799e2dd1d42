"""Figures of the flexible-guideway study [NMI92 §5]; each returns ``(fig, axes)``."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

__all__ = ["plot_pressure_figure", "plot_section_5_3"]


def plot_pressure_figure(frame: pd.DataFrame, *, title: str = "") -> tuple[Figure, Any]:
    """Maximum midspan deflection / y* vs crossing-frequency ratio, one curve per L_p/L_s
    [NMI92 Figs. 5.1, 5.2]."""
    fig, ax = plt.subplots(figsize=(7.0, 4.5), layout="constrained")
    for lp, grp in frame.groupby("lp_over_ls"):
        ax.plot(grp["crossing_frequency_ratio"], grp["max_midspan_deflection_over_ystar"],
                label=f"L_p/L_s = {lp:g}")  # fmt: skip
    ax.set_xlabel("crossing-frequency ratio V_c = (v/L_s)/f*")
    ax.set_ylabel("max midspan deflection / y*")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Travelling pressure load W/L_s, {title}")
    return fig, ax


def plot_section_5_3(frame: pd.DataFrame) -> tuple[Figure, Any]:
    """RMS acceleration front / centre / rear vs y* for every study case [NMI92 §5.3]."""
    groups = list(frame.groupby(["model", "f_u_hz", "span_type", "train_cars"], sort=False))
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.2), sharey=True, layout="constrained")
    columns = ("acc_rms_g_front", "acc_rms_g_center", "acc_rms_g_rear")
    for ax, column, label in zip(axes, columns, ("front", "centre", "rear"), strict=True):
        for (model, f_u, span, cars), grp in groups:
            ax.plot(grp["y_star_cm"], grp[column], marker="o", ms=3,
                    label=f"{model} f_u={f_u:g}, {span}, {cars} car(s)")  # fmt: skip
        ax.axhline(0.04, color="0.4", ls="--", lw=0.8)
        ax.set_xlabel("y* [cm]")
        ax.set_title(f"RMS acceleration, {label}")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("RMS acceleration [g]")
    axes[-1].legend(fontsize=6)
    return fig, axes
