"""Parameter sweeps: case expansion, a resumable results store, and execution.

A sweep is a base scenario (a nested dictionary, as read from TOML) plus axes, each a
parameter ``path`` (``"suspension.zeta_s"``) and its values, combined either ``cross``
(every combination) or ``zip`` (element by element). Every case is keyed by a stable hash
of its fully resolved parameters, so a rerun of the same sweep skips what is finished.

The store (:class:`ResultStore`) is an embedded SQLite file: each finished case is
committed as it completes (a killed run loses at most the cases in flight); failures are
recorded with their message and do not stop the sweep; the toolkit version and the
scenario text are kept. Execution runs in-process, on a local process pool, or on an
existing Dask distributed cluster; results are identical either way (each case is a
deterministic function of its parameters).

What a case computes is injected (``evaluate``: resolved parameters -> flat metrics), so this
module knows nothing of scenario files; :mod:`guideway.io.sweep_cases` provides the
scenario-based evaluator.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import datetime as dt
import hashlib
import json
import math
import os
import sqlite3
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence, Sized
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import xarray as xr

from guideway.errors import GuidewayValueError, MissingDependencyError, StoreError, closest_match
from guideway.studies.workers import init_worker

__all__ = [
    "DEFAULT_MAX_CASES",
    "STORE_APPLICATION_ID",
    "Axis",
    "Batching",
    "Case",
    "CaseSequence",
    "Linspace",
    "ResultStore",
    "SweepSpec",
    "SweepSummary",
    "check_scheduler_address",
    "run_sweep",
]

#: larger sweeps are refused unless confirmed
DEFAULT_MAX_CASES = 100_000

Evaluate = Callable[[dict[str, Any]], dict[str, float]]


def _reject_unknown(table: dict[str, Any], allowed: Sequence[str], where: str) -> None:
    """Raise for the first key of ``table`` not in ``allowed``, suggesting the closest."""
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        key = unknown[0]
        guess = closest_match(key, list(allowed))
        raise GuidewayValueError(
            f"{where}.{key}",
            table[key],
            f"unknown key; allowed: {', '.join(allowed)}",
            hint=f"did you mean '{where}.{guess}'?" if guess else "",
        )


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


class Linspace(Sequence[float]):
    """``count`` evenly spaced values from ``start`` to ``stop`` (like ``numpy.linspace``),
    computed on demand: a range of 10^9 points costs no memory."""

    __slots__ = ("n_values", "start", "stop")

    def __init__(self, start: float, stop: float, count: int) -> None:
        self.start, self.stop, self.n_values = float(start), float(stop), int(count)

    def __len__(self) -> int:
        return self.n_values

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self.n_values))]
        i = int(index)
        if i < 0:
            i += self.n_values
        if not 0 <= i < self.n_values:
            raise IndexError(index)
        if self.n_values == 1:
            return self.start
        if i == self.n_values - 1:
            return self.stop
        step = (self.stop - self.start) / (self.n_values - 1)
        return self.start + i * step

    def __iter__(self) -> Iterator[float]:
        return (self[i] for i in range(self.n_values))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Linspace) and (self.start, self.stop, self.n_values) == (
            other.start, other.stop, other.n_values,
        )  # fmt: skip

    def __hash__(self) -> int:
        return hash((self.start, self.stop, self.n_values))

    def __repr__(self) -> str:
        return f"Linspace({self.start!r}, {self.stop!r}, {self.n_values})"


@dataclasses.dataclass(frozen=True, slots=True)
class Axis:
    """One sweep axis: a parameter ``path`` (dot-separated) and its values (a tuple, or a
    lazy :class:`Linspace` for a ``range``)."""

    path: str
    values: Sequence[Any]

    def __post_init__(self) -> None:
        if not isinstance(self.path, str) or not self.path:
            raise GuidewayValueError(
                "sweep.axis.path", self.path, "must be a dotted parameter path"
            )
        if len(self.values) == 0:
            raise GuidewayValueError(
                f"sweep.axis[{self.path}].values", [], "an axis needs at least one value"
            )

    @classmethod
    def from_table(cls, table: dict[str, Any], index: int) -> Axis:
        """From ``{path, values}`` or ``{path, range = [start, stop, count]}`` (linspace)."""
        where = f"sweep.axis[{index}]"
        if not isinstance(table, dict):
            raise GuidewayValueError(where, table, "must be a table with path and values/range")
        _reject_unknown(table, ("path", "values", "range"), where)
        if "path" not in table:
            raise GuidewayValueError(f"{where}.path", None, "is required")
        if not isinstance(table["path"], str):
            raise GuidewayValueError(
                f"{where}.path", table["path"], 'must be a string such as "suspension.zeta_s"'
            )
        if ("values" in table) == ("range" in table):
            raise GuidewayValueError(where, table, "give exactly one of 'values' or 'range'")
        values: Sequence[Any]
        if "range" in table:
            rng = table["range"]
            shape_ok = isinstance(rng, list) and len(rng) == 3
            if not (
                shape_ok
                and all(_is_number(v) and math.isfinite(v) for v in rng[:2])
                and isinstance(rng[2], int)
                and not isinstance(rng[2], bool)
                and rng[2] >= 1
            ):
                raise GuidewayValueError(
                    f"{where}.range", rng,
                    "must be [start, stop, count]: two finite numbers and a whole number "
                    "count >= 1",
                )  # fmt: skip
            values = Linspace(rng[0], rng[1], rng[2])
        else:
            raw = table["values"]
            values = tuple(raw) if isinstance(raw, list) else ()
            if not values:
                raise GuidewayValueError(f"{where}.values", raw, "must be a non-empty list")
        return cls(path=table["path"], values=values)


@dataclasses.dataclass(frozen=True, slots=True)
class Case:
    """One case: its position in the sweep, the axis values, the resolved parameters and key."""

    index: int
    overrides: dict[str, Any]
    resolved: dict[str, Any]
    key: str


def case_key(resolved: dict[str, Any]) -> str:
    """Stable SHA-256 of the fully resolved parameters (sorted-key JSON)."""
    text = json.dumps(resolved, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _copy_tree(data: Any) -> Any:
    """A deep copy of parsed TOML/JSON data (dicts, lists, immutable scalars), several
    times faster than :func:`copy.deepcopy`; anything else goes to :func:`copy.deepcopy`."""
    if isinstance(data, dict):
        return {k: _copy_tree(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy_tree(v) for v in data]
    if data is None or isinstance(data, str | int | float | bool):
        return data
    return copy.deepcopy(data)


def set_path(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A deep copy of ``data`` with ``path`` (``a.b.c``; ``profile.0.camber_m`` for lists) set."""
    out = _copy_tree(data)
    _set_in_place(out, path, value)
    return out


def _set_in_place(out: dict[str, Any], path: str, value: Any) -> None:
    node: Any = out
    parts = path.split(".")
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


@dataclasses.dataclass(frozen=True, slots=True)
class SweepSpec:
    """Axes and how they combine (``cross`` or ``zip``)."""

    axes: tuple[Axis, ...]
    mode: Literal["cross", "zip"] = "cross"
    max_cases: int = DEFAULT_MAX_CASES

    def __post_init__(self) -> None:
        if not self.axes:
            raise GuidewayValueError("sweep.axis", [], "a sweep needs at least one axis")
        if self.mode not in ("cross", "zip"):
            raise GuidewayValueError("sweep.mode", self.mode, "must be 'cross' or 'zip'")
        if self.mode == "zip":
            lengths = {a.path: len(a.values) for a in self.axes}
            if len(set(lengths.values())) > 1:
                raise GuidewayValueError(
                    "sweep.axis", lengths, "zipped axes must have equal lengths"
                )
        paths = [a.path for a in self.axes]
        if len(set(paths)) != len(paths):
            raise GuidewayValueError("sweep.axis", paths, "each path may appear once")

    @classmethod
    def from_table(cls, table: dict[str, Any]) -> SweepSpec:
        if not isinstance(table, dict):
            raise GuidewayValueError("sweep", table, "must be a table [sweep]")
        _reject_unknown(table, ("axis", "mode", "max_cases"), "sweep")
        axes = table.get("axis", [])
        if not isinstance(axes, list):
            raise GuidewayValueError(
                "sweep.axis", axes, "must be an array of tables [[sweep.axis]]"
            )
        max_cases = table.get("max_cases", DEFAULT_MAX_CASES)
        if isinstance(max_cases, bool) or not isinstance(max_cases, int) or max_cases < 1:
            raise GuidewayValueError(
                "sweep.max_cases", max_cases,
                "must be a whole number >= 1, written without quotes (e.g. max_cases = 1000)",
            )  # fmt: skip
        mode = table.get("mode", "cross")
        if not isinstance(mode, str):
            raise GuidewayValueError("sweep.mode", mode, "must be 'cross' or 'zip'")
        return cls(
            axes=tuple(Axis.from_table(a, i) for i, a in enumerate(axes)),
            mode=mode,  # type: ignore[arg-type]
            max_cases=max_cases,
        )

    @property
    def shape(self) -> tuple[int, ...]:
        if self.mode == "zip":
            return (len(self.axes[0].values),)
        return tuple(len(a.values) for a in self.axes)

    @property
    def n_cases(self) -> int:
        """The exact number of cases (a Python integer: never overflows)."""
        return math.prod(self.shape)

    def digest(self, base: dict[str, Any]) -> str:
        """SHA-256 of the sweep's specification: the base scenario, the mode and every axis
        with its values (``max_cases`` is not part of it: raising it is the same sweep)."""
        spec = {
            "base": base,
            "mode": self.mode,
            "axes": [[a.path, _digest_values(a.values)] for a in self.axes],
        }
        text = json.dumps(spec, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def cases(self, base: dict[str, Any]) -> CaseSequence:
        """Every case of the sweep, in order (C order over the axes for ``cross``), built on
        demand: iterating or indexing computes one case at a time."""
        return CaseSequence(self, base)

    def case(self, base: dict[str, Any], index: int) -> Case:
        """Case number ``index`` (C order over the axes for ``cross``)."""
        if not 0 <= index < self.n_cases:
            raise IndexError(index)
        if self.mode == "zip":
            combo = [a.values[index] for a in self.axes]
        else:
            combo = []
            rest = index
            for size, axis in zip(reversed(self.shape), reversed(self.axes), strict=True):
                rest, i = divmod(rest, size)
                combo.append(axis.values[i])
            combo.reverse()
        resolved = _copy_tree(base)  # one copy, the axes set in it in order
        overrides = {}
        for axis, value in zip(self.axes, combo, strict=True):
            _set_in_place(resolved, axis.path, _copy_tree(value))
            overrides[axis.path] = value
        return Case(index=index, overrides=overrides, resolved=resolved, key=case_key(resolved))


def _digest_values(values: Sequence[Any]) -> Any:
    """An axis's values for the sweep digest: a lazy range by its definition (a billion
    points are never listed), explicit values as they are."""
    if isinstance(values, Linspace):
        return {"linspace": [values.start, values.stop, values.n_values]}
    return list(values)


class CaseSequence(Sequence[Case]):
    """The cases of a sweep, computed one at a time (never all held in memory)."""

    def __init__(self, spec: SweepSpec, base: dict[str, Any]) -> None:
        self.spec = spec
        self.base = base
        self.n_cases = spec.n_cases

    def __len__(self) -> int:
        return self.n_cases

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self.n_cases))]
        i = int(index)
        return self.spec.case(self.base, i + self.n_cases if i < 0 else i)

    def __iter__(self) -> Iterator[Case]:
        return (self.spec.case(self.base, i) for i in range(self.n_cases))


_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS cases (
    key TEXT PRIMARY KEY,
    case_index INTEGER NOT NULL,
    overrides TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'failed')),
    metrics TEXT,
    error TEXT,
    finished_at TEXT NOT NULL
);
"""

#: SQLite ``application_id`` of a guideway results store (the bytes "GWAY")
STORE_APPLICATION_ID = 0x47574159
#: ``meta.store_format`` of the stores this version writes
STORE_FORMAT = "1"
_SQLITE_MAGIC = b"SQLite format 3\x00"
_OWN_TABLES = {"meta", "cases"}


def _store_kind(path: Path, field: str) -> str:
    """``"new"`` (no file), ``"own"`` (our application id) or ``"legacy"`` (a store written
    before application ids, recognised by its tables); anything else is refused without
    being opened by SQLite, let alone written."""
    if not path.exists():
        return "new"
    if not path.is_file():
        raise StoreError(field, str(path), "is not a file")
    try:
        with path.open("rb") as fh:
            header = fh.read(100)
    except OSError as exc:
        raise StoreError(field, str(path), f"cannot be read ({exc.strerror})") from None
    if not header:
        raise StoreError(
            field, str(path), "is an empty file, not a guideway results store; delete it or "
            "give another path (a new store is created where no file exists)",
        )  # fmt: skip
    if not header.startswith(_SQLITE_MAGIC) or len(header) < 100:
        raise StoreError(
            field, str(path), "is not a guideway results store (not an SQLite database); it "
            "was left untouched",
        )  # fmt: skip
    app_id = int.from_bytes(header[68:72], "big")
    if app_id != STORE_APPLICATION_ID and header[18] == 2 and Path(f"{path}-wal").exists():
        # a WAL database being written: its header may be in the -wal file; ask SQLite
        # (read-only: the database file itself is never written)
        try:
            with contextlib.closing(
                sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
            ) as db:
                app_id = int(db.execute("PRAGMA application_id").fetchone()[0])
        except sqlite3.DatabaseError:
            pass
    if app_id == STORE_APPLICATION_ID:
        return "own"
    if app_id == 0:
        try:
            with contextlib.closing(
                sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro&immutable=1", uri=True)
            ) as db:
                tables = {
                    n for (n,) in db.execute("SELECT name FROM sqlite_master WHERE type='table'")
                }
                version = (
                    tables >= {"meta"}
                    and db.execute(
                        "SELECT value FROM meta WHERE name = 'toolkit_version'"
                    ).fetchone()
                )
        except sqlite3.DatabaseError:
            tables, version = set(), None
        if tables == _OWN_TABLES and version:
            return "legacy"
    raise StoreError(
        field, str(path), f"is another application's SQLite database (application id "
        f"{app_id:#x}), not a guideway results store; it was left untouched",
    )  # fmt: skip


def _readable_finished(path: Path) -> int:
    """How many finished cases can still be read from a damaged store (row by row)."""
    count = 0
    try:
        with contextlib.closing(
            sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        ) as db:
            cursor = db.execute("SELECT status FROM cases")
            while True:
                try:
                    row = cursor.fetchone()
                except sqlite3.DatabaseError:
                    break
                if row is None:
                    break
                count += row[0] == "done"
    except sqlite3.DatabaseError:
        pass
    return count


class ResultStore:
    """Embedded SQLite store of finished sweep cases (one row per case key).

    A store is recognised by its SQLite ``application_id`` (:data:`STORE_APPLICATION_ID`);
    another application's database, a file that is not SQLite and an empty file are refused
    (:class:`~guideway.errors.StoreError`) without being written. Every open runs SQLite's
    integrity check; a damaged store is refused with the number of finished cases still
    readable. Opened for writing (the default), the store takes an exclusive lock
    (``<store>.lock`` beside it): a second writer stops with a message instead of computing
    the same cases again. ``readonly=True`` opens an existing store for reading only.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False, field: str = "--store") -> None:
        self.path = Path(path)
        self.field = field
        self._lock: Any = None
        kind = _store_kind(self.path, field)
        if readonly:
            if kind == "new":
                raise StoreError(field, str(self.path), "file not found")
            uri = f"{self.path.resolve().as_uri()}?mode=ro"
            self._db = self._connect(lambda: sqlite3.connect(uri, uri=True, timeout=30.0))
        else:
            self._prepare_folder()
            self._take_lock()
            try:
                kind = _store_kind(self.path, field)  # again, now that no one else writes
                self._db = self._connect(lambda: sqlite3.connect(self.path, timeout=30.0))
            except BaseException:
                self._release_lock()
                raise
        try:
            if kind != "new":
                self._check_integrity()
            if not readonly:
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=FULL")
                with self._db:
                    self._db.executescript(_SCHEMA)
                    self._db.execute(f"PRAGMA application_id = {STORE_APPLICATION_ID}")
                    self._db.execute(
                        "INSERT OR IGNORE INTO meta(name, value) VALUES ('store_format', ?)",
                        (STORE_FORMAT,),
                    )
                # the application id into the database file itself (not only the -wal), so
                # that its header identifies the store to the next opener
                self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        except sqlite3.DatabaseError as exc:
            self.close()
            raise StoreError(field, str(self.path), f"cannot be used ({exc})") from None
        except BaseException:
            self.close()
            raise

    def _connect(self, connect: Callable[[], sqlite3.Connection]) -> sqlite3.Connection:
        try:
            return connect()
        except sqlite3.DatabaseError as exc:
            raise StoreError(self.field, str(self.path), f"cannot be opened ({exc})") from None

    def _prepare_folder(self) -> None:
        folder = self.path.parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(dir=folder, prefix=".guideway-probe-")
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise StoreError(
                self.field, str(self.path), f"the folder '{folder}' is not writable "
                f"({exc.strerror})",
            ) from None  # fmt: skip
        if self.path.exists() and not os.access(self.path, os.W_OK):
            raise StoreError(self.field, str(self.path), "the file is not writable")

    @property
    def lock_path(self) -> Path:
        return self.path.with_name(self.path.name + ".lock")

    def _take_lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - no advisory locks on this platform
            return
        fh = self.lock_path.open("a+", encoding="utf-8")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            fh.close()
            raise StoreError(
                self.field, str(self.path), f"is being written by another guideway process "
                f"(pid {holder}); wait for it to finish (rerunning then skips its finished "
                "cases) or give another --store",
            ) from None  # fmt: skip
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        self._lock = fh

    def _release_lock(self) -> None:
        if self._lock is not None:
            self._lock.close()  # closing the file releases the lock
            self._lock = None

    def _check_integrity(self) -> None:
        try:
            rows = [r for (r,) in self._db.execute("PRAGMA quick_check").fetchall()]
            problem = "" if rows == ["ok"] else "; ".join(rows[:3])
        except sqlite3.DatabaseError as exc:
            problem = str(exc)
        if problem:
            readable = _readable_finished(self.path)
            self.close()
            raise StoreError(
                self.field, str(self.path), f"is damaged (SQLite integrity check: {problem}); "
                f"{readable} finished case(s) can still be read; move it aside and rerun the "
                "sweep with a new --store",
            )  # fmt: skip

    def close(self) -> None:
        db = getattr(self, "_db", None)
        if db is not None:
            db.close()
            self._db = None  # type: ignore[assignment]
        self._release_lock()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def bind_sweep(self, digest: str, *, keys: Iterable[str] = (), new_store: bool = False) -> None:
        """Tie the store to one sweep (``digest`` of its specification, see
        :meth:`SweepSpec.digest`): a store holding another sweep's results is refused unless
        ``new_store``, which discards them. A store written before digests were kept is
        accepted if every case it holds belongs to this sweep (``keys``)."""
        meta = self.meta()
        stored = meta.get("sweep_digest")
        n_cases = int(self._db.execute("SELECT count(*) FROM cases").fetchone()[0])
        foreign = False
        if stored is not None:
            foreign = stored != digest
        elif n_cases:
            wanted = set(keys)
            foreign = any(k not in wanted for (k,) in self._db.execute("SELECT key FROM cases"))
        if foreign and not new_store:
            axes = meta.get("sweep_axes", "?")
            raise StoreError(
                self.field, str(self.path), f"holds {n_cases} case(s) of another sweep (axes "
                f"{axes}); give another --store, or add --new-store to discard them and start "
                "this sweep in it",
            )  # fmt: skip
        with self._db:
            if foreign:
                self._db.execute("DELETE FROM cases")
                self._db.execute("DELETE FROM meta WHERE name != 'store_format'")
            self._db.execute(
                "INSERT INTO meta(name, value) VALUES ('sweep_digest', ?) "
                "ON CONFLICT(name) DO UPDATE SET value = excluded.value",
                (digest,),
            )

    @contextlib.contextmanager
    def _write_errors(self) -> Iterator[None]:
        """A full disk (or any failed write) as a clear error; committed cases stay."""
        try:
            yield
        except sqlite3.OperationalError as exc:
            raise StoreError(
                self.field, str(self.path), f"cannot be written ({exc}); every case finished "
                "before this one is committed; free space and rerun to finish",
            ) from None  # fmt: skip

    def set_meta(self, **values: str) -> None:
        with self._write_errors(), self._db:
            self._db.executemany(
                "INSERT INTO meta(name, value) VALUES (?, ?) "
                "ON CONFLICT(name) DO UPDATE SET value = excluded.value",
                list(values.items()),
            )

    def meta(self) -> dict[str, str]:
        return dict(self._db.execute("SELECT name, value FROM meta").fetchall())

    def finished_keys(self) -> set[str]:
        return {k for (k,) in self._db.execute("SELECT key FROM cases WHERE status = 'done'")}

    def record(self, case: Case, *, metrics: dict[str, float] | None, error: str | None) -> None:
        """Commit one case (replacing an earlier failure of the same key)."""
        self.record_many([case], [(metrics, error)])

    def record_many(
        self, cases: Sequence[Case], outcomes: Sequence[tuple[dict[str, float] | None, str | None]]
    ) -> None:
        """Commit several cases in one transaction (all or none), each ``(metrics, error)``."""
        now = dt.datetime.now(dt.UTC).isoformat()
        rows = [
            (
                case.key,
                case.index,
                json.dumps(case.overrides, default=str),
                "done" if error is None else "failed",
                None if metrics is None else json.dumps(metrics),
                error,
                now,
            )
            for case, (metrics, error) in zip(cases, outcomes, strict=True)
        ]
        with self._write_errors(), self._db:
            self._db.executemany(
                "INSERT OR REPLACE INTO cases"
                "(key, case_index, overrides, status, metrics, error, finished_at)"
                " VALUES (?, ?, ?, ?, ?, ?, ?)",
                rows,
            )

    def frame(self) -> pd.DataFrame:
        """One row per stored case: index, axis values, status, error, metrics, finished_at."""
        rows = []
        for key, index, overrides, status, metrics, error, finished in self._db.execute(
            "SELECT key, case_index, overrides, status, metrics, error, finished_at "
            "FROM cases ORDER BY case_index"
        ):
            row: dict[str, Any] = {
                "case": index,
                "key": key,
                "status": status,
                "error": error or "",
            }
            row.update(json.loads(overrides))
            row.update(json.loads(metrics) if metrics else {})
            row["finished_at"] = finished
            rows.append(row)
        return pd.DataFrame(rows)

    def dataset(self, spec: SweepSpec) -> xr.Dataset:
        """Labelled N-d results: dims are the axes (``cross``) or ``case`` (``zip``). Failed
        or missing cases are NaN and flagged by the ``status`` variable."""
        frame = self.frame()
        metric_cols = [
            c
            for c in frame.columns
            if c
            not in {"case", "key", "status", "error", "finished_at"} | {a.path for a in spec.axes}
        ]
        shape = spec.shape
        n = spec.n_cases
        status = np.full(n, "missing", dtype=object)
        data = {m: np.full(n, np.nan) for m in metric_cols}
        for _, row in frame.iterrows():
            i = int(row["case"])
            status[i] = row["status"]
            for m in metric_cols:
                value = row[m]
                data[m][i] = float(value) if value is not None and not pd.isna(value) else np.nan
        if spec.mode == "zip":
            dims: tuple[str, ...] = ("case",)
            coords: dict[str, Any] = {_dim(a.path): ("case", list(a.values)) for a in spec.axes}
        else:
            dims = tuple(_dim(a.path) for a in spec.axes)
            coords = {_dim(a.path): list(a.values) for a in spec.axes}
        variables: dict[str, Any] = {
            _dim(m): (dims, v.reshape(shape), {"long_name": m, "units": metric_units(m)})
            for m, v in data.items()
        }
        variables["status"] = (dims, status.astype(str).reshape(shape), {"units": "1"})
        # ("mode" would clash with the NetCDF writer's own attribute of that name)
        attrs = {("sweep_" + k if k == "mode" else k): v for k, v in self.meta().items()}
        return xr.Dataset(variables, coords=coords, attrs=attrs)


def _dim(path: str) -> str:
    """A NetCDF-valid name for a dotted path or metric (``random.acc_rms_g.max`` ->
    ``random__acc_rms_g__max``)."""
    return path.replace(".", "__")


def metric_units(metric: str) -> str:
    """The unit of a sweep metric from its name (``kind.name.location``): ``*_g`` in g,
    ``*_m`` in m, ``*_n_m`` in N m, ``*_hz`` in Hz, ``*_over_ystar`` and anything else
    dimensionless (UDUNITS ``1``)."""
    name = metric.split(".")[1] if "." in metric else metric
    for suffix, unit in (("_over_ystar", "1"), ("_n_m", "N m"), ("_g", "g"), ("_m", "m"),
                         ("_hz", "Hz")):  # fmt: skip
        if name.endswith(suffix):
            return unit
    return "1"


@dataclasses.dataclass(frozen=True)
class SweepSummary:
    total: int
    skipped: int
    done: int
    failed: int


#: evaluates several cases at once: resolved parameters -> one outcome per case, in order
EvaluateMany = Callable[[list[dict[str, Any]]], list[dict[str, float]]]
#: cases with the same (non-None) key may be evaluated together by an ``EvaluateMany``
BatchKey = Callable[[dict[str, Any]], Any]
Outcome = tuple[dict[str, float] | None, str | None]


@dataclasses.dataclass(frozen=True)
class Batching:
    """How a sweep evaluates cases together: cases with one ``key`` (None: alone) among the
    next ``lookahead`` pending ones go to ``evaluate_many`` in groups of up to ``size``;
    each group's results are committed in one transaction."""

    key: BatchKey
    evaluate_many: EvaluateMany
    size: int = 256
    lookahead: int = 4096


def _groups(pending: Iterator[Case], batching: Batching | None) -> Iterator[list[Case]]:
    """The pending cases as tasks: single cases, or groups that share a batch key."""
    if batching is None:
        for case in pending:
            yield [case]
        return
    buckets: dict[Any, list[Case]] = {}
    held = 0
    for case in pending:
        key = batching.key(case.resolved)
        if key is None:
            yield [case]
            continue
        bucket = buckets.setdefault(key, [])
        bucket.append(case)
        held += 1
        if len(bucket) >= batching.size:
            held -= len(bucket)
            yield buckets.pop(key)
        elif held >= batching.lookahead:
            largest = max(buckets, key=lambda k: len(buckets[k]))
            held -= len(buckets[largest])
            yield buckets.pop(largest)
    yield from buckets.values()


def _evaluate_task(
    evaluate: Evaluate, evaluate_many: EvaluateMany | None, resolved: list[dict[str, Any]]
) -> list[Outcome]:
    """Outcomes of one task; a failing batch falls back to its cases one by one (so that
    each failure is the case's own)."""
    if evaluate_many is not None and len(resolved) > 1:
        try:
            many = evaluate_many(resolved)
            return [({k: float(v) for k, v in m.items()}, None) for m in many]
        except Exception:  # a bad case in the batch: each case alone gives its own message
            pass
    return [_safe(evaluate, r) for r in resolved]


class _Committer:
    """Commits finished tasks (one transaction each) and counts them."""

    def __init__(self, store: ResultStore, todo: int | None, progress: Any) -> None:
        self.store, self.todo, self.progress = store, todo, progress
        self.done = self.failed = 0

    def __call__(self, cases: list[Case], outcomes: list[Outcome]) -> None:
        self.store.record_many(cases, outcomes)
        for _, error in outcomes:
            if error is None:
                self.done += 1
            else:
                self.failed += 1
            if self.progress:
                done = self.done + self.failed
                self.progress(done, max(self.todo or 0, done))


def run_sweep(
    cases: Iterable[Case],
    evaluate: Evaluate,
    store: ResultStore,
    *,
    executor: Literal["auto", "serial", "processes", "dask"] = "auto",
    workers: int = 2,
    scheduler: str | None = None,
    scheduler_timeout_s: float = 10.0,
    progress: Callable[[int, int], None] | None = None,
    batching: Batching | None = None,
) -> SweepSummary:
    """Run every case not yet finished in ``store``; commit each task as it completes.

    ``cases`` is consumed lazily (a :class:`CaseSequence` of 10^9 cases is never held in
    memory) and at most a few tasks per worker are in flight at once. A task is one case,
    or with ``batching`` a group of cases evaluated together (see :class:`Batching`) and
    committed in one transaction: a killed run loses at most the tasks in flight.
    ``executor="auto"``: Dask if ``scheduler`` is given, else in-process for up to 16
    cases and a local process pool of ``workers`` beyond. ``progress(finished, total)`` is
    called after each computed case (``total`` counts the cases not finished before).
    """
    finished = store.finished_keys()
    total = getattr(cases, "n_cases", None)
    if total is None and isinstance(cases, Sized):
        total = len(cases)
    counts = {"seen": 0, "skipped": 0}

    def pending_cases() -> Iterator[Case]:
        for case in cases:
            counts["seen"] += 1
            if case.key in finished:
                counts["skipped"] += 1
            else:
                yield case

    if executor == "auto":
        small = total is not None and total <= 16
        executor = "dask" if scheduler else ("serial" if small or workers <= 1 else "processes")
    commit = _Committer(store, None if total is None else total - len(finished), progress)
    tasks = _groups(pending_cases(), batching)
    many = None if batching is None else batching.evaluate_many
    if executor == "serial":
        for task in tasks:
            commit(task, _evaluate_task(evaluate, many, [c.resolved for c in task]))
    elif executor == "processes":
        _run_processes(tasks, evaluate, many, commit, workers)
    elif executor == "dask":
        _run_dask(tasks, evaluate, many, commit, workers, scheduler, scheduler_timeout_s)
    else:
        raise GuidewayValueError("executor", executor, "must be auto, serial, processes or dask")
    return SweepSummary(
        total=counts["seen"], skipped=counts["skipped"], done=commit.done, failed=commit.failed
    )


def _run_processes(
    tasks: Iterator[list[Case]],
    evaluate: Evaluate,
    many: EvaluateMany | None,
    commit: _Committer,
    workers: int,
) -> None:
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    window = max(1, 4 * workers)  # tasks in flight at once
    with ProcessPoolExecutor(max_workers=workers, initializer=_worker_ignores_sigint) as pool:
        in_flight: dict[Any, list[Case]] = {}
        exhausted = False
        try:
            while in_flight or not exhausted:
                while not exhausted and len(in_flight) < window:
                    task = next(tasks, None)
                    if task is None:
                        exhausted = True
                    else:
                        resolved = [c.resolved for c in task]
                        in_flight[pool.submit(_evaluate_task, evaluate, many, resolved)] = task
                if not in_flight:
                    break
                ready, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for fut in ready:
                    commit(in_flight.pop(fut), fut.result())
        except BaseException:
            # interrupted (Ctrl-C, SIGTERM) or failed: drop the queued tasks so that
            # leaving the pool waits for the tasks in flight only, not the whole sweep
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def _run_dask(
    tasks: Iterator[list[Case]],
    evaluate: Evaluate,
    many: EvaluateMany | None,
    commit: _Committer,
    workers: int,
    scheduler: str | None,
    timeout_s: float,
) -> None:
    if not scheduler:
        raise GuidewayValueError(
            "scheduler", scheduler, "the dask executor needs a scheduler address"
        )
    check_scheduler_address(scheduler)
    client_cls, dask_completed = require_distributed()
    try:
        client: Any = client_cls(scheduler, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise GuidewayValueError(
            "scheduler", scheduler,
            f"no Dask scheduler answered within {timeout_s:g} s ({type(exc).__name__})",
        ) from None  # fmt: skip
    try:
        by_key: dict[str, list[Case]] = {}

        def submit_next() -> Any:
            task = next(tasks, None)
            if task is None:
                return None
            fut = client.submit(_evaluate_task, evaluate, many, [c.resolved for c in task],
                                pure=False, key=f"case-{task[0].key}")  # fmt: skip
            by_key[fut.key] = task
            return fut

        first = [f for f in (submit_next() for _ in range(max(1, 4 * workers))) if f is not None]
        stream = dask_completed(first)
        for fut in stream:
            commit(by_key.pop(fut.key), fut.result())
            nxt = submit_next()
            if nxt is not None:
                stream.add(nxt)
    finally:
        client.close()


def check_scheduler_address(address: str) -> str:
    """Refuse a malformed Dask scheduler address (``tcp://host:8786``, ``tls://...``,
    ``inproc://...`` or ``host:port``) before trying to connect."""
    import re

    pattern = r"((tcp|tls|ws|wss|ucx)://)?[A-Za-z0-9._\-\[\]:]+:\d{1,5}|inproc://\S+"
    match = isinstance(address, str) and re.fullmatch(pattern, address.strip())
    port_ok = True
    if match and not address.startswith("inproc://"):
        port_ok = 0 < int(address.rsplit(":", 1)[1]) < 65536
    if not match or not port_ok:
        raise GuidewayValueError(
            "--scheduler", address,
            "must be a Dask scheduler address such as tcp://host:8786 (protocol tcp, tls, ws, "
            "wss or ucx; a host name or IP; a port 1-65535)",
        )  # fmt: skip
    return address.strip()


def require_distributed() -> tuple[Any, Any]:
    """``(Client, as_completed)`` of ``dask.distributed``, or a clear install message."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise MissingDependencyError(
            "--scheduler", "dask.distributed", "cluster", "running a sweep on a Dask cluster"
        ) from None
    return Client, dask_completed


def _worker_ignores_sigint() -> None:
    """Pool workers leave Ctrl-C to the parent (which commits and reports), so that a
    terminal's SIGINT to the whole process group prints no traceback per worker; one BLAS
    thread each (:mod:`guideway.studies.workers`)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    init_worker()


def _safe(
    evaluate: Evaluate, resolved: dict[str, Any]
) -> tuple[dict[str, float] | None, str | None]:
    """Run one case; a failure is returned as its message, never raised."""
    try:
        return {k: float(v) for k, v in evaluate(resolved).items()}, None
    except Exception as exc:  # a failing case is a recorded status, not a crashed sweep
        return None, f"{type(exc).__name__}: {exc}"
