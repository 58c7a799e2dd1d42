"""The magnet section of ``guideway report`` for a folder written by ``guideway run`` on a
``[magnets]`` scenario (:func:`guideway.io.html_report.magnet_report` renders it).

The folder's ``magnet_summary.csv`` (one row per speed, car and suspension) and
``events.csv`` (``time_s, position_m, car, suspension, event, gap_m``) give:

* **touchdowns** -- every event with its time, position, car, suspension and gap (a run
  stops at its first touchdown, so an event means that run ended there);
* **minimum gap** -- per suspension, where it occurred and how much of the nominal gap
  it used (``(g_0 - g_min) / g_0``);
* **current and voltage** -- the largest coil current and voltage demand (EMS) and the
  mean magnetic drag (EDS);
* **gap exceedance** -- RMS and largest deviation from the nominal gap and the fraction
  of the run with ``|g - g_0|`` above each threshold of ``magnets.gap_thresholds_m``;
* **ride** -- RMS and peak body acceleration.

The tables are computed from the CSV files as written (gaps shown in mm, fractions in
%); a file that lacks a needed column is refused naming the file and the column.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from guideway.errors import InputFileError

__all__ = [
    "EVENT_COLUMNS",
    "MAGNET_SUMMARY",
    "MagnetSection",
    "is_magnet_run",
    "magnet_sections",
    "read_magnet_run",
]

MAGNET_SUMMARY = "magnet_summary.csv"
EVENTS = "events.csv"
#: the columns of ``events.csv`` (``speed_m_per_s`` added for a list of speeds)
EVENT_COLUMNS = ("time_s", "position_m", "car", "suspension", "event", "gap_m")
_SUMMARY_COLUMNS = (
    "speed_m_per_s", "car", "suspension", "type", "nominal_gap_m", "rms_deviation_m",
    "max_deviation_m", "min_gap_m", "time_s", "position_m", "max_current_a",
    "max_abs_voltage_demand_v", "mean_drag_n", "body_acc_rms_g", "body_acc_peak_g",
    "touchdown", "end_time_s",
)  # fmt: skip
_KEY = ["speed [m/s]", "car", "suspension"]


@dataclasses.dataclass(frozen=True)
class MagnetSection:
    """One part of the report: a heading, a sentence, a table (None: none) and which of its
    rows to highlight (touchdowns)."""

    title: str
    note: str
    table: pd.DataFrame | None = None
    highlight: tuple[bool, ...] = ()


def is_magnet_run(folder: str | Path) -> bool:
    """True for a ``guideway run`` folder of a ``[magnets]`` scenario."""
    return (Path(folder) / MAGNET_SUMMARY).is_file()


def _read(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    if not path.is_file():
        raise InputFileError(path.name, str(path), "is missing: a magnet run writes it")
    try:
        frame = pd.read_csv(path)
    except (ValueError, OSError, UnicodeDecodeError) as exc:
        raise InputFileError(path.name, str(path), f"cannot be read as CSV ({exc})") from None
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise InputFileError(
            path.name, str(path), f"lacks the column(s) {', '.join(missing)} of a magnet run"
        )
    return frame


def read_magnet_run(folder: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(summary, events)`` of a magnet run folder, checked for their columns."""
    root = Path(folder)
    summary = _read(root / MAGNET_SUMMARY, _SUMMARY_COLUMNS)
    events = _read(root / EVENTS, EVENT_COLUMNS)
    if summary.empty:
        raise InputFileError(MAGNET_SUMMARY, str(root / MAGNET_SUMMARY), "has no rows")
    return summary, events


def _mm(gap_m: pd.Series) -> pd.Series:
    """Metres -> mm to the nanometre (a contact computed as -5e-18 m reads 0)."""
    return (1e3 * gap_m).round(6) + 0.0


def _key(s: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {"speed [m/s]": s["speed_m_per_s"], "car": s["car"], "suspension": s["suspension"]}
    )


def _touchdowns(events: pd.DataFrame) -> MagnetSection:
    if events.empty:
        return MagnetSection("Touchdowns", "No touchdown: every run reached its end time.")
    table = pd.DataFrame(
        {
            "time [s]": events["time_s"],
            "position [m]": events["position_m"],
            "car": events["car"],
            "suspension": events["suspension"],
            "event": events["event"],
            "gap [mm]": _mm(events["gap_m"]),
        }
    )
    if "speed_m_per_s" in events.columns:
        table.insert(0, "speed [m/s]", events["speed_m_per_s"])
    first = events.sort_values("time_s").iloc[0]
    note = (
        f"{len(events)} touchdown event(s); the first: {first['car']} {first['suspension']} at "
        f"t = {first['time_s']:.4g} s, x = {first['position_m']:.5g} m. A run stops at its "
        "first touchdown: its statistics cover the run up to that time."
    )
    return MagnetSection("Touchdowns", note, table, (True,) * len(table))


def _minimum_gap(s: pd.DataFrame) -> MagnetSection:
    nominal = s["nominal_gap_m"]
    table = _key(s).assign(
        **{
            "type": s["type"],
            "nominal gap [mm]": 1e3 * nominal,
            "minimum gap [mm]": _mm(s["min_gap_m"]),
            "at time [s]": s["time_s"],
            "at position [m]": s["position_m"],
            "nominal gap used [%]": 100.0 * (nominal - s["min_gap_m"]) / nominal,
            "run end [s]": s["end_time_s"],
            "touchdown": s["touchdown"].astype(bool),
        }
    )
    worst = s.iloc[int(np.argmin(s["min_gap_m"].to_numpy()))]
    note = (
        f"Smallest gap {round(1e3 * worst['min_gap_m'], 6) + 0.0:.4g} mm ({worst['car']} "
        f"{worst['suspension']} at {worst['speed_m_per_s']:g} m/s, x = "
        f"{worst['position_m']:.5g} m) of a nominal {1e3 * worst['nominal_gap_m']:.4g} mm."
    )
    return MagnetSection("Minimum gap", note, table, tuple(table["touchdown"]))


def _current_voltage(s: pd.DataFrame) -> MagnetSection:
    coil = s["type"] == "ems"  # an EDS magnet has no controlled coil: its cells stay empty
    table = _key(s).assign(
        **{
            "type": s["type"],
            "largest current [A]": s["max_current_a"].where(coil),
            "largest |voltage demand| [V]": s["max_abs_voltage_demand_v"].where(coil),
            "mean drag [N]": s["mean_drag_n"],
        }
    )
    ems = s[s["type"] == "ems"]
    note = (
        f"EMS: largest coil current {ems['max_current_a'].max():.5g} A, largest voltage "
        f"demand {ems['max_abs_voltage_demand_v'].max():.5g} V (the amplifier's demand "
        "before its limit)."
        if not ems.empty
        else "EDS: no coil control; the drag is the magnetic drag F_lift w / v."
    )
    return MagnetSection("Current and voltage", note, table)


def _exceedance(s: pd.DataFrame) -> MagnetSection:
    table = _key(s).assign(
        **{
            "RMS deviation [mm]": 1e3 * s["rms_deviation_m"],
            "largest deviation [mm]": 1e3 * s["max_deviation_m"],
            "largest deviation / nominal [%]": 100.0 * s["max_deviation_m"] / s["nominal_gap_m"],
        }
    )
    thresholds = [c for c in s.columns if c.startswith("p_exceed_") and c.endswith("_m")]
    for column in thresholds:
        mm = 1e3 * float(column.removeprefix("p_exceed_").removesuffix("_m"))
        table[f"time |g - g0| > {mm:g} mm [%]"] = 100.0 * s[column]
    note = (
        "Deviation of the gap from the nominal gap over each run; the fraction of the run's "
        "time above each threshold (magnets.gap_thresholds_m)."
    )
    return MagnetSection("Gap exceedance against the nominal gap", note, table)


def _ride(s: pd.DataFrame) -> MagnetSection:
    table = _key(s).assign(
        **{"body acceleration RMS [g]": s["body_acc_rms_g"],
           "body acceleration peak [g]": s["body_acc_peak_g"]}
    )  # fmt: skip
    return MagnetSection("Body acceleration", "At each car's centre of gravity.", table)


def magnet_sections(folder: str | Path) -> list[MagnetSection]:
    """The report's sections for a magnet run folder (see the module docstring)."""
    summary, events = read_magnet_run(folder)
    return [
        _touchdowns(events),
        _minimum_gap(summary),
        _current_voltage(summary),
        _exceedance(summary),
        _ride(summary),
    ]
