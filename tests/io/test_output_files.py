"""Outputs: safe names, output paths checked before the work, atomic writes, and after an
interruption (SIGINT, SIGTERM) or a full disk (a file-size limit) every file under a final
name is complete and the message lists exactly those files."""

from __future__ import annotations

import errno
import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner

from guideway.cli import main
from guideway.errors import OutputError
from guideway.files import (
    MAX_NAME_BYTES,
    OUTPUTS,
    atomic_output,
    check_output_file,
    prepare_output_dir,
    safe_file_name,
)
from tests.conftest import REPO, interruptible_child

EXAMPLE = REPO / "examples" / "two_suspension_model_iv.toml"
GUIDEWAY = [sys.executable, "-m", "guideway.cli"]


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("plain-name_1.5", "plain-name_1.5"),
        ("../../escape", "escape"),
        ("a/b\\c:d", "a_b_c_d"),
        ("..", "scenario"),
        ("", "scenario"),
        ("a..b", "a.b"),
        (".hidden", "hidden"),
        ("$\\frac{$", "frac"),
        ("Zürich Süd", "Zürich_Süd"),
    ],
)
def test_safe_file_name(name, expected):
    assert safe_file_name(name) == expected


def test_long_names_are_bounded_and_stay_distinct():
    a, b = safe_file_name("x" * 300 + "a"), safe_file_name("x" * 300 + "b")
    assert len(a.encode()) <= MAX_NAME_BYTES
    assert len(b.encode()) <= MAX_NAME_BYTES
    assert a != b
    assert len(safe_file_name("é" * 300).encode()) <= MAX_NAME_BYTES


@pytest.mark.parametrize("name", ["../../escape", "a/../../b", "x" * 400, "/abs/path"])
def test_scenario_name_never_writes_outside_the_working_folder(tmp_path, monkeypatch, name):
    work = tmp_path / "work"
    work.mkdir()
    text = EXAMPLE.read_text(encoding="utf-8").replace(
        "third_octave = true", "third_octave = false"
    )
    scenario = work / "case.toml"
    scenario.write_text(f"name = {name!r}\n" + text, encoding="utf-8")
    monkeypatch.chdir(work)
    result = CliRunner().invoke(main, ["run", str(scenario)])
    assert result.exit_code == 0, result.output
    outside = [p for p in tmp_path.rglob("*") if work not in p.parents and p != work]
    assert outside == []
    folders = [p for p in work.iterdir() if p.is_dir()]
    assert len(folders) == 1
    assert folders[0].name.startswith("results-")
    assert len(folders[0].name.encode()) <= MAX_NAME_BYTES + len("results-")
    assert (folders[0] / "rms_random.csv").is_file()


def test_out_below_a_regular_file_is_refused_before_the_work(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder", encoding="utf-8")
    for command in (["run", str(EXAMPLE)], ["tolerance", str(EXAMPLE)], ["reference"]):
        result = CliRunner().invoke(main, [*command, "--out", str(blocker / "sub")])
        assert result.exit_code == 2, result.output
        assert "is a file, not a folder" in result.output
        assert "--out" in result.output
    assert blocker.read_text(encoding="utf-8") == "not a folder"


def test_report_out_in_a_missing_folder_is_refused(tmp_path):
    result = CliRunner().invoke(
        main, ["report", str(tmp_path), "--out", str(tmp_path / "missing" / "r.html")]
    )
    assert result.exit_code == 2, result.output
    assert "does not exist" in result.output
    assert not (tmp_path / "missing").exists()
    with pytest.raises(OutputError, match="is a folder"):
        check_output_file(tmp_path)


@pytest.fixture
def unwritable_dir(tmp_path):
    """A folder this process cannot write: read-only by mode, or (root ignores modes) a
    system folder that refuses new files even to root."""
    import tempfile

    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o555)
        yield locked
        locked.chmod(0o755)
        return
    for candidate in (Path("/sys"), Path("/proc/self")):
        try:
            fd, name = tempfile.mkstemp(dir=candidate)
        except OSError:
            yield candidate
            return
        os.close(fd)
        os.unlink(name)
    pytest.skip("no folder is unwritable to root here")


def test_unwritable_out_and_store_are_refused(tmp_path, unwritable_dir):
    before = sorted(p.name for p in unwritable_dir.iterdir())
    runner = CliRunner()
    result = runner.invoke(main, ["run", str(EXAMPLE), "--out", str(unwritable_dir / "o")])
    assert result.exit_code == 2, result.output
    assert "--out" in result.output
    assert "cannot be created" in result.output
    result = runner.invoke(main, ["run", str(EXAMPLE), "--out", str(unwritable_dir)])
    assert result.exit_code == 2, result.output
    assert "--out" in result.output
    assert "is not writable" in result.output
    sweep = REPO / "examples" / "sweep_damping_speed.toml"
    for store in (unwritable_dir / "s.sqlite", unwritable_dir / "sub" / "s.sqlite"):
        result = runner.invoke(main, ["sweep", str(sweep), "--store", str(store), "-q"])
        assert result.exit_code == 2, result.output
        assert "--store" in result.output
        assert "not writable" in result.output
    result = runner.invoke(
        main, ["sweep", str(sweep), "--store", str(tmp_path / "s.sqlite"), "-q", "--export",
               str(unwritable_dir / "x")],
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    assert "--export" in result.output
    assert not (tmp_path / "s.sqlite").exists()
    assert "Traceback" not in result.output
    assert sorted(p.name for p in unwritable_dir.iterdir()) == before


def test_atomic_output_keeps_the_old_file_on_failure(tmp_path):
    final = tmp_path / "table.csv"
    final.write_text("old,complete\n", encoding="utf-8")

    def write(tmp: Path) -> None:
        tmp.write_text("new,half", encoding="utf-8")
        raise RuntimeError("writer died")

    with pytest.raises(RuntimeError), atomic_output(final) as tmp:
        write(tmp)
    assert final.read_text(encoding="utf-8") == "old,complete\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]


def test_a_full_disk_is_a_clear_error_and_leaves_no_partial_file(tmp_path):
    OUTPUTS.reset()
    with atomic_output(tmp_path / "first.csv") as tmp:
        tmp.write_text("a\n1\n", encoding="utf-8")

    def write(tmp: Path) -> None:
        tmp.write_text("a\n", encoding="utf-8")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(OutputError) as info, atomic_output(tmp_path / "second.csv") as tmp:
        write(tmp)
    msg = str(info.value)
    assert msg.startswith(f"{tmp_path / 'second.csv'} cannot be written: the disk is full")
    assert f"complete outputs (1): {tmp_path / 'first.csv'}" in msg
    assert sorted(p.name for p in tmp_path.iterdir()) == ["first.csv"]
    OUTPUTS.reset()


def test_prepare_output_dir_creates_nested_folders(tmp_path):
    made = prepare_output_dir(tmp_path / "a" / "b")
    assert made.is_dir()
    assert list(made.iterdir()) == []


def _parse_all(folder: Path) -> list[Path]:
    """Parse every output file under a final name (fails on a truncated file)."""
    import matplotlib.image as mpimg

    parsed = []
    for p in sorted(folder.iterdir()):
        assert not p.name.startswith("."), f"partial file left behind: {p.name}"
        if p.suffix == ".csv":
            frame = pd.read_csv(p)
            assert len(frame) > 0, p.name
            assert not frame.isna().all(axis=1).any(), p.name
        elif p.suffix == ".nc":
            with xr.open_dataset(p, engine="scipy") as ds:
                ds.load()
        elif p.suffix == ".png":
            assert mpimg.imread(p).ndim == 3
        elif p.suffix == ".json":
            json.loads(p.read_text(encoding="utf-8"))
        else:
            raise AssertionError(f"unexpected file {p.name}")
        parsed.append(p)
    return parsed


def _complete_listed(stderr: str) -> set[str]:
    m = re.search(r"complete outputs \(\d+\): (.*?); no partial file", stderr)
    return {Path(s).name for s in m.group(1).split(", ")} if m else set()


@pytest.fixture(scope="module")
def big_measured(tmp_path_factory):
    """A measured run whose history is tens of MB (a write of seconds)."""
    d = tmp_path_factory.mktemp("big")
    x = np.arange(0.0, 6000.0, 0.5)
    z = 0.003 * np.sin(2 * np.pi * x / 37.0) + 0.001 * np.sin(2 * np.pi * x / 7.3)
    lines = ["distance_m,elevation_m", *(f"{a:.2f},{b:.6f}" for a, b in zip(x, z, strict=True))]
    (d / "long.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    text = (REPO / "examples" / "measured_profile.toml").read_text(encoding="utf-8")
    (d / "big.toml").write_text(text.replace("measured_profile.csv", "long.csv"), "utf-8")
    return d / "big.toml"


@pytest.mark.parametrize(("signum", "status", "word"),
                         [(signal.SIGINT, 130, "interrupted"),
                          (signal.SIGTERM, 143, "terminated (SIGTERM)")])  # fmt: skip
def test_interrupted_run_leaves_only_complete_files(tmp_path, big_measured, signum, status, word):
    out = tmp_path / "out"
    proc = subprocess.Popen([*GUIDEWAY, "run", str(big_measured), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible_child)  # fmt: skip
    # wait for observed progress: the large history being written under its temporary name
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        if out.is_dir() and any(p.name.startswith(".history_measured") for p in out.iterdir()):
            break
        time.sleep(0.002)
    assert proc.poll() is None, "the run ended before its history was written"
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == status, stderr
    assert stderr.startswith(word), stderr
    assert "Traceback" not in stderr
    left = _parse_all(out)
    listed = _complete_listed(stderr)
    assert listed == {p.name for p in left}
    if not left:
        assert "no output file was completed" in stderr
    assert "history_measured.csv" not in listed or "history_measured.nc" not in listed


def test_file_size_limit_leaves_only_complete_files(tmp_path):
    """A file-size limit (RLIMIT_FSIZE: EFBIG) mid-run: a clear error naming the file; the
    files completed before it are whole and listed; the failed one is absent."""
    text = EXAMPLE.read_text(encoding="utf-8").replace("plots = false", "plots = true")
    text += '\n[[profile]]\ntype = "step"\nspan_length_m = 25.0\nstep_height_m = 0.005\n'
    scenario = tmp_path / "case.toml"
    scenario.write_text(text, encoding="utf-8")
    ref = tmp_path / "ref"
    done = subprocess.run([*GUIDEWAY, "run", str(scenario), "--out", str(ref), "--plots"],
                          capture_output=True, text=True, check=False)  # fmt: skip
    assert done.returncode == 0, done.stderr
    order = [Path(s).name for s in done.stdout.rsplit("Wrote ", 1)[1].strip().split(", ")]
    sizes = {name: (ref / name).stat().st_size for name in order}
    largest = max(order, key=sizes.__getitem__)
    assert order.index(largest) > 0, order
    limit = sizes[largest] - 1
    assert sorted(sizes.values())[-2] <= limit, "two files of the largest size"

    def limit_file_size() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    out = tmp_path / "out"
    full = subprocess.run([*GUIDEWAY, "run", str(scenario), "--out", str(out), "--plots"],
                          capture_output=True, text=True, check=False,
                          preexec_fn=limit_file_size)  # fmt: skip
    assert full.returncode == 2, full.stderr
    assert "Traceback" not in full.stderr
    assert f"{out / largest} cannot be written: the file-size limit was reached" in full.stderr
    left = _parse_all(out)
    names = [p.name for p in left]
    assert largest not in names
    expected = set(order[: order.index(largest)])
    assert set(names) == expected == _complete_listed(full.stderr)
    for name in names:
        assert (out / name).read_bytes() == (ref / name).read_bytes() or name.endswith(".png")


def _full_disk_on_call(monkeypatch, owner: type, method: str, n: int) -> list[Path]:
    """Make the ``n``-th call of ``owner.method(path, ...)`` write half a file, then fail as
    a full disk does (ENOSPC). Returns the paths it was called with."""
    original = getattr(owner, method)
    calls: list[Path] = []

    def failing(self, path, *args, **kwargs):
        calls.append(Path(path))
        if len(calls) == n:
            Path(path).write_bytes(b"half a fi")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return original(self, path, *args, **kwargs)

    monkeypatch.setattr(owner, method, failing)
    return calls


def test_reference_study_on_a_full_disk_leaves_only_complete_files(tmp_path, monkeypatch):
    out = tmp_path / "ref"
    calls = _full_disk_on_call(monkeypatch, pd.DataFrame, "to_csv", 4)
    result = CliRunner().invoke(main, ["reference", "--only", "3.1", "--no-plots", "-q",
                                       "--out", str(out)])  # fmt: skip
    assert result.exit_code == 2, result.output
    assert len(calls) == 4
    failed = calls[3].name.split(".partial-")[0].lstrip(".") + ".csv"
    assert f"{out / failed} cannot be written: the disk is full" in result.output
    left = _parse_all(out)
    assert failed not in {p.name for p in left}
    listed = _complete_listed(result.output)
    assert listed == {p.name for p in left}
    assert len(listed) >= 3


@pytest.mark.parametrize(("method", "n", "failed"), [("to_parquet", 1, "results.parquet"),
                                                       ("to_csv", 1, "results.csv")])  # fmt: skip
def test_sweep_export_on_a_full_disk_leaves_only_complete_files(tmp_path, monkeypatch, method,
                                                                n, failed):  # fmt: skip
    sweep = REPO / "examples" / "sweep_damping_speed.toml"
    store, export = tmp_path / "s.sqlite", tmp_path / "export"
    assert (
        CliRunner().invoke(main, ["sweep", str(sweep), "--store", str(store), "-q"]).exit_code == 0
    )
    _full_disk_on_call(monkeypatch, pd.DataFrame, method, n)
    result = CliRunner().invoke(
        main, ["sweep", str(sweep), "--store", str(store), "-q", "--export", str(export)]
    )
    assert result.exit_code == 2, result.output
    assert f"{export / failed} cannot be written: the disk is full" in result.output
    names = {p.name for p in export.iterdir()}
    assert failed not in names
    assert not any(name.startswith(".") for name in names)
    assert names == _complete_listed(result.output)
    with xr.open_dataset(export / "results.nc", engine="scipy") as ds:
        assert ds["status"].size == 16
    if "results.parquet" in names:
        assert len(pd.read_parquet(export / "results.parquet")) == 16
