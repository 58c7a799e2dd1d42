"""Figures of magnet runs: gaps, currents and body acceleration along the run, with the
touchdown marked; the nonlinear-vs-linear difference against irregularity amplitude. Each
function returns ``(fig, axes)``."""

from __future__ import annotations

from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from guideway.plots.figures import subplots
from guideway.solvers.magnet_time_domain import MagnetRun

__all__ = ["plot_amplitude_accuracy", "plot_gaps"]


def plot_gaps(
    run: MagnetRun, *, title: str | None = None, standard_gravity: float = 9.81
) -> tuple[Figure, Any]:
    """Gap of every suspension (with its nominal gap and the touchdown, if any), coil
    current (EMS) and body acceleration against the train position."""
    ds = run.result
    fig, axes = subplots(3, 1, figsize=(9.0, 8.0), sharex=True, layout="constrained")
    x = ds["position_m"].values
    for s in ds["suspension"].values:
        axes[0].plot(x, ds["gap_m"].sel(suspension=s).values * 1000.0, lw=1, label=str(s))
        axes[1].plot(x, ds["current_a"].sel(suspension=s).values, lw=1, label=str(s))
    for g0 in set(ds["nominal_gap_m"].values.tolist()):
        axes[0].axhline(g0 * 1000.0, color="0.5", ls="--", lw=0.8)
    for rec in run.events.to_dict(orient="records"):
        axes[0].plot([rec["position_m"]], [rec["gap_m"] * 1000.0], "rx", ms=9)
        axes[0].annotate(f"touchdown {rec['car']} {rec['suspension']}", (rec["position_m"], 0.0),
                         color="r", fontsize=8)  # fmt: skip
    axes[0].set_ylabel("gap [mm]")
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axes[1].set_ylabel("coil current [A]")
    for c in ds["car"].values:
        acc = ds["body_acceleration_m_s2"].sel(car=c).values / standard_gravity
        axes[2].plot(x, acc, lw=1, label=str(c))
    axes[2].set_ylabel("body acceleration [g]")
    axes[2].set_xlabel("train position x = v t [m]")
    if title:
        fig.suptitle(title)
    return fig, axes


def plot_amplitude_accuracy(frame: pd.DataFrame, *, title: str | None = None) -> tuple[Figure, Any]:
    """Relative RMS difference nonlinear vs linearised (``difference``) against the
    irregularity amplitude (``amplitude_m``), one line per ``design``, with the 1 % and
    10 % marks."""
    fig, ax = subplots(1, 1, figsize=(7.0, 4.5), layout="constrained")
    for name, part in frame.groupby("design", sort=False):
        part = part.sort_values("amplitude_m")
        ax.loglog(part["amplitude_m"] * 1000.0, part["difference"] * 100.0, "o-", label=str(name))
    for level in (1.0, 10.0):
        ax.axhline(level, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("irregularity amplitude [mm]")
    ax.set_ylabel("nonlinear vs linearised, RMS body acc. [%]")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return fig, ax
