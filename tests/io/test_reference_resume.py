"""An interrupted reference study keeps every finished result; ``--resume`` computes only
the rest and the final files equal those of an uninterrupted run."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner

import guideway.studies.reference as reference
from guideway import __version__
from guideway.cli import main
from guideway.io.reference import ReferenceCheckpoint

ONLY = "3.1,4.7,5.1"


def _interrupt(*args, **kwargs):
    raise KeyboardInterrupt


def _must_not_run(*args, **kwargs):
    raise AssertionError("a finished result was recomputed")


def _run(out, *extra):
    return CliRunner().invoke(
        main, ["reference", "--out", str(out), "--only", ONLY, "--no-plots", "-q", *extra]
    )


def test_interrupted_run_keeps_finished_results_and_resume_completes_it(tmp_path, monkeypatch):
    whole, out = tmp_path / "whole", tmp_path / "interrupted"
    assert _run(whole).exit_code == 0

    with monkeypatch.context() as m:  # Ctrl-C while Fig. 5.1 is computed (after 3.1 and 4.7)
        m.setattr(reference, "pressure_figure", _interrupt)
        result = _run(out)
    assert result.exit_code == 130
    assert "--resume" in result.output
    assert not (out / "report.html").exists()  # no report presented as whole
    manifest = json.loads((out / "progress.json").read_text())
    assert manifest["finished"] == ["3.1", "4.7"]
    assert manifest["complete"] is False
    for stem in ("table_3_1", "table_4_7", "comparison_3_1", "comparison_4_7"):
        pd.testing.assert_frame_equal(
            pd.read_csv(out / f"{stem}.csv"), pd.read_csv(whole / f"{stem}.csv")
        )
    assert not (out / "fig_5_1.csv").exists()
    assert not list(out.glob("*.tmp"))

    with monkeypatch.context() as m:  # resume: the finished tables are not recomputed
        m.setattr(reference, "response_table", _must_not_run)
        result = _run(out, "--resume")
    assert result.exit_code == 0, result.output
    assert "reusing 2 finished result(s)" in result.output
    assert "Table 4.7: 80 values" in result.output  # the summary covers reused tables too
    assert json.loads((out / "progress.json").read_text())["complete"] is True
    for name in ("table_3_1", "table_4_7", "comparison_4_7", "fig_5_1", "summary"):
        pd.testing.assert_frame_equal(
            pd.read_csv(out / f"{name}.csv"), pd.read_csv(whole / f"{name}.csv")
        )
    assert (out / "report.html").exists()


def test_reloaded_results_equal_the_computed_ones(tmp_path):
    frame = reference.compare_with_published(reference.response_table("3.3"), "3.3")
    checkpoint = ReferenceCheckpoint(tmp_path, version=__version__, standard_gravity=9.80)
    checkpoint.start()
    checkpoint.save("3.3", frame)
    loaded = ReferenceCheckpoint(tmp_path, version=__version__, standard_gravity=9.80).load()
    pd.testing.assert_frame_equal(loaded["3.3"], frame, check_dtype=False)
    assert loaded["3.3"]["within_tolerance"].dtype == "boolean"


@pytest.mark.parametrize("field", ["guideway_version", "standard_gravity"])
def test_results_of_another_version_or_gravity_are_not_reused(tmp_path, field):
    checkpoint = ReferenceCheckpoint(tmp_path, version=__version__, standard_gravity=9.80)
    checkpoint.start()
    checkpoint.save("fig_5_1", pd.DataFrame({"a": [1.0]}))
    assert list(
        ReferenceCheckpoint(tmp_path, version=__version__, standard_gravity=9.80).load()
    ) == ["fig_5_1"]
    manifest = json.loads((tmp_path / "progress.json").read_text())
    manifest[field] = "0.0.0" if field == "guideway_version" else 9.81
    (tmp_path / "progress.json").write_text(json.dumps(manifest))
    assert ReferenceCheckpoint(tmp_path, version=__version__, standard_gravity=9.80).load() == {}


def test_resume_without_earlier_results_runs_everything(tmp_path):
    result = CliRunner().invoke(
        main, ["reference", "--out", str(tmp_path), "--only", "3.1", "--no-plots", "--resume"]
    )
    assert result.exit_code == 0, result.output
    assert "reusing 0 finished result(s)" in result.output
    assert (tmp_path / "table_3_1.csv").exists()


def test_report_shows_only_this_runs_results(tmp_path):
    assert _run(tmp_path).exit_code == 0  # 3.1, 4.7 and Fig. 5.1
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert 'data-table="4.7"' in html
    result = CliRunner().invoke(
        main, ["reference", "--out", str(tmp_path), "--only", "3.1", "--no-plots", "-q"]
    )
    assert result.exit_code == 0, result.output
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert 'data-table="3.1"' in html
    assert 'data-table="4.7"' not in html  # left in the folder by the first run
    # `guideway report DIR` on its own shows every result file in the folder
    assert CliRunner().invoke(main, ["report", str(tmp_path)]).exit_code == 0
    assert 'data-table="4.7"' in (tmp_path / "report.html").read_text(encoding="utf-8")


def _fake_section_5_3(**kwargs):
    from guideway.studies.flexible import SECTION_5_3_COLUMNS

    row = ["II", 3.5, "single", 1, 0.5, 9.4, 0.53, 0.67, 0.007, 0.03, 0.031, 0.001, 16.0, 0.003]
    return pd.DataFrame([row], columns=SECTION_5_3_COLUMNS)


def _fake_table_5_3(**kwargs):
    return pd.DataFrame(
        {
            "model": ["II", "II"],
            "f_u_hz": [3.5, 3.5],
            "span_type": ["single", "single"],
            "rms_limit_g": [0.04, 0.06],
            "y_star_cm": [1.2, float("nan")],  # NaN: the limit holds up to 2.5 cm
            "gap_rms_over_ystar": [0.1, float("nan")],
        }
    )


def test_resume_of_a_finished_run_reuses_section_5_3_and_table_5_3(tmp_path, monkeypatch):
    """Table 5.3 is the most expensive result: a resumed finished run computes nothing."""

    def run(*extra):
        return CliRunner().invoke(
            main, ["reference", "--out", str(tmp_path), "--only", "5.3", "--no-plots", "-q", *extra]
        )

    with monkeypatch.context() as m:
        m.setattr(reference, "section_5_3", _fake_section_5_3)
        m.setattr(reference, "table_5_3", _fake_table_5_3)
        assert run().exit_code == 0
    first = pd.read_csv(tmp_path / "table_5_3.csv")
    with monkeypatch.context() as m:
        m.setattr(reference, "section_5_3", _must_not_run)
        m.setattr(reference, "table_5_3", _must_not_run)
        result = run("--resume")
    assert result.exit_code == 0, result.output
    assert "reusing 2 finished result(s)" in result.output
    assert "section_5_3, table_5_3" in result.output
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "table_5_3.csv"), first)
