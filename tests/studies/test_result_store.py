"""The results store: only its own files are used (others refused without a byte written),
an integrity check on open, one writer at a time, and one sweep per store."""

from __future__ import annotations

import hashlib
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from guideway.cli import main
from guideway.errors import StoreError
from guideway.io.html_report import write_report
from guideway.studies.sweeps import _SCHEMA, STORE_APPLICATION_ID, ResultStore
from tests.conftest import REPO, interruptible_child

SWEEP = REPO / "examples" / "sweep_damping_speed.toml"
GUIDEWAY = [sys.executable, "-m", "guideway.cli"]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _sweep(store: Path, *extra: str, sweep: Path = SWEEP) -> object:
    return CliRunner().invoke(main, ["sweep", str(sweep), "--store", str(store), "-q", *extra])


def _foreign_db(path: Path) -> Path:
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE users (id INTEGER PRIMARY KEY, name TEXT)")
        db.execute("INSERT INTO users(name) VALUES ('ada')")
    return path


def _foreign_with_our_table_names(path: Path) -> Path:
    with sqlite3.connect(path) as db:
        db.execute("PRAGMA application_id = 1234")
        db.executescript(_SCHEMA)
    return path


FOREIGN = {
    "another application's database": (_foreign_db, "another application's SQLite database"),
    "a database with our table names but another id": (
        _foreign_with_our_table_names,
        "application id 0x4d2",
    ),
    "a text file": (
        lambda p: (p.write_text("name,value\na,1\n", encoding="utf-8"), p)[1],
        "not an SQLite database",
    ),
    "an empty file": (lambda p: (p.write_bytes(b""), p)[1], "is an empty file"),
    "a truncated SQLite header": (
        lambda p: (p.write_bytes(b"SQLite format 3\x00\x10\x00"), p)[1],
        "not an SQLite database",
    ),
}


@pytest.mark.parametrize("kind", list(FOREIGN))
def test_foreign_files_are_refused_without_writing(tmp_path, kind):
    make, needle = FOREIGN[kind]
    path = make(tmp_path / "other.sqlite")
    before, listing = _digest(path), sorted(os.listdir(tmp_path))
    with pytest.raises(StoreError, match=needle):
        ResultStore(path)
    with pytest.raises(StoreError, match=needle):
        ResultStore(path, readonly=True)
    result = _sweep(path)
    assert result.exit_code == 2, result.output
    assert f"--store = '{path}' is invalid" in result.output
    assert needle in result.output
    report = CliRunner().invoke(main, ["report", str(path)])
    assert report.exit_code == 2, report.output
    assert f"source = '{path}' is invalid" in report.output
    assert "Traceback" not in result.output + report.output
    assert _digest(path) == before
    assert sorted(os.listdir(tmp_path)) == listing


def test_report_of_an_empty_file_stays_an_empty_file(tmp_path):
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    result = CliRunner().invoke(main, ["report", str(empty)])
    assert result.exit_code == 2, result.output
    assert "is an empty file, not a guideway results store" in result.output
    assert empty.stat().st_size == 0
    assert sorted(os.listdir(tmp_path)) == ["empty.sqlite"]


def test_own_store_has_the_application_id_and_reopens(tmp_path):
    path = tmp_path / "s.sqlite"
    assert _sweep(path).exit_code == 0
    with sqlite3.connect(path) as db:
        assert db.execute("PRAGMA application_id").fetchone()[0] == STORE_APPLICATION_ID
    with ResultStore(path, readonly=True) as store:
        assert len(store.frame()) == 16
        assert store.meta()["store_format"] == "1"
    assert write_report(path).is_file()


def test_a_store_from_before_application_ids_is_still_recognised(tmp_path):
    path = tmp_path / "legacy.sqlite"
    with sqlite3.connect(path) as db:
        db.executescript(_SCHEMA)
        db.execute("INSERT INTO meta VALUES ('toolkit_version', '0.1.0')")
    result = _sweep(path)
    assert result.exit_code == 0, result.output
    with sqlite3.connect(path) as db:
        assert db.execute("PRAGMA application_id").fetchone()[0] == STORE_APPLICATION_ID


def _corrupt(path: Path) -> None:
    """Overwrite every page after the first two with garbage (the header stays valid)."""
    data = bytearray(path.read_bytes())
    page = int.from_bytes(data[16:18], "big")
    assert len(data) >= 4 * page, "store too small to corrupt"
    for offset in range(2 * page, len(data), page):
        data[offset + 8 : offset + page] = bytes((i * 37 + 11) % 256 for i in range(page - 8))
    path.write_bytes(bytes(data))


def test_a_damaged_store_is_refused_naming_what_is_readable(tmp_path):
    path = tmp_path / "s.sqlite"
    assert _sweep(path).exit_code == 0
    assert not Path(f"{path}-wal").exists()
    _corrupt(path)
    before = _digest(path)
    for open_it in (lambda: ResultStore(path), lambda: ResultStore(path, readonly=True)):
        with pytest.raises(StoreError) as info:
            open_it()
        msg = str(info.value)
        assert msg.startswith(f"--store = '{path}' is invalid: is damaged (SQLite integrity")
        found = re.search(r"(\d+) finished case\(s\) can still be read", msg)
        assert found, msg
        assert 0 <= int(found.group(1)) < 16, msg
    result = _sweep(path)
    assert result.exit_code == 2, result.output
    assert "is damaged" in result.output
    report = CliRunner().invoke(main, ["report", str(path)])
    assert report.exit_code == 2, report.output
    assert "is damaged" in report.output
    assert "Traceback" not in result.output + report.output
    assert _digest(path) == before


def test_the_readable_count_of_a_damaged_store(tmp_path):
    """Damage only the index of ``cases``: every finished case is still readable."""
    path = tmp_path / "s.sqlite"
    assert _sweep(path).exit_code == 0
    with sqlite3.connect(path) as db:
        root = db.execute(
            "SELECT rootpage FROM sqlite_master WHERE name = 'sqlite_autoindex_cases_1'"
        ).fetchone()[0]
        page = db.execute("PRAGMA page_size").fetchone()[0]
    data = bytearray(path.read_bytes())
    start = (root - 1) * page
    data[start : start + page] = b"\x0d" + b"\xff" * (page - 1)  # a broken index page
    path.write_bytes(bytes(data))
    with pytest.raises(StoreError, match=r"16 finished case\(s\) can still be read"):
        ResultStore(path)


def test_one_writer_at_a_time_in_process(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultStore(path):
        with pytest.raises(StoreError, match=f"another guideway process \\(pid {os.getpid()}\\)"):
            ResultStore(path)
        with ResultStore(path, readonly=True) as reader:  # readers do not need the lock
            assert len(reader.frame()) == 0
    with ResultStore(path):  # released on close
        pass


def _slow_sweep(tmp_path: Path, n_damping: int = 6) -> Path:
    """Coupled flexible-guideway cases (~0.1 s each): slow enough to observe mid-run."""
    text = SWEEP.read_text(encoding="utf-8").split("[sweep]")[0]
    text += ('[guideway]\ny_star_m = 0.01\nf_star_hz = 6.7\nn_beams = 2\nn_modes = 3\n'
             f'[sweep]\n[[sweep.axis]]\npath = "suspension.zeta_s"\nrange = [0.1, 0.9, {n_damping}]\n'
             '[[sweep.axis]]\npath = "operation.speed_m_per_s"\nrange = [60.0, 160.0, 2]\n')  # fmt: skip
    path = tmp_path / "slow.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _finished(path: Path) -> dict[str, str]:
    try:
        with sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True) as db:
            return dict(db.execute("SELECT key, finished_at FROM cases WHERE status = 'done'"))
    except sqlite3.OperationalError:
        return {}


def test_two_sweeps_on_one_store_compute_each_case_once(tmp_path):
    sweep = _slow_sweep(tmp_path)
    store = tmp_path / "shared.sqlite"
    cmd = [*GUIDEWAY, "sweep", str(sweep), "--store", str(store), "--serial"]
    first = subprocess.Popen([*cmd, "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 300
        while first.poll() is None and not _finished(store) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert first.poll() is None, "the first sweep ended before it was observed"
        first.send_signal(signal.SIGSTOP)  # hold it mid-sweep, lock taken, cases pending
        n_before = len(_finished(store))
        second = subprocess.run([*cmd, "-q"], capture_output=True, text=True, check=False)
    finally:
        first.send_signal(signal.SIGCONT)
    assert second.returncode == 2, second.stderr
    assert f"is being written by another guideway process (pid {first.pid})" in second.stderr
    assert len(_finished(store)) == n_before  # the second wrote nothing
    out, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    assert "done 12, skipped (already finished) 0, failed 0 of 12" in out
    stamps = _finished(store)
    third = subprocess.run([*cmd, "-q"], capture_output=True, text=True, check=False)
    assert third.returncode == 0, third.stderr
    assert "done 0, skipped (already finished) 12, failed 0 of 12" in third.stdout
    assert _finished(store) == stamps  # nothing computed twice
    with ResultStore(store, readonly=True) as s:
        frame = s.frame()
    assert len(frame) == 12
    assert frame["key"].is_unique


def test_a_store_is_bound_to_its_sweep(tmp_path):
    store = tmp_path / "s.sqlite"
    assert _sweep(store).exit_code == 0
    with ResultStore(store, readonly=True) as s:
        first = s.frame()
    other = tmp_path / "other.toml"
    other.write_text(
        SWEEP.read_text(encoding="utf-8").replace(
            "values = [0.1, 0.25, 0.5, 0.75]", "values = [0.3, 0.6]"
        ),
        encoding="utf-8",
    )
    refused = _sweep(store, sweep=other)
    assert refused.exit_code == 2, refused.output
    assert "holds 16 case(s) of another sweep" in refused.output
    assert "--new-store" in refused.output
    with ResultStore(store, readonly=True) as s:
        pd.testing.assert_frame_equal(s.frame(), first)
    # the same sweep with only max_cases raised is the same sweep
    (tmp_path / "elsewhere").mkdir()
    raised = tmp_path / "elsewhere" / SWEEP.name  # same name: the same base scenario
    raised.write_text(
        SWEEP.read_text(encoding="utf-8").replace('mode = "cross"', 'mode = "cross"\nmax_cases = 500'),
        encoding="utf-8",
    )  # fmt: skip
    again = _sweep(store, sweep=raised)
    assert again.exit_code == 0
    assert "skipped (already finished) 16" in again.output
    # asked for explicitly, the store is started afresh for the other sweep
    export = tmp_path / "export"
    fresh = _sweep(store, "--new-store", "--export", str(export), sweep=other)
    assert fresh.exit_code == 0, fresh.output
    assert "done 8, skipped (already finished) 0" in fresh.output
    rows = pd.read_csv(export / "results.csv")
    assert len(rows) == 8
    assert set(rows["suspension.zeta_s"]) == {0.3, 0.6}
    assert _sweep(store).exit_code == 2  # now bound to the other sweep


@pytest.mark.parametrize(
    ("signum", "status", "pool"),
    [(signal.SIGINT, 130, False), (signal.SIGTERM, 143, False), (signal.SIGINT, 130, True),
     (signal.SIGTERM, 143, True)],
    ids=["SIGINT-serial", "SIGTERM-serial", "SIGINT-pool-group", "SIGTERM-pool-parent"],
)  # fmt: skip
def test_an_interrupted_sweep_says_what_is_committed(tmp_path, signum, status, pool):
    """Serial, and on a process pool (18 cases, 2 workers): SIGINT to the whole process
    group as a terminal's Ctrl-C does, SIGTERM to the parent only as a job scheduler does."""
    n = 9 if pool else 6
    sweep = _slow_sweep(tmp_path, n_damping=n)
    store = tmp_path / "s.sqlite"
    cmd = [*GUIDEWAY, "sweep", str(sweep), "--store", str(store), "-q",
           *(["--workers", "2"] if pool else ["--serial"])]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=interruptible_child)  # fmt: skip
    deadline = time.monotonic() + 300
    while proc.poll() is None and not _finished(store) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep ended before it was observed"
    if pool and signum == signal.SIGINT:
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == status, err
    found = re.search(rf"(\d+) of {2 * n} case\(s\) are finished and committed", err)
    assert found, err
    assert int(found.group(1)) == len(_finished(store)) >= 1
    assert "Traceback" not in err
    resumed = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert resumed.returncode == 0, resumed.stderr
    assert f"skipped (already finished) {found.group(1)}," in resumed.stdout
    assert f"of {2 * n}" in resumed.stdout
