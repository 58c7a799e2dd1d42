"""The built-in reference study: [NMI92] Tables 1.1, 3.1-3.4, 4.1-4.9, §5 (Figs. 5.1, 5.2,
§5.3, Table 5.3) and the [PH] c.g.-offset modes.

Every row of ``guideway/data/cases/table_X_Y.csv`` (the rows the study publishes) is
recomputed from the model; published values shipped in ``guideway/data/published`` are
set beside them with relative errors. Nothing here writes files: :mod:`guideway.io.reference`
does, and :mod:`guideway.plots` draws the figures.

Conventions that reproduce the publication (docs/models.md, established): ``g = 9.80 m/s^2``,
``v = 125 m/s``, ``A = 6.1e-8 m``, band 0.1-80 Hz, equal suspension shares, the geometries of
:mod:`guideway.models.parameter_sets` (Table 3.3 Model IV on the 1.25x car), and for the
Model I front/rear accelerations of Tables 3.3/3.4 the output quirk (``value``) beside the
physically consistent value (``value_consistent``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from importlib import resources

import numpy as np
import numpy.typing as npt
import pandas as pd
import xarray as xr

from guideway.errors import GuidewayValueError
from guideway.models.parameter_sets import (
    NMI92_GEOMETRIES,
    NMI92_ROUGHNESS,
    NMI92_SIX_SUSPENSION,
    NMI92_SPEED_M_PER_S,
    NMI92_STANDARD_GRAVITY,
    NMI92_TABLE_3_3_MODEL_IV,
    NMI92_TWO_SUSPENSION,
    PH_TABLE_1,
    CarGeometry,
)
from guideway.models.span_profiles import CamberProfile, PeriodicProfile, RampProfile, StepProfile
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.models.vehicle import Car
from guideway.solvers.modal import modal_analysis
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponseSolver
from guideway.solvers.results import select_location
from guideway.studies.beyond import comfort_of_study_vehicles, monte_carlo_band
from guideway.studies.families import third_octave_spectra, tradeoff_family
from guideway.studies.flexible import pressure_figure, section_5_3, table_5_3
from guideway.studies.tolerance import tolerable_amplitude

__all__ = [
    "KEY_COLUMNS",
    "PERIODIC_TABLES",
    "PUBLICATION_DISCREPANCIES",
    "RANDOM_TABLES",
    "TOLERANCE_RULES",
    "TOLERANCE_TABLES",
    "PeriodHistory",
    "ReferenceStudyResult",
    "compare_with_published",
    "design_from_row",
    "load_cases",
    "load_published",
    "period_step_history",
    "ph_cg_offset",
    "response_table",
    "run_reference_study",
    "table_1_1",
    "tolerance_rule",
    "tolerance_table",
    "within_tolerance",
]

KEY_COLUMNS = [
    "table", "model", "n_suspensions", "mass_ratio", "zeta_s", "zeta_u", "zeta_a",
    "f_s_hz", "f_u_hz", "input", "position", "quantity",
]  # fmt: skip
RANDOM_TABLES = ("3.1", "3.2", "3.3", "3.4")
PERIODIC_TABLES = ("4.1", "4.2", "4.4", "4.5", "4.7", "4.8")
TOLERANCE_TABLES = {"4.3": "step", "4.6": "ramp", "4.9": "camber"}
#: tables whose Model I point accelerations were printed with the output quirk (docs/models.md §3)
QUIRK_TABLES = ("3.3", "3.4")
#: the study's span-periodic inputs (docs/models.md §4.2): 25 m spans, 1 cm, 1e-3, 1 cm
STUDY_PROFILES: dict[str, PeriodicProfile] = {
    "step": StepProfile(span_length_m=25.0, step_height_m=0.01),
    "ramp": RampProfile(span_length_m=25.0, slope=1e-3),
    "camber": CamberProfile(span_length_m=25.0, camber_m=0.01),
}
#: amplitude unit of Tables 4.3/4.6/4.9 per input: (quantity, SI -> table unit)
_TOLERANCE_UNITS = {
    "step": ("amplitude_cm", 100.0),
    "ramp": ("slope_1e-3", 1000.0),
    "camber": ("amplitude_cm", 100.0),
}
#: tables and files this version of the study computes
AVAILABLE = (
    "1.1", "ph", *RANDOM_TABLES, *PERIODIC_TABLES, *TOLERANCE_TABLES, "5.1", "5.2", "5.3",
    "beyond",
)  # fmt: skip
#: the "beyond the publication" section (guideway.studies.beyond): not a table of [NMI92]
BEYOND = "beyond"
#: the flexible-guideway results: Figs. 5.1, 5.2 and Section 5.3 with Table 5.3
FLEX_TABLES = ("5.1", "5.2", "5.3")

ProgressCallback = Callable[[str, int, int], None]


def _read_package_csv(folder: str, table: str) -> pd.DataFrame | None:
    name = f"table_{table.replace('.', '_')}.csv"
    ref = resources.files("guideway").joinpath("data", folder, name)
    if not ref.is_file():
        return None
    with ref.open("r", encoding="utf-8") as fh:
        return pd.read_csv(fh, dtype=str, keep_default_na=False)


def load_cases(table: str) -> pd.DataFrame:
    """Rows the study computes for ``table`` (key columns as printed strings)."""
    df = _read_package_csv("cases", table)
    if df is None:
        raise GuidewayValueError("table", table, "has no case list in guideway/data/cases")
    return df


def load_published(table: str) -> pd.DataFrame | None:
    """Published values shipped for ``table`` (columns KEY_COLUMNS + value, note), or None."""
    return _read_package_csv("published", table)


def _opt(value: str) -> float | None:
    return None if value in ("", "NA") else float(value)


def design_from_row(row: pd.Series) -> SuspensionDesign:
    """The suspension design of one case row."""
    model = SuspensionModel.parse(row["model"])
    return SuspensionDesign(
        model=model,
        f_s_hz=float(row["f_s_hz"]),
        zeta_s=_opt(row["zeta_s"]) or 0.0,
        zeta_a=_opt(row["zeta_a"]) or 0.0,
        zeta_u=(_opt(row["zeta_u"]) or 0.0) if model.has_magnet_module else 0.0,
        f_u_hz=_opt(row["f_u_hz"]) if model.has_magnet_module else None,
        mass_ratio=_opt(row["mass_ratio"]) if model.has_magnet_module else None,
    )


def geometry_for(table: str, model: SuspensionModel, n_suspensions: int) -> CarGeometry:
    """The car geometry of a table row (docs/models.md §3)."""
    if table == "3.3" and model is SuspensionModel.IV:
        return NMI92_TABLE_3_3_MODEL_IV
    try:
        return NMI92_GEOMETRIES[n_suspensions]
    except KeyError:
        raise GuidewayValueError(
            "n_suspensions", n_suspensions, f"must be one of {sorted(NMI92_GEOMETRIES)}"
        ) from None


_DESIGN_COLUMNS = [
    "model",
    "n_suspensions",
    "mass_ratio",
    "zeta_s",
    "zeta_u",
    "zeta_a",
    "f_s_hz",
    "f_u_hz",
]


def _rms_batch(table: str, input_name: str, batch: list[Car], *, quirk: bool) -> xr.Dataset:
    """RMS results (``design`` dim) of a batch of cars for one table's input."""
    if input_name == "random":
        return (
            RandomResponseSolver(model_i_pitch_quirk=quirk)
            .solve(batch, speed_m_per_s=NMI92_SPEED_M_PER_S, roughness=NMI92_ROUGHNESS)
            .rms
        )
    try:
        profile = STUDY_PROFILES[input_name]
    except KeyError:
        raise GuidewayValueError(
            "input", input_name, f"must be 'random' or one of {sorted(STUDY_PROFILES)}"
        ) from None
    return (
        PeriodicSteadyStateSolver(model_i_pitch_quirk=quirk)
        .solve(batch, profile=profile, speed_m_per_s=NMI92_SPEED_M_PER_S)
        .rms
    )


def response_table(
    table: str,
    *,
    standard_gravity: float = NMI92_STANDARD_GRAVITY,
    progress: ProgressCallback | None = None,
) -> pd.DataFrame:
    """Recompute a response table (3.1-3.4 random roughness, 4.1/4.2/4.4/4.5/4.7/4.8
    span-periodic steps, ramps, camber): one row per case row.

    Columns: the key columns, ``value`` (publication conventions), ``value_consistent``
    (the physically consistent value where it differs, else NaN).
    """
    cases = load_cases(table)
    columns = [*_DESIGN_COLUMNS, "input"]
    row_keys = list(cases[columns].itertuples(index=False, name=None))
    design_index = {key: i for i, key in enumerate(dict.fromkeys(row_keys))}
    designs = pd.DataFrame(list(design_index), columns=columns)
    groups: dict[tuple[str, int, bool, str], list[int]] = {}
    cars = []
    for i in range(len(designs)):
        row = designs.iloc[i]
        design = design_from_row(row)
        model = SuspensionModel.parse(design.model)
        geometry = geometry_for(table, model, int(row["n_suspensions"]))
        cars.append(geometry.car(design))
        key = (
            geometry.name,
            int(row["n_suspensions"]),
            model.has_magnet_module,
            row["input"],
        )
        groups.setdefault(key, []).append(i)
    done = 0
    if progress:
        progress(f"Table {table}", 0, len(designs))
    # design -> (publication, consistent) RMS of its group and its place in that group
    by_design: dict[int, tuple[xr.Dataset, xr.Dataset, int]] = {}
    for (_, n_suspensions, has_module, input_name), idx in groups.items():
        batch = [cars[i] for i in idx]
        consistent = _rms_batch(table, input_name, batch, quirk=False)
        # the output quirk touches only Model I cars with pitch, Tables 3.3/3.4 (docs/models.md §3)
        publication = consistent
        if table in QUIRK_TABLES and not has_module and n_suspensions > 1:
            publication = _rms_batch(table, input_name, batch, quirk=True)
        for j, i in enumerate(idx):
            by_design[i] = (publication, consistent, j)
        done += len(idx)
        if progress:
            progress(f"Table {table}", done, len(designs))
    cells = _TableCells(standard_gravity)
    out = cases.copy()
    val, cons = [], []
    for key, position, quantity in zip(row_keys, cases["position"], cases["quantity"], strict=True):
        rms_p, rms_c, j = by_design[design_index[key]]
        vq = cells.value(rms_p, position, quantity, j)
        vc = cells.value(rms_c, position, quantity, j)
        val.append(vq)
        cons.append(vc if not math.isclose(vq, vc, rel_tol=1e-12, abs_tol=0.0) else np.nan)
    out["value"] = val
    out["value_consistent"] = cons
    return out


class _TableCells:
    """Table cells from batch RMS results, each (result, position, quantity) column looked up
    once: ``value(rms, position, quantity, j)`` is design ``j``'s cell (:func:`_table_value`)."""

    def __init__(self, standard_gravity: float) -> None:
        self._gravity = standard_gravity
        self._columns: dict[tuple[int, str, str], npt.NDArray[np.float64]] = {}

    def value(self, rms: xr.Dataset, position: str, quantity: str, j: int) -> float:
        key = (id(rms), position, quantity)
        column = self._columns.get(key)
        if column is None:
            cell = _table_value(rms, position, quantity, self._gravity, as_array=True)
            column = self._columns[key] = np.asarray(cell, dtype=float)
        return float(column[j])


def tolerance_table(
    table: str,
    *,
    standard_gravity: float = NMI92_STANDARD_GRAVITY,
    acc_limit_g: float = 0.04,
    progress: ProgressCallback | None = None,
) -> pd.DataFrame:
    """[NMI92 Tables 4.3, 4.6, 4.9]: the disturbance that brings the largest RMS acceleration
    along the six-suspension car to ``acc_limit_g``, and the largest RMS gap then.

    Design rows a-d are those of Tables 4.2/4.5/4.8 (mass ratio 0.25, six suspensions).
    """
    input_name = TOLERANCE_TABLES[table]
    cases = load_cases(table)
    columns = ["model", "design", "zeta_s", "zeta_u", "zeta_a", "f_s_hz", "f_u_hz"]
    designs = cases[columns].drop_duplicates().reset_index(drop=True)
    results: dict[tuple[str, ...], dict[str, float]] = {}
    if progress:
        progress(f"Table {table}", 0, len(designs))
    groups: dict[str, list[int]] = {}  # one batched solve per suspension model (structure)
    for i, model_name in enumerate(designs["model"]):
        groups.setdefault(str(model_name), []).append(i)
    amp_quantity, amp_scale = _TOLERANCE_UNITS[input_name]
    done = 0
    for idx in groups.values():
        cars = []
        for i in idx:
            row = designs.iloc[i].copy()
            model = SuspensionModel.parse(row["model"])
            row["mass_ratio"] = "0.25" if model.has_magnet_module else ""
            cars.append(NMI92_SIX_SUSPENSION.car(design_from_row(row)))
        tol = tolerable_amplitude(
            cars,
            profile=STUDY_PROFILES[input_name],
            speed_m_per_s=NMI92_SPEED_M_PER_S,
            acc_limit_g=acc_limit_g,
            standard_gravity=standard_gravity,
        )
        amplitude, gap = tol["amplitude"].to_numpy(), tol["gap_rms_m"].to_numpy()
        for j, i in enumerate(idx):
            results[tuple(str(v) for v in designs.iloc[i][columns])] = {
                amp_quantity: float(amplitude[j]) * amp_scale,
                "gap_rms_cm": float(gap[j]) * 100.0,
            }
        done += len(idx)
        if progress:
            progress(f"Table {table}", done, len(designs))
    out = cases.copy()
    keys = cases[columns].astype(str).itertuples(index=False, name=None)
    out["value"] = [results[key][q] for key, q in zip(keys, cases["quantity"], strict=True)]
    out["value_consistent"] = np.nan
    return out


def _table_value(
    rms: xr.Dataset,
    position: str,
    quantity: str,
    standard_gravity: float,
    *,
    as_array: bool = False,
) -> float | npt.NDArray[np.float64]:
    """A table cell from an RMS result: ``acc_rms_g`` at a point, ``gap_rms_m`` at a suspension
    (``center`` of a one-dimensional car is its only suspension); ``as_array``: the cells of
    every design of a batch result."""
    if quantity == "acc_rms_g":
        cell = select_location(rms, "acceleration", position).to_numpy() / standard_gravity
    elif quantity == "gap_rms_m":
        cell = select_location(rms, "gap", "s1" if position == "center" else position).to_numpy()
    else:
        raise GuidewayValueError("quantity", quantity, "must be 'acc_rms_g' or 'gap_rms_m'")
    return np.asarray(cell, dtype=float) if as_array else float(cell)


def table_1_1(
    *,
    amplitude_m: float = 0.01,
    speed_m_per_s: float = NMI92_SPEED_M_PER_S,
    wavelengths_m: Sequence[float] = (5.0, 10.0, 20.0, 40.0, 80.0),
    standard_gravity: float = NMI92_STANDARD_GRAVITY,
    rms_limit_g: float = 0.04,
) -> pd.DataFrame:
    """[NMI92 Table 1.1]: a sinusoidal guideway of amplitude ``h`` passed at speed ``v``.

    ``f = v/lambda``, guideway acceleration amplitude ``(2 pi f)^2 h`` (in g), and the
    transmissibility that keeps the car at ``rms_limit_g``: ``rms_limit sqrt(2) / amplitude``.
    """
    lam = np.asarray(wavelengths_m, dtype=float)
    f = speed_m_per_s / lam
    acc_g = (2 * np.pi * f) ** 2 * amplitude_m / standard_gravity
    return pd.DataFrame(
        {
            "wavelength_m": lam,
            "frequency_hz": f,
            "acceleration_amplitude_g": acc_g,
            "transmissibility_for_0_04g_rms": rms_limit_g * math.sqrt(2.0) / acc_g,
        }
    )


def ph_cg_offset(
    r2_values: Iterable[float] = (0.5, 1.0, 2.0),
    etas: Iterable[float] = (-0.2, -0.1, 0.0, 0.1, 0.2),
) -> pd.DataFrame:
    """Heave and pitch modes of the [PH Table 1] car versus c.g. offset ``eta`` [PH 21]."""
    rows = []
    for r2 in r2_values:
        for eta in etas:
            modes = modal_analysis(PH_TABLE_1.car(r2=r2, eta=eta))
            heave = int(np.argmax(modes.heave_participation.values))
            pitch = (
                1 - heave
                if modes.sizes["mode"] == 2
                else int(np.argmax(modes.pitch_participation.values))
            )
            rows.append(
                {
                    "r2": r2,
                    "eta": eta,
                    "heave_frequency_hz": float(modes.natural_frequency_hz[heave]),
                    "pitch_frequency_hz": float(modes.natural_frequency_hz[pitch]),
                    "heave_damping_ratio": float(modes.damping_ratio[heave]),
                    "pitch_damping_ratio": float(modes.damping_ratio[pitch]),
                }
            )
    return pd.DataFrame(rows)


def printed_unit(value: str) -> float:
    """One unit of the last printed digit of ``value`` (``"0.0098"`` -> 1e-4)."""
    text = value.strip()
    if "e" in text.lower():
        mant, _, exp = text.lower().partition("e")
        return printed_unit(mant) * 10.0 ** int(exp)
    decimals = len(text.partition(".")[2]) if "." in text else 0
    return 10.0**-decimals


#: Acceptance tolerance of the published values, per table (docs/validation.md, issues #2
#: and #3): the random-roughness tables to one unit of the printed last digit; the
#: span-periodic tables to 2 % (or one printed unit where the printed digits alone exceed 2 %),
#: their gaps, printed with one or two significant digits, to one printed unit.
TOLERANCE_RULES = {
    "random": "one unit of the printed last digit",
    "periodic": "2 % or one printed unit; gaps one printed unit",
}

_LIGHT_DESIGN = (
    "Model II zeta_s 0.1, f_s = f_u = 1 Hz: the lightest-damped design of the study "
    "(a mode at 0.73 Hz with damping ratio 0.036)"
)
#: Printed values the model does not reproduce, with the evidence (docs/validation.md).
#: Keys are the KEY_COLUMNS strings of the case files. Annotations only: they change no
#: computed value, and a test checks that exactly these rows fall outside the tolerance.
PUBLICATION_DISCREPANCIES: dict[tuple[str, ...], str] = {
    ("3.1", "II", "1", "0.25", "0.1", "0", "0", "1", "1", "random", "center", "acc_rms_g"): (
        f"{_LIGHT_DESIGN}; printed 0.0358 is 2.5 % below the integral, which independent "
        "adaptive quadrature of the printed transfer functions confirms to 1e-7"
    ),
    ("3.1", "II", "1", "0.25", "0.1", "0", "0", "1", "1", "random", "center", "gap_rms_m"): (
        f"{_LIGHT_DESIGN}; printed 0.0077 is 3 % below the integral (quadrature confirms it)"
    ),
    ("3.3", "I", "2", "", "0", "", "0.5", "1", "", "random", "rear", "gap_rms_m"): (
        "printed 0.0045 repeats the front value; every neighbouring row has rear > front "
        "(a transcription slip in the publication)"
    ),
    **{
        ("4.7", "II", "2", "0.25", "0.1", "0", "0", "1", "1", "camber", pos, "acc_rms_g"): (
            f"{_LIGHT_DESIGN}; printed {printed} vs the exact steady state (confirmed by a "
            "150 s time integration): higher values, as an unsettled start-up transient "
            "(time constant 6 s) would leave"
        )
        for pos, printed in (("front", "0.0076"), ("center", "0.0034"), ("rear", "0.0070"))
    },
}


def tolerance_rule(table: str) -> str:
    """The acceptance tolerance of ``table``'s published values (``TOLERANCE_RULES``)."""
    return TOLERANCE_RULES["random" if table in RANDOM_TABLES else "periodic"]


def within_tolerance(table: str, quantity: str, value: float, printed: str) -> bool:
    """Whether a computed ``value`` reproduces the ``printed`` string under ``table``'s rule."""
    p, unit = float(printed), printed_unit(printed)
    within_digit = abs(value - p) <= unit * (1 + 1e-9)
    if table in RANDOM_TABLES or quantity != "acc_rms_g":
        return within_digit
    return within_digit or (p != 0.0 and abs(value / p - 1.0) <= 0.02)


def compare_with_published(computed: pd.DataFrame, table: str) -> pd.DataFrame:
    """Add ``published``, ``relative_error``, ``within_printed_digit``, ``within_tolerance``
    (:func:`within_tolerance`) and ``discrepancy_note`` (``PUBLICATION_DISCREPANCIES``) to
    ``computed``."""
    published = load_published(table)
    out = computed.copy()
    out["published"] = np.nan
    out["relative_error"] = np.nan
    out["within_printed_digit"] = pd.array([pd.NA] * len(out), dtype="boolean")
    out["within_tolerance"] = pd.array([pd.NA] * len(out), dtype="boolean")
    out["discrepancy_note"] = ""
    if published is None:
        return out
    keys = [c for c in published.columns if c not in ("value", "note")]
    lookup = {tuple(r[keys]): r["value"] for _, r in published.iterrows()}
    for i, row in out.iterrows():
        key = tuple(row[keys])
        printed = lookup.get(key)
        if printed is None:
            continue
        p = float(printed)
        out.loc[i, "published"] = p
        out.loc[i, "relative_error"] = (row["value"] - p) / p if p else np.nan
        out.loc[i, "within_printed_digit"] = abs(row["value"] - p) <= printed_unit(printed) * (
            1 + 1e-9
        )
        out.loc[i, "within_tolerance"] = within_tolerance(
            table, str(row["quantity"]), float(row["value"]), printed
        )
        out.loc[i, "discrepancy_note"] = PUBLICATION_DISCREPANCIES.get(key, "")
    return out


def agreement_summary(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Per table: rows, rows with a published value, median/max |relative error|, share
    within one unit of the printed digit, the tolerance rule and the share within it, and
    how many rows outside it are documented publication discrepancies."""
    rows = []
    for name, df in tables.items():
        if "published" not in df:
            continue
        have = df[df["published"].notna()]
        err = have["relative_error"].abs()
        n = len(have)
        outside = have[~have["within_tolerance"].astype(bool)] if n else have
        rows.append(
            {
                "table": name,
                "rows": len(df),
                "published_rows": n,
                "median_abs_relative_error": float(err.median()) if n else np.nan,
                "max_abs_relative_error": float(err.max()) if n else np.nan,
                "share_within_printed_digit": float(
                    have["within_printed_digit"].astype(bool).mean()
                )
                if n
                else np.nan,
                "tolerance": tolerance_rule(name) if n else "",
                "share_within_tolerance": float(have["within_tolerance"].astype(bool).mean())
                if n
                else np.nan,
                "outside_tolerance": len(outside),
                "documented_discrepancies": int((outside["discrepancy_note"] != "").sum()),
            }
        )
    return pd.DataFrame(rows)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReferenceStudyResult:
    """Tables of the reference study (DataFrames keyed by table name) and the summary."""

    tables: dict[str, pd.DataFrame]
    table_1_1: pd.DataFrame
    ph_cg_offset: pd.DataFrame
    summary: pd.DataFrame
    standard_gravity: float
    tradeoff: pd.DataFrame
    spectra: pd.DataFrame
    flexible: dict[str, pd.DataFrame] = dataclasses.field(default_factory=dict)


def parse_only(only: str | Sequence[str] | None) -> tuple[str, ...]:
    """Tables named by ``--only`` (``"3.1,3.3"``), checked against what the study knows."""
    if only is None:
        return (*RANDOM_TABLES, *PERIODIC_TABLES, *TOLERANCE_TABLES, *FLEX_TABLES, BEYOND)
    items = [s.strip() for s in (only.split(",") if isinstance(only, str) else only) if s.strip()]
    known = set(AVAILABLE)
    if not items:
        raise GuidewayValueError(
            "--only", only, f"names no table; give one or more of: {', '.join(sorted(known))}"
        )
    for item in items:
        if item not in known:
            raise GuidewayValueError(
                "only", item, f"must be a table of the study: {', '.join(sorted(known))}"
            )
    return tuple(items)


def _compared_table(
    table: str, standard_gravity: float, progress: ProgressCallback | None
) -> pd.DataFrame:
    """One rigid-guideway table (3.x, 4.x) computed and set beside the published values."""
    compute = tolerance_table if table in TOLERANCE_TABLES else response_table
    return compare_with_published(
        compute(table, standard_gravity=standard_gravity, progress=progress), table
    )


def run_reference_study(
    *,
    only: str | Sequence[str] | None = None,
    standard_gravity: float = NMI92_STANDARD_GRAVITY,
    progress: ProgressCallback | None = None,
    finished: Mapping[str, pd.DataFrame] | None = None,
    on_result: Callable[[str, pd.DataFrame], None] | None = None,
) -> ReferenceStudyResult:
    """Recompute the study. ``only`` restricts the tables (Table 1.1 and the [PH] c.g. file
    are always computed: they are cheap).

    Results are keyed ``"3.1"``, ..., ``"4.9"`` (tables) and ``"fig_5_1"``, ``"fig_5_2"``,
    ``"section_5_3"``, ``"table_5_3"`` (flexible guideway), ``"beyond_comfort"`` and
    ``"beyond_monte_carlo"`` (``only="beyond"``: today's comfort standards and a Monte Carlo
    band, beyond the publication; :mod:`guideway.studies.beyond`). ``on_result(key, frame)`` is
    called as each one finishes, so a caller can save it at once (an interrupted run then
    loses nothing finished); ``finished`` holds results of an earlier run to reuse instead
    of recomputing (the caller vouches that they come from the same toolkit version).
    """
    wanted = parse_only(only)
    reuse = dict(finished or {})

    def obtain(key: str, compute: Callable[[], pd.DataFrame]) -> pd.DataFrame:
        if key in reuse:
            return reuse[key]
        frame = compute()
        if on_result is not None:
            on_result(key, frame)
        return frame

    tables: dict[str, pd.DataFrame] = {}
    flexible: dict[str, pd.DataFrame] = {}
    for t in wanted:
        if t == "5.1":
            flexible["fig_5_1"] = obtain(
                "fig_5_1", lambda: pressure_figure("single", progress=progress)
            )
        elif t == "5.2":
            flexible["fig_5_2"] = obtain(
                "fig_5_2", lambda: pressure_figure("double", progress=progress)
            )
        elif t == "5.3":
            flexible["section_5_3"] = obtain("section_5_3", lambda: section_5_3(progress=progress))
            flexible["table_5_3"] = obtain("table_5_3", lambda: table_5_3(progress=progress))
        elif t == BEYOND:  # clearly marked in the report: not a result of the publication
            flexible["beyond_comfort"] = obtain(
                "beyond_comfort", lambda: comfort_of_study_vehicles(progress=progress)
            )
            flexible["beyond_monte_carlo"] = obtain(
                "beyond_monte_carlo", lambda: monte_carlo_band(progress=progress)
            )
        if t in RANDOM_TABLES or t in PERIODIC_TABLES or t in TOLERANCE_TABLES:
            tables[t] = obtain(t, functools.partial(_compared_table, t, standard_gravity, progress))
    return ReferenceStudyResult(
        tables=tables,
        table_1_1=table_1_1(standard_gravity=standard_gravity),
        ph_cg_offset=ph_cg_offset(),
        summary=agreement_summary(tables),
        standard_gravity=standard_gravity,
        tradeoff=tradeoff_family(standard_gravity=standard_gravity),
        spectra=third_octave_spectra(),
        flexible=flexible,
    )


@dataclasses.dataclass(frozen=True)
class PeriodHistory:
    """One steady-state period of a car on a span-periodic profile, ready to draw."""

    history: xr.Dataset
    profile: PeriodicProfile
    title: str


def period_step_history() -> PeriodHistory:
    """One period of a two-suspension Model II car (f_s 0.75 Hz, f_u 5 Hz, zeta_s 0.25,
    mass ratio 0.25) on the study's 1 cm span steps at 125 m/s (periodic steady state,
    :class:`~guideway.solvers.periodic.PeriodicSteadyStateSolver`): the data of the
    report's ``fig_4_period_step.png``."""
    design = SuspensionDesign(
        model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25
    )
    profile = STUDY_PROFILES["step"]
    steady = PeriodicSteadyStateSolver().solve(
        NMI92_TWO_SUSPENSION.car(design), profile=profile, speed_m_per_s=125.0
    )
    return PeriodHistory(
        history=steady.time_history().history,
        profile=profile,
        title="Model II (f_s 0.75, f_u 5 Hz, zeta_s 0.25), 1 cm span steps, 125 m/s",
    )
