"""Validation against [NMI92] Tables 4.1, 4.4 and 4.7 (Model II, two suspensions; step,
ramp and camber at 125 m/s on 25 m spans).

Tolerance (issue #3): median relative error <= 0.5 % per table, and every value within 2 %
-- or, where the printed value carries so few digits that rounding alone exceeds 2 %
(``0.0019``), within one unit of its last digit; gaps (printed to one or two significant
digits) within one unit of the last digit.

Three printed accelerations of Table 4.7 are not reproduced, all of one design: Model II with
``zeta_s = 0.1, f_s = f_u = 1 Hz``, the lightest-damped design of the study (a mode at
0.73 Hz with damping ratio 0.036, also the outlier of Table 3.1). An independent long time
integration (exact discretisation, 150 s) reaches the toolkit's steady state to 1e-4, so
the difference lies in the publication (an unsettled transient would explain printed values
that are *higher*, as these are).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from guideway.models.parameter_sets import NMI92_GEOMETRIES
from guideway.models.span_profiles import CamberProfile
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.time_domain import TimeDomainSolver
from guideway.studies.reference import (
    KEY_COLUMNS,
    PUBLICATION_DISCREPANCIES,
    compare_with_published,
    load_published,
    printed_unit,
    response_table,
)

KNOWN_DISCREPANCIES = {
    ("4.7", "0.1", "1", "1", "front", "acc_rms_g"): "printed 0.0076, steady state 0.00744",
    ("4.7", "0.1", "1", "1", "center", "acc_rms_g"): "printed 0.0034, steady state 0.00301",
    ("4.7", "0.1", "1", "1", "rear", "acc_rms_g"): "printed 0.0070, steady state 0.00685",
}


def _key(row: pd.Series) -> tuple[str, ...]:
    return (
        row["table"],
        row["zeta_s"],
        row["f_s_hz"],
        row["f_u_hz"],
        row["position"],
        row["quantity"],
    )


def _full_key(row: pd.Series) -> tuple[str, ...]:
    cols = [
        "model",
        "mass_ratio",
        "zeta_s",
        "zeta_u",
        "zeta_a",
        "f_s_hz",
        "f_u_hz",
        "position",
        "quantity",
    ]
    return tuple(row[c] for c in cols)


@pytest.fixture(scope="module", params=["4.1", "4.4", "4.7"])
def table(request: pytest.FixtureRequest) -> tuple[str, pd.DataFrame, pd.DataFrame]:
    computed = response_table(request.param)
    published = load_published(request.param)
    assert published is not None
    return request.param, computed, published


def test_median_relative_error_is_at_most_half_a_percent(table):
    name, computed, published = table
    values = {_full_key(r): r["value"] for _, r in computed.iterrows()}
    errors = [abs(values[_full_key(r)] / float(r["value"]) - 1) for _, r in published.iterrows()]
    assert len(errors) == 80
    assert np.median(errors) <= 0.005, name


def test_every_value_within_two_percent_or_one_printed_unit(table):
    _, computed, published = table
    values = {_full_key(r): r["value"] for _, r in computed.iterrows()}
    failures = []
    for _, r in published.iterrows():
        got, text = values[_full_key(r)], r["value"]
        want, unit = float(text), printed_unit(text)
        if r["quantity"] == "gap_rms_m":
            ok = abs(got - want) <= unit * (1 + 1e-9)
        else:
            ok = abs(got / want - 1) <= 0.02 or abs(got - want) <= unit * (1 + 1e-9)
        if _key(r) in KNOWN_DISCREPANCIES:
            assert not ok, f"{_key(r)} now agrees: remove it from KNOWN_DISCREPANCIES"
            continue
        if not ok:
            failures.append((_key(r), got, text))
    assert not failures, failures


def test_the_report_annotates_exactly_the_known_discrepancies(table):
    """``compare_with_published`` (the report's tolerance and annotations) agrees with this
    module's independent check of the issue #3 tolerance."""
    name, computed, _ = table
    compared = compare_with_published(computed, name)
    have = compared[compared["published"].notna()]
    off = have[~have["within_tolerance"].astype(bool)]
    assert {_key(r) for _, r in off.iterrows()} == {k for k in KNOWN_DISCREPANCIES if k[0] == name}
    assert (off["discrepancy_note"] != "").all()
    assert {tuple(r[KEY_COLUMNS]) for _, r in off.iterrows()} == {
        k for k in PUBLICATION_DISCREPANCIES if k[0] == name
    }


def test_the_table_4_7_outlier_design_is_the_true_steady_state():
    design = SuspensionDesign(
        model=SuspensionModel.II, f_s_hz=1.0, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25
    )
    car = NMI92_GEOMETRIES[2].car(design)
    profile = CamberProfile()
    periodic = PeriodicSteadyStateSolver().solve(car, profile=profile, speed_m_per_s=125.0)
    period = profile.period_m / 125.0
    run = TimeDomainSolver(time_step_s=period / 200).solve(
        car, profile=profile, speed_m_per_s=125.0, duration_s=150.0
    )
    end = float(run.history.time[-1])
    rms = run.rms_over(start_s=end - period)
    np.testing.assert_allclose(rms.acceleration.values, periodic.rms.acceleration.values, rtol=1e-4)
    printed = np.array([0.0076, 0.0034, 0.0070]) * 9.80  # front, center, rear
    got = periodic.rms.acceleration.values[[1, 0, 2]]
    assert np.all(got < printed)
