"""The tolerance rules the reference report applies to published values."""

from __future__ import annotations

import pytest

from guideway.studies.reference import (
    KEY_COLUMNS,
    PUBLICATION_DISCREPANCIES,
    load_cases,
    tolerance_rule,
    within_tolerance,
)


@pytest.mark.parametrize(
    ("table", "quantity", "value", "printed", "expected"),
    [
        # random-roughness tables: one unit of the printed last digit, nothing more
        ("3.1", "acc_rms_g", 0.03590, "0.0358", True),
        ("3.1", "acc_rms_g", 0.03591, "0.0358", False),
        ("3.1", "acc_rms_g", 0.2575, "0.2572", False),  # 0.1 % off but 3 printed units
        ("3.3", "gap_rms_m", 0.0046, "0.0045", True),
        # span-periodic tables: accelerations within 2 % or one printed unit
        ("4.7", "acc_rms_g", 0.2575, "0.2572", True),
        ("4.7", "acc_rms_g", 0.2572 * 1.0199, "0.2572", True),
        ("4.7", "acc_rms_g", 0.2572 * 1.0201, "0.2572", False),
        ("4.7", "acc_rms_g", 0.00184, "0.0019", True),  # 3 % but within the printed unit
        ("4.7", "acc_rms_g", 0.00301, "0.0034", False),
        # ... and gaps (one or two significant digits) within one printed unit only
        ("4.4", "gap_rms_m", 0.001335, "0.0013", True),
        ("4.4", "gap_rms_m", 0.00141, "0.0013", False),
    ],
)
def test_within_tolerance(table, quantity, value, printed, expected):
    assert within_tolerance(table, quantity, value, printed) is expected


def test_tolerance_rules_are_named():
    assert tolerance_rule("3.2") == "one unit of the printed last digit"
    assert "2 %" in tolerance_rule("4.8")


def test_every_documented_discrepancy_is_a_case_row():
    for key in PUBLICATION_DISCREPANCIES:
        cases = load_cases(key[0])
        rows = {tuple(r[KEY_COLUMNS]) for _, r in cases.iterrows()}
        assert key in rows, key
