"""Batched sweeps: cases that differ only in [suspension] are one batched solve, committed in
one transaction, with exactly the metrics and failures of the case-by-case sweep."""

from __future__ import annotations

import pandas as pd
import pytest

from guideway.io.sweep_cases import BATCHING, batch_key, evaluate_case, evaluate_cases, load_sweep
from guideway.studies.sweeps import Batching, Case, ResultStore, _groups, run_sweep
from tests.conftest import REPO

EXAMPLE = REPO / "examples" / "sweep_damping_speed.toml"
BASE_TEXT = EXAMPLE.read_text(encoding="utf-8").split("[sweep]")[0]


def _frame(tmp_path, name, cases, **kw):
    with ResultStore(tmp_path / f"{name}.sqlite") as store:
        summary = run_sweep(cases, evaluate_case, store, **kw)
        return summary, store.frame().drop(columns=["finished_at"])


@pytest.mark.parametrize("heave", [False, True])
def test_batched_sweep_equals_the_case_by_case_sweep(tmp_path, heave):
    text = EXAMPLE.read_text(encoding="utf-8")
    if heave:  # the one-dimensional car: the exact (compiled) scheme
        text = text.replace(
            "suspension_positions_m = [10.0, -10.0]\n", "suspension_positions_m = [0.0]\n"
        )
        text = text.replace("pitch_inertia_kg_m2 = 1453680.0\n", "")
    path = tmp_path / "sweep.toml"
    path.write_text(text, encoding="utf-8")
    base, spec, _ = load_sweep(path)
    cases = spec.cases(base)
    _, one_by_one = _frame(tmp_path, "plain", cases, executor="serial")
    small = Batching(key=batch_key, evaluate_many=evaluate_cases, size=3, lookahead=5)
    summary, batched = _frame(tmp_path, "batched", cases, executor="serial", batching=small)
    assert (summary.done, summary.failed) == (16, 0)
    pd.testing.assert_frame_equal(one_by_one, batched)
    _, pooled = _frame(tmp_path, "pool", cases, executor="processes", workers=2, batching=BATCHING)
    pd.testing.assert_frame_equal(one_by_one, pooled)


def test_a_failing_case_in_a_batch_keeps_its_own_message(tmp_path):
    sweep = '[sweep]\n[[sweep.axis]]\npath = "suspension.zeta_s"\nvalues = [0.25, 0.0, 0.5]\n'
    text = ((BASE_TEXT + sweep).replace("zeta_u = 0.25\nzeta_a = 0.25\n", "")
            .replace('model = "IV"', 'model = "II"'))  # fmt: skip
    path = tmp_path / "failing.toml"
    path.write_text(text, encoding="utf-8")
    base, spec, _ = load_sweep(path)
    cases = spec.cases(base)
    with pytest.raises(Exception, match="undamped"):
        evaluate_cases([c.resolved for c in cases])
    _, plain = _frame(tmp_path, "plain", cases, executor="serial")
    summary, batched = _frame(tmp_path, "batched", cases, executor="serial", batching=BATCHING)
    assert (summary.done, summary.failed) == (2, 1)
    pd.testing.assert_frame_equal(plain, batched)
    assert "undamped" in batched.loc[1, "error"]


def test_batch_keys_group_only_random_cases_differing_in_suspension_values():
    base, spec, _ = load_sweep(EXAMPLE)
    resolved = [c.resolved for c in spec.cases(base)]
    keys = [batch_key(r) for r in resolved]
    assert None not in keys
    speeds = [r["operation"]["speed_m_per_s"] for r in resolved]
    assert len(set(keys)) == len(set(speeds)) == 4  # one batch per speed
    other_model = {**resolved[0], "suspension": {**resolved[0]["suspension"], "model": "III"}}
    assert batch_key(other_model) != keys[0]
    assert batch_key({**resolved[0], "guideway": {"y_star_m": 0.01}}) is None
    with pytest.raises(ValueError, match="one batch key"):
        evaluate_cases([resolved[0], resolved[1]])  # two speeds


def test_groups_by_key_size_and_lookahead():
    def case(i, key):
        return Case(index=i, overrides={}, resolved={"k": key}, key=str(i))

    cases = [case(0, "a"), case(1, None), case(2, "b"), case(3, "a"), case(4, "a"), case(5, "b")]
    batching = Batching(key=lambda r: r["k"], evaluate_many=evaluate_cases, size=2, lookahead=10)
    groups = [[c.index for c in g] for g in _groups(iter(cases), batching)]
    assert groups == [[1], [0, 3], [2, 5], [4]]
    tight = Batching(key=lambda r: r["k"], evaluate_many=evaluate_cases, size=10, lookahead=2)
    groups = [[c.index for c in g] for g in _groups(iter(cases), tight)]
    assert sorted(i for g in groups for i in g) == list(range(6))
    assert max(len(g) for g in groups) <= 2
    assert [[c.index for c in g] for g in _groups(iter(cases), None)] == [[i] for i in range(6)]
