"""CLI and scenario files: runs, outputs, and clean errors (exit status 2, no traceback)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner

from guideway.cli import main
from guideway.errors import ScenarioError
from guideway.io.scenario import load_scenario
from tests.conftest import REPO

EXAMPLE = REPO / "examples" / "two_suspension_model_iv.toml"


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "case.toml"
    p.write_text(text, encoding="utf-8")
    return p


GOOD = EXAMPLE.read_text(encoding="utf-8")


def test_run_writes_csv_netcdf_and_plots(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["run", str(EXAMPLE), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "RMS acceleration" in result.output
    rms = pd.read_csv(out / "rms_random.csv")
    assert set(rms["quantity"]) >= {"acceleration", "gap", "stroke", "module_acceleration"}
    ds = xr.open_dataset(out / "rms_random.nc", engine="scipy")
    assert ds["acceleration"].sizes["point"] == 3
    assert float(ds["gap"].max()) > 0
    ds.close()
    assert (out / "third_octave.csv").exists()
    assert (out / "third_octave.png").stat().st_size > 10_000
    comfort = pd.read_csv(out / "comfort.csv")
    assert {"worst_ratio", "passes_iso2631_reduced_comfort"} <= set(comfort.columns)


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (("zeta_s = 0.25", "zeta_ss = 0.25"), "did you mean 'suspension.zeta_s'"),
        (("zeta_s = 0.25", 'zeta_s = "high"'), "suspension.zeta_s"),
        (("zeta_s = 0.25", "zeta_s = -0.25"), "suspension.zeta_s"),
        (("sprung_mass_kg = 40380.0", "sprung_mass_kg = 0.0"), "vehicle.sprung_mass_kg"),
        (("suspension_positions_m = [10.0, -10.0]", "suspension_positions_m = [14.0, -10.0]"),
         "must lie on the car body"),
        (('model = "IV"', 'model = "V"'), "suspension.model"),
        (("speed_m_per_s = 125.0", "speed = 125.0"), "operation.speed_m_per_s"),
    ],
)  # fmt: skip
def test_bad_scenarios_exit_2_with_a_clear_message(tmp_path, edit, needle):
    path = _write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(ScenarioError):
        load_scenario(path)
    result = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert needle in result.output
    assert "Traceback" not in result.output


def test_missing_file_and_invalid_toml(tmp_path):
    result = CliRunner().invoke(main, ["run", str(tmp_path / "nope.toml")])
    assert result.exit_code == 2
    assert "file not found" in result.output
    bad = _write(tmp_path, "[suspension\nmodel=")
    result = CliRunner().invoke(main, ["run", str(bad)])
    assert result.exit_code == 2
    assert "not valid TOML" in result.output


def test_reference_only_and_bad_only(tmp_path):
    out = tmp_path / "ref"
    result = CliRunner().invoke(
        main, ["reference", "--out", str(out), "--only", "3.1", "--no-plots", "-q"]
    )
    assert result.exit_code == 0, result.output
    assert "Table 3.1: 120 values" in result.output
    assert "98.3% within tolerance (one unit of the printed last digit)" in result.output
    t31 = pd.read_csv(out / "table_3_1.csv", dtype={"mass_ratio": str})
    cases = pd.read_csv(
        REPO / "src/guideway/data/cases/table_3_1.csv", dtype=str, keep_default_na=False
    )
    assert len(t31) == len(cases)
    assert list(t31.columns[: len(cases.columns)]) == list(cases.columns)
    assert list(t31.columns[len(cases.columns) :]) == ["value", "value_consistent", "published"]
    for always in ("table_1_1.csv", "ph_cg_offset.csv"):
        assert (out / always).exists()
    ph = pd.read_csv(out / "ph_cg_offset.csv")
    assert list(ph.columns) == ["r2", "eta", "heave_frequency_hz", "pitch_frequency_hz",
                                "heave_damping_ratio", "pitch_damping_ratio"]  # fmt: skip
    assert len(ph) == 15
    result = CliRunner().invoke(main, ["reference", "--out", str(out), "--only", "9.9"])
    assert result.exit_code == 2
    assert "only = '9.9'" in result.output


def test_help_is_there():
    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    assert "reference" in result.output
    assert "run" in result.output


def test_examples_run():
    for script in sorted((REPO / "examples").glob("*.py")):
        proc = subprocess.run(
            [sys.executable, str(script)], capture_output=True, text=True, check=False
        )
        assert proc.returncode == 0, proc.stderr
        assert "RMS" in proc.stdout


def test_benchmark_script_runs_and_checks_accuracy():
    """Not a timing test: the benchmark's own 1e-6 accuracy check must pass."""
    script = REPO / "benchmarks" / "bench_random_rms.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--designs", "300", "--baseline", "5"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "speed-up" in proc.stdout


def test_run_with_span_periodic_profiles_and_roughness(tmp_path):
    out = tmp_path / "spans"
    example = REPO / "examples" / "six_suspension_span_joints.toml"
    result = CliRunner().invoke(main, ["run", str(example), "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("rms_random", "rms_periodic", "peak_periodic", "rms_combined", "period_history"):
        assert (out / f"{name}.csv").exists(), name
    rnd = pd.read_csv(out / "rms_random.csv")
    per = pd.read_csv(out / "rms_periodic.csv")
    comb = pd.read_csv(out / "rms_combined.csv")
    np.testing.assert_allclose(comb["value"], np.hypot(rnd["value"], per["value"]), rtol=1e-12)
    assert (out / "period.png").stat().st_size > 10_000
    result = CliRunner().invoke(main, ["tolerance", str(example), "--out", str(out)])
    assert result.exit_code == 0, result.output
    tol = pd.read_csv(out / "tolerance.csv")
    assert list(tol["amplitude_field"]) == ["step_height_m", "camber_m"]
    np.testing.assert_allclose(tol["acc_rms_g"], 0.04, rtol=1e-9)
    assert "governed by acceleration" in result.output


def test_run_with_a_measured_profile(tmp_path):
    out = tmp_path / "measured"
    result = CliRunner().invoke(
        main, ["run", str(REPO / "examples" / "measured_profile.toml"), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    hist = xr.open_dataset(out / "history_measured.nc", engine="scipy")
    assert hist.sizes["time"] > 1000
    hist.close()
    peak = pd.read_csv(out / "peak_measured.csv")
    rms = pd.read_csv(out / "rms_measured.csv")
    assert np.all(peak["value"].values >= rms["value"].values)


@pytest.mark.parametrize(
    ("profile_toml", "needle"),
    [
        ('[[profile]]\ntype = "step"\nspan_length_m = -25.0\n', "profile[0].span_length_m"),
        ('[[profile]]\ntype = "steps"\n', "profile[0].type = 'steps'"),
        ('[[profile]]\ntype = "camber"\ncamber_mm = 5\n', "did you mean 'profile[0].camber_m'"),
        ('[[profile]]\ntype = "measured"\ncsv = "missing.csv"\n', "file not found"),
    ],
)
def test_bad_profiles_in_scenarios(tmp_path, profile_toml, needle):
    text = GOOD.replace("[outputs]", profile_toml + "\n[outputs]")
    path = _write(tmp_path, text)
    result = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2, result.output
    assert needle in result.output
    assert "Traceback" not in result.output


def test_tolerance_needs_a_periodic_profile():
    result = CliRunner().invoke(main, ["tolerance", str(EXAMPLE)])
    assert result.exit_code == 2
    assert "needs at least one span-periodic" in result.output


def test_periodic_benchmark_runs_and_checks_agreement():
    script = REPO / "benchmarks" / "bench_periodic.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--quick"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "2 susp., Model II, step" in proc.stdout


def test_reference_part_2_writes_every_case_row(tmp_path):
    out = tmp_path / "ref4"
    result = CliRunner().invoke(
        main, ["reference", "--out", str(out), "--only", "4.2,4.3,4.7", "-q"]
    )
    assert result.exit_code == 0, result.output
    for table in ("4.2", "4.3", "4.7"):
        stem = f"table_{table.replace('.', '_')}"
        got = pd.read_csv(out / f"{stem}.csv", dtype=str, keep_default_na=False)
        cases = pd.read_csv(
            REPO / f"src/guideway/data/cases/{stem}.csv", dtype=str, keep_default_na=False
        )
        assert len(got) == len(cases)
        assert list(got.columns[: len(cases.columns)]) == list(cases.columns)
        pd.testing.assert_frame_equal(got[list(cases.columns)], cases)
        assert (got["value"].astype(float) > 0).all()
    assert (out / "fig_table_4_3_tolerance.png").exists()
    assert (out / "fig_4_period_step.png").exists()
    assert "Table 4.7: 80 values" in result.output
    # the three documented Table 4.7 discrepancies are named as such, and nothing else is off
    line = next(x for x in result.output.splitlines() if "Table 4.7: 80 values" in x)
    assert "96.2% within tolerance" in line
    assert "3 outside, all documented publication discrepancies" in line
    comparison = pd.read_csv(out / "comparison_4_7.csv", dtype=str, keep_default_na=False)
    off = comparison[comparison["within_tolerance"] == "False"]
    assert len(off) == 3
    assert (off["discrepancy_note"].str.len() > 20).all()


def test_coupled_benchmark_runs_and_checks_agreement():
    script = REPO / "benchmarks" / "bench_coupled.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--spans", "2"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "speed-up" in proc.stdout
    assert "batch vs one by one" in proc.stdout  # the batched case checks its agreement


def _printed(output: str, pattern: str) -> list[float]:
    import re

    found = re.search(pattern, output)
    assert found, f"{pattern!r} not in output:\n{output}"
    return [float(v) for v in found.groups()]


def test_run_a_train_on_a_flexible_guideway(tmp_path):
    """The example run prints the coupled run's own deflection, amplification, moment,
    accelerations and comfort (equal to the files it writes) and draws its figures."""
    out = tmp_path / "flex"
    example = REPO / "examples" / "train_on_flexible_spans.toml"
    result = CliRunner().invoke(main, ["run", str(example), "--out", str(out)])
    assert result.exit_code == 0, result.output
    text = result.output
    rms = pd.read_csv(out / "rms_coupled.csv")
    assert set(rms["car"]) == {0, 1, 2}
    defl = xr.open_dataset(out / "deflection_coupled.nc", engine="scipy")
    assert defl.sizes["midspan"] == 12
    ratio = float(defl.max_deflection_over_ystar.max())
    assert 0.5 < ratio < 1.0
    # units: deflection in m, the ratios dimensionless, the moment in N m
    assert defl.max_deflection_m.attrs["units"] == "m"
    assert defl.max_deflection_over_ystar.attrs["units"] == "1"
    assert defl.dynamic_amplification.attrs["units"] == "1"
    assert defl.max_moment_n_m.attrs["units"] == "N m"
    tidy = pd.read_csv(out / "deflection_coupled.csv")
    assert set(tidy[tidy.quantity == "max_deflection_over_ystar"].unit) == {"1"}
    mm, over, _ = _printed(
        text, r"maximum midspan deflection ([\d.]+) mm = ([\d.]+) y\* \(midspan x = ([\d.]+)"
    )
    assert mm == pytest.approx(float(defl.max_deflection_m.max()) * 1e3, abs=1e-3)
    assert over == pytest.approx(ratio, abs=1e-3)
    amp, static = _printed(
        text, r"dynamic amplification ([\d.]+) \(quasi-static maximum ([\d.]+) mm"
    )
    assert amp == pytest.approx(float(defl.dynamic_amplification.max()), abs=1e-3)
    assert amp == pytest.approx(mm / static, rel=1e-3)
    assert 1.0 < amp < 1.5  # V_c = 0.53 with roughness: a modest dynamic amplification
    (moment,) = _printed(text, r"maximum midspan bending moment ([\d.]+) kN m")
    assert moment == pytest.approx(float(defl.max_moment_n_m.max()) / 1e3, abs=0.1)
    defl.close()
    # accelerations of the coupled run: RMS and peak per point, equal to the files (g = 9.81)
    peak = pd.read_csv(out / "peak_coupled.csv")
    acc = rms[(rms.quantity == "acceleration") & (rms.car == 0) & (rms.location == "s1")]
    pk = peak[(peak.quantity == "acceleration") & (peak.car == 0) & (peak.location == "s1")]
    got_rms, got_peak = _printed(
        text, r"car 0\s+s1 \(x = \+10.6 m\): RMS acceleration ([\d.]+) g, peak ([\d.]+) g"
    )
    assert got_rms == pytest.approx(float(acc.value.iloc[0]) / 9.81, abs=1e-4)
    assert got_peak == pytest.approx(float(pk.value.iloc[0]) / 9.81, abs=1e-4)
    assert got_peak > got_rms
    # comfort of THAT run, not of the rigid-guideway random run (both printed, both labelled)
    comfort = pd.read_csv(out / "comfort_coupled.csv")
    (worst,) = _printed(text, r"of this coupled run .*worst band ratio ([\d.]+)")
    assert worst == pytest.approx(float(comfort.worst_ratio.max()), abs=1e-3)
    (rigid,) = _printed(text, r"of the rigid-guideway random run: worst band ratio ([\d.]+)")
    rigid_file = pd.read_csv(out / "comfort.csv")
    assert rigid == pytest.approx(float(rigid_file.worst_ratio.max()), abs=1e-3)
    assert abs(worst - rigid) > 1e-3
    assert set(comfort.assessed_range_hz) == {"1-80"}
    # the roughness rides on the flexible guideway: a sampled realisation, named
    assert "roughness sample: random A=6.1e-08, seed 1" in text
    hist = xr.open_dataset(out / "history_coupled.nc", engine="scipy")
    assert {"deflection", "moment", "acceleration"} <= set(hist.data_vars)
    hist.close()
    for name in ("coupled_deflection.png", "coupled_acceleration.png", "third_octave_coupled.png"):
        assert (out / name).stat().st_size > 20_000, name
    # bad span definitions name the valid alternatives
    bad = _write(tmp_path, example.read_text(encoding="utf-8").replace("f_star_hz = 9.4\n", ""))
    result = CliRunner().invoke(main, ["run", str(bad), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "y_star_m + f_star_hz; f_star_hz + mass_per_length_kg_m" in result.output
    assert "given: y_star_m" in result.output


def test_roughness_on_the_flexible_guideway_changes_the_coupled_run(tmp_path):
    """The same small case without and with [roughness]: the sampled realisation raises the
    coupled run's accelerations, and another seed gives another realisation."""
    base = """
name = "one_car"
[suspension]
model = "II"
f_s_hz = 1.0
zeta_s = 0.25
f_u_hz = 3.5
mass_ratio = 0.25
[vehicle]
total_mass_kg = 53840.0
suspension_positions_m = [10.625, -10.625]
pitch_inertia_kg_m2 = 1453680.0
pad_length_m = 3.75
length_m = 25.0
[operation]
speed_m_per_s = 125.0
[guideway]
f_star_hz = 9.4
mass_per_length_kg_m = 2400.0
n_beams = 3
n_modes = 3
[outputs]
formats = ["csv"]
"""
    values = []
    for extra in ("", "[roughness]\nseed = 1\n", "[roughness]\nseed = 2\n"):
        path = _write(tmp_path, base + extra)
        out = tmp_path / f"o{len(values)}"
        result = CliRunner().invoke(main, ["run", str(path), "--out", str(out)])
        assert result.exit_code == 0, result.output
        rms = pd.read_csv(out / "rms_coupled.csv")
        values.append(
            float(rms[(rms.quantity == "acceleration") & (rms.location == "center")].value.iloc[0])
        )
    smooth, seed1, seed2 = values
    assert seed1 > 1.5 * smooth
    assert seed2 > 1.5 * smooth
    assert seed1 != pytest.approx(seed2, rel=1e-3)


def test_sweep_benchmark_runs():
    script = REPO / "benchmarks" / "bench_sweeps.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--small", "--repeat", "2"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "coupled time-domain" in proc.stdout
    assert proc.stdout.count("batched runs (best of 2 kept)") == 2  # both frequency sweeps
