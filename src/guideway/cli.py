"""Command line: ``guideway reference`` and ``guideway run SCENARIO.toml``.

Thin by design: parse, call :mod:`guideway.studies` / solvers, write files, show progress,
and turn every input error into one clear line on stderr with exit status 2.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import click

from guideway import __version__
from guideway.errors import GuidewayValueError, SolverError
from guideway.files import (
    OUTPUTS,
    atomic_output,
    check_output_file,
    no_room_reason,
    prepare_output_dir,
    safe_file_name,
)

if TYPE_CHECKING:
    from guideway.studies.reference import ReferenceStudyResult
    from guideway.studies.sweeps import ResultStore, SweepSpec

F = TypeVar("F", bound=Callable[..., Any])


class _Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (outputs in progress are discarded, not left half-written)."""


def _install_signal_handlers() -> dict[int, Any]:
    """SIGTERM interrupts like Ctrl-C (in this process only: pool workers keep the default);
    SIGXFSZ is ignored so that a file-size limit is an error (EFBIG) we report, not a kill."""
    main_pid = os.getpid()

    def on_sigterm(signum: int, frame: object) -> None:
        if os.getpid() != main_pid:  # a forked worker inherited this handler
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        raise _Terminated()

    saved: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        saved[signal.SIGTERM] = signal.signal(signal.SIGTERM, on_sigterm)
        if hasattr(signal, "SIGXFSZ"):
            saved[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    return saved


#: at most this many lines for one error on stderr
MAX_ERROR_LINES = 5


def _error_lines(text: str) -> list[str]:
    lines = [line for line in str(text).splitlines() if line.strip()] or ["(no message)"]
    if len(lines) > MAX_ERROR_LINES:
        lines = [*lines[: MAX_ERROR_LINES - 1], f"... ({len(lines) - MAX_ERROR_LINES + 1} more)"]
    return lines


def log_directory() -> Path:
    """Where tracebacks of internal errors go: ``$GUIDEWAY_LOG_DIR``, else
    ``<temporary folder>/guideway-logs``."""
    import os
    import tempfile

    return Path(os.environ.get("GUIDEWAY_LOG_DIR") or Path(tempfile.gettempdir()) / "guideway-logs")


def _write_log(exc: BaseException) -> Path | None:
    """Write the traceback of an unexpected error to a new log file; its path, or None."""
    import datetime as dt
    import os
    import traceback

    try:
        folder = log_directory()
        folder.mkdir(parents=True, exist_ok=True)
        stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%S")
        path = folder / f"guideway-{stamp}-{os.getpid()}.log"
        text = "".join(traceback.format_exception(exc))
        path.write_text(
            f"guideway {__version__}\ncommand: {' '.join(sys.argv)}\n\n{text}", encoding="utf-8"
        )
        return path
    except OSError:
        return None


def _internal_error(exc: BaseException) -> None:
    """Report a bug: one line with the log file's path, exit status 1."""
    log = _write_log(exc)
    first = (str(exc).splitlines() or [""])[0][:200]
    where = f"; the traceback is in {log}" if log else ""
    click.echo(
        f"internal error (a bug in guideway, please report it): "
        f"{type(exc).__name__}: {first}{where}",
        err=True,
    )
    sys.exit(1)


def _clean_errors(func: F) -> F:
    """The CLI's error policy (docs/errors_and_limits.md):

    * a user error (bad input, a model that cannot be solved as asked, a run beyond its
      limits, a missing optional dependency, a file that cannot be read or written) exits
      with status 2 and one to five lines naming the key, the value and what is allowed;
    * any other exception is a bug: exit status 1, one line, and the traceback in a log
      file whose path is printed (:func:`log_directory`); never a raw traceback;
    * Ctrl-C exits with status 130 and SIGTERM with 143, after an interruption or a full
      disk saying exactly which outputs are complete.
    """

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        OUTPUTS.reset()
        from guideway.studies.workers import one_blas_thread

        saved = _install_signal_handlers()
        try:
            with one_blas_thread():  # small matrices: BLAS threads only contend
                return func(*args, **kwargs)
        except (GuidewayValueError, SolverError) as exc:
            for i, line in enumerate(_error_lines(str(exc))):
                click.echo(("error: " if i == 0 else "") + line, err=True)
            sys.exit(2)
        except OSError as exc:
            reason = no_room_reason(exc)
            if reason is None and exc.filename is None:
                _internal_error(exc)
            where = f"{exc.filename}: " if exc.filename else ""
            click.echo(f"error: {where}{reason or exc.strerror}; {OUTPUTS.describe()}", err=True)
            sys.exit(2)
        except KeyboardInterrupt as exc:
            what = "terminated (SIGTERM)" if isinstance(exc, _Terminated) else "interrupted"
            click.echo(
                f"{what}: {OUTPUTS.describe()}; no partial file is left under a final name; "
                "rerun to finish",
                err=True,
            )
            sys.exit(143 if isinstance(exc, _Terminated) else 130)
        except (SystemExit, click.exceptions.Exit, click.ClickException, click.Abort):
            raise
        except Exception as exc:  # a bug: log it, say where, exit 1
            _internal_error(exc)
        finally:
            for signum, handler in saved.items():
                signal.signal(signum, handler)

    wrapper.__name__ = func.__name__
    wrapper.__doc__ = func.__doc__
    return wrapper  # type: ignore[return-value]


def _default_out(name: str) -> Path:
    """``results-<name>`` in the working folder, ``name`` made a safe single folder name."""
    return Path(f"results-{safe_file_name(name)}")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="guideway")
def main() -> None:
    """guideway: maglev vehicles on flexible, imperfect elevated guideways.

    \b
    Start here:
      guideway reference --out reference-study   recompute the published study
      guideway run my_case.toml --out results    your own vehicle on random roughness
    See README.md for the Python API and examples/ for scenario files.
    """


@main.command()
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("reference-study"),
    show_default=True,
    help="Folder for the report and CSV files.",
)
@click.option(
    "--only",
    default=None,
    metavar="LIST",
    help="Comma-separated tables and figures to compute: 3.1-3.4, 4.1-4.9, 5.1, 5.2 (Figs.), "
    "5.3 (Section 5.3 and Table 5.3); e.g. '3.1,4.7'. Table 1.1 and ph_cg_offset are always "
    "written.",
)
@click.option("--no-plots", is_flag=True, help="Skip the PNG figures.")
@click.option(
    "--resume",
    is_flag=True,
    help="Reuse the results an interrupted run already wrote to --out (same guideway "
    "version) and compute only the rest.",
)
@click.option("--quiet", "-q", is_flag=True, help="No progress output.")
@_clean_errors
def reference(out_dir: Path, only: str | None, no_plots: bool, resume: bool, quiet: bool) -> None:
    """Recompute the built-in reference study: [NMI92] Tables 1.1, 3.1-3.4, 4.1-4.9,
    Figs. 5.1/5.2, Section 5.3 and Table 5.3, and the [PH] c.g.-offset modes.

    Needs no input files. Writes table_*.csv and the other files of docs/outputs.md,
    comparison_*.csv (computed vs published, relative errors, tolerance), summary.csv,
    figures, report.md and the self-contained report.html. Each result is written as soon
    as it is finished; after an interruption (Ctrl-C) rerun with --resume to compute only
    what is missing.
    """
    from guideway.io.reference import ReferenceCheckpoint, write_reference_study
    from guideway.models.parameter_sets import NMI92_STANDARD_GRAVITY
    from guideway.studies.reference import parse_only, run_reference_study

    start = time.perf_counter()
    parse_only(only)  # reject a bad list before touching the folder
    prepare_output_dir(out_dir)

    from tqdm import tqdm

    bars: dict[str, Any] = {}

    def progress(label: str, done: int, total: int) -> None:
        """One progress bar with an ETA per long step (tables, figures, Section 5.3)."""
        if quiet:
            return
        bar = bars.get(label)
        if bar is None:
            bar = bars[label] = tqdm(total=total, desc=label, unit="run", dynamic_ncols=True)
        bar.update(done - bar.n)
        if done >= total:
            bar.close()

    checkpoint = ReferenceCheckpoint(
        out_dir, version=__version__, standard_gravity=NMI92_STANDARD_GRAVITY
    )
    finished = checkpoint.load() if resume else {}
    if resume:
        click.echo(
            f"Resuming: reusing {len(finished)} finished result(s) from {out_dir}"
            + (f" ({', '.join(finished)})" if finished else ""),
            err=True,
        )
    if not finished:
        checkpoint.start()
    try:
        result = run_reference_study(
            only=only, progress=progress, finished=finished, on_result=checkpoint.save
        )
    except KeyboardInterrupt as exc:
        for bar in bars.values():
            bar.close()
        done = ", ".join(checkpoint.finished) or "none"
        terminated = isinstance(exc, _Terminated)
        click.echo(
            f"{'terminated (SIGTERM)' if terminated else 'interrupted'}: finished results are "
            f"saved in {out_dir} ({done}); {OUTPUTS.describe()}; no partial file is left under "
            "a final name; no report was written. Run the same command with --resume to "
            "compute only the rest.",
            err=True,
        )
        sys.exit(143 if terminated else 130)
    report = write_reference_study(result, out_dir, plots=not no_plots)
    checkpoint.mark_complete()
    click.echo(
        f"Reference study written to {out_dir.resolve()} ({time.perf_counter() - start:.1f} s)"
    )
    click.echo(f"Report: {report.resolve()} (and {report.with_suffix('.md').name} beside it)")
    _echo_agreement(result)


def _echo_agreement(result: ReferenceStudyResult) -> None:
    """The agreement of each table (and of Section 5's check values) with the published
    values, one line each."""
    from guideway.studies.report_layout import section_5_summary

    if not (len(result.summary) or result.flexible):
        return
    click.echo("Agreement with published values:")
    for rec in result.summary.to_dict(orient="records"):
        if rec["published_rows"]:
            outside = int(rec["outside_tolerance"])
            documented = int(rec["documented_discrepancies"])
            tail = ""
            if outside:
                tail = f"; {outside} outside" + (
                    ", all documented publication discrepancies (docs/validation.md)"
                    if documented == outside
                    else f", {outside - documented} NOT documented"
                )
            click.echo(
                f"  Table {rec['table']}: {rec['published_rows']} values, median |rel. error| "
                f"{rec['median_abs_relative_error']:.2%}, "
                f"max {rec['max_abs_relative_error']:.2%}, "
                f"{rec['share_within_printed_digit']:.1%} within printed digit, "
                f"{rec['share_within_tolerance']:.1%} within tolerance "
                f"({rec['tolerance']}){tail}"
            )
        else:
            click.echo(
                f"  Table {rec['table']}: {rec['rows']} values computed (none published here)"
            )
    for rec in section_5_summary(result.flexible).to_dict(orient="records"):
        if rec["checks"]:
            click.echo(
                f"  {rec['name']}: {rec['within']} of {rec['checks']} quoted check values "
                f"within {rec['tolerance']} (max |rel. error| "
                f"{rec['max_abs_relative_error']:.1%}), compared with {rec['compared_with']}"
            )
        else:
            click.echo(f"  {rec['name']}: {rec['compared_with']}")


@main.command()
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Output folder (default: results-<scenario name>).",
)
@click.option("--plots/--no-plots", default=None, help="Write figures (overrides outputs.plots).")
@_clean_errors
def run(scenario: Path, out_dir: Path | None, plots: bool | None) -> None:
    """Run SCENARIO (TOML): a car or train on random roughness and/or span-periodic or
    measured profiles.

    \b
    Writes, as asked by the scenario (CSV and/or NetCDF):
      rms_random, third_octave, comfort.csv     [roughness]
      rms_periodic, peak_periodic, period_history   span-periodic [[profile]]
      rms_combined                              both of the above
      rms_measured, peak_measured, history_measured   a measured profile
      rms_coupled, peak_coupled, history_coupled, deflection_coupled,
      third_octave_coupled, comfort_coupled.csv  a flexible [guideway] (coupled run,
                                                 with sampled [roughness] if given)
      magnet_summary.csv, events.csv, magnet_history   [magnets] (nonlinear EMS/EDS
                                                 runs; touchdown events; docs/magnets.md)
    Figures with plots = true (or --plots). Files: docs/outputs.md.
    """
    from guideway.io.runner import run_scenario
    from guideway.io.scenario import load_scenario

    sc = load_scenario(scenario)
    out = prepare_output_dir(out_dir or _default_out(sc.name))
    summary = run_scenario(sc, out, plots=plots)
    g = sc.outputs.standard_gravity
    click.echo(f"Scenario '{sc.name}': {sc.operation.speed_m_per_s:g} m/s")
    labels = {
        "rms_random": "rigid guideway, random roughness (frequency domain)",
        "rms_periodic": "rigid guideway, span-periodic profile (steady state)",
        "rms_combined": "rigid guideway, random + span-periodic",
        "rms_measured": "rigid guideway, measured profile (time domain)",
    }
    for name, frame in summary.rms.items():
        if not name.startswith("rms") or name == "rms_coupled":
            continue
        acc = frame[frame["quantity"] == "acceleration"]
        gap = frame[frame["quantity"] == "gap"]
        click.echo(f"  {name} ({labels.get(name, name)}):")
        for car, loc, x, value in zip(
            acc["car"], acc["location"], acc["x_m"], acc["value"], strict=True
        ):
            click.echo(
                f"    car {car} {loc!s:>8} (x = {float(x):+.3g} m): "
                f"RMS acceleration {float(value) / g:.4f} g"
            )
        click.echo(f"    largest RMS gap variation: {float(gap['value'].max()) * 100:.3f} cm")
    if summary.comfort is not None:
        worst = float(summary.comfort["worst_ratio"].max())
        verdict = (
            "passes" if bool(summary.comfort["passes_iso2631_reduced_comfort"].all()) else "FAILS"
        )
        click.echo(
            f"  ISO 2631 reduced comfort (1 h, 1-80 Hz) of the rigid-guideway random run: "
            f"worst band ratio {worst:.3f} ({verdict})"
        )
    if summary.flexible is not None:
        _echo_flexible(summary, g)
    if summary.magnets is not None:
        _echo_magnets(summary)
    for note in summary.notes:
        click.echo(f"  {note}")
    click.echo(f"Wrote {', '.join(str(p) for p in summary.written)}")


def _mm(length_m: float) -> str:
    """A length in millimetres to the micrometre, without a "-0.000" for a gap that an
    event search left a rounding error below zero."""
    return f"{round(length_m * 1000, 3) + 0.0:.3f} mm"


def _echo_magnets(summary: object) -> None:
    """The magnet runs: per speed, car and suspension the gap statistics, and every
    touchdown event (the run stopped there)."""
    frame = summary.magnets  # type: ignore[attr-defined]
    events = summary.events  # type: ignore[attr-defined]
    for rec in frame.to_dict(orient="records"):
        click.echo(
            f"  magnets ({rec['type']}) at {rec['speed_m_per_s']:g} m/s, {rec['car']} "
            f"{rec['suspension']}: nominal gap {_mm(rec['nominal_gap_m'])}, minimum "
            f"{_mm(rec['min_gap_m'])} at x = {rec['position_m']:.4g} m, largest "
            f"deviation {rec['gap_deviation_over_nominal_max']:.1%} of nominal; peak body "
            f"acceleration {rec['body_acc_peak_g']:.4f} g"
        )
    if events is None or events.empty:
        click.echo("  no touchdown")
        return
    for rec in events.to_dict(orient="records"):
        at = f" at {rec['speed_m_per_s']:g} m/s" if "speed_m_per_s" in rec else ""
        click.echo(
            f"  TOUCHDOWN{at}: {rec['car']} {rec['suspension']} at t = {rec['time_s']:.4f} s, "
            f"x = {rec['position_m']:.3f} m, gap {_mm(rec['gap_m'])}; that run "
            "stopped there (events.csv)"
        )


def _echo_flexible(summary: object, g: float) -> None:
    """The coupled run's own results: deflection, amplification, moment, accelerations and
    comfort, all of that one run."""
    f = summary.flexible  # type: ignore[attr-defined]
    points = summary.flexible_points  # type: ignore[attr-defined]
    rms = summary.rms.get("rms_coupled")  # type: ignore[attr-defined]
    click.echo(
        f"  coupled run on the flexible guideway ({f['n_beams']} beams, y* = "
        f"{f['y_star_m'] * 100:.3g} cm, f* = {f['f_star_hz']:.3g} Hz, "
        f"V_c = {f['crossing_frequency_ratio']:.3f}; roughness sample: {f['roughness_sample']}):"
    )
    click.echo(
        f"    maximum midspan deflection {f['max_deflection_m'] * 1000:.3f} mm "
        f"= {f['max_deflection_over_ystar']:.3f} y* (midspan x = "
        f"{f['max_deflection_midspan_x_m']:g} m)"
    )
    click.echo(
        f"    dynamic amplification {f['dynamic_amplification']:.3f} (quasi-static maximum "
        f"{f['static_max_deflection_m'] * 1000:.3f} mm)"
    )
    click.echo(f"    maximum midspan bending moment {f['max_moment_n_m'] / 1e3:.1f} kN m")
    for rec in points.to_dict(orient="records"):
        ratio = rec.get("iso2631_worst_ratio")
        tail = "" if ratio is None else f", ISO 2631 worst ratio {ratio:.3f}"
        click.echo(
            f"    car {rec['car']} {rec['location']!s:>8} (x = {float(rec['x_m']):+.3g} m): "
            f"RMS acceleration {rec['acc_rms_g']:.4f} g, peak {rec['acc_peak_g']:.4f} g{tail}"
        )
    if rms is not None:
        gap = rms[rms["quantity"] == "gap"]
        click.echo(f"    largest RMS gap variation: {float(gap['value'].max()) * 100:.3f} cm")
    if "comfort_worst_ratio" in f:
        verdict = "passes" if f["comfort_passes"] == "True" else "FAILS"
        click.echo(
            f"    ISO 2631 reduced comfort (1 h, 1-80 Hz) of this coupled run "
            f"(t = {f['comfort_window_s']} s, whole train on the guideway): worst band ratio "
            f"{f['comfort_worst_ratio']:.3f} at {f['comfort_worst_band_hz']:g} Hz, "
            f"{f['comfort_governing']} ({verdict})"
        )


@main.command()
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Output folder (default: results-<scenario name>).",
)
@_clean_errors
def tolerance(scenario: Path, out_dir: Path | None) -> None:
    """Largest tolerable amplitude of each span-periodic [[profile]] of SCENARIO for the ride
    limit [tolerance] acc_limit_g (default 0.04 g RMS anywhere on the train) and, if given,
    the gap limit gap_limit_m. Writes tolerance.csv.
    """
    from guideway.io.runner import run_tolerance
    from guideway.io.scenario import load_scenario

    sc = load_scenario(scenario)
    out = prepare_output_dir(out_dir or _default_out(sc.name))
    table, written = run_tolerance(sc, out)
    click.echo(
        f"Scenario '{sc.name}': limit {sc.tolerance.acc_limit_g:g} g RMS"
        + (f", gap {sc.tolerance.gap_limit_m:g} m RMS" if sc.tolerance.gap_limit_m else "")
    )
    for rec in table.to_dict(orient="records"):
        click.echo(
            f"  {rec['profile']}: largest {rec['amplitude_field']} = {rec['amplitude']:.4g} "
            f"(governed by {rec['governing_constraint']} at car {rec['governing_car']} "
            f"{rec['governing_location']}; RMS {rec['acc_rms_g']:.4f} g, "
            f"gap {rec['gap_rms_m'] * 100:.3f} cm)"
        )
    click.echo(f"Wrote {', '.join(str(p) for p in written)}")


@main.command()
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option(
    "--store",
    "store_path",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="SQLite results store (created or resumed).",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 256),
    default=2,
    show_default=True,
    help="Local worker processes.",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="An existing Dask scheduler, e.g. tcp://host:8786.",
)
@click.option("--serial", is_flag=True, help="Run in this process (no pool).")
@click.option("--yes", is_flag=True, help="Confirm a sweep larger than [sweep] max_cases.")
@click.option(
    "--export",
    "export_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Also write results.nc, results.parquet and results.csv here.",
)
@click.option(
    "--new-store",
    is_flag=True,
    help="The store holds another sweep's results: discard them and run this sweep in it "
    "(without this flag such a store is refused).",
)
@click.option("--quiet", "-q", is_flag=True, help="No progress bar (for logs).")
@_clean_errors
def sweep(
    scenario: Path,
    store_path: Path,
    workers: int,
    scheduler: str | None,
    serial: bool,
    yes: bool,
    export_dir: Path | None,
    new_store: bool,
    quiet: bool,
) -> None:
    """Run the [sweep] of SCENARIO (a scenario plus [[sweep.axis]] entries), resumably.

    Every finished case is committed to the store at once; rerunning skips finished cases
    (failed ones are retried). A store belongs to one sweep: another sweep on it is refused
    unless --new-store is given; a second sweep writing to the same store at once stops with
    a message. Exit status 3 if some cases failed (they are recorded with their message),
    0 otherwise.
    """
    from tqdm import tqdm

    from guideway.io.sweep_cases import BATCHING, evaluate_case, load_sweep
    from guideway.studies.sweeps import (
        ResultStore,
        check_scheduler_address,
        require_distributed,
        run_sweep,
    )

    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)
        require_distributed()  # a missing dask.distributed is reported before any work
    base, spec, text = load_sweep(scenario)
    click.echo(f"Sweep '{base['name']}': {spec.n_cases} cases ({spec.mode} of "
               f"{' x '.join(str(n) for n in spec.shape)}) -> {store_path}")  # fmt: skip
    if spec.n_cases > spec.max_cases and not yes:
        raise GuidewayValueError(
            "sweep.max_cases", spec.max_cases, _TOO_MANY_CASES.format(spec.n_cases)
        )
    if export_dir is not None:
        prepare_output_dir(export_dir, "--export")
    cases = spec.cases(base)  # lazy: one case at a time
    with ResultStore(store_path) as store:
        store.bind_sweep(spec.digest(base), keys=(c.key for c in cases), new_store=new_store)
        store.set_meta(toolkit_version=__version__, scenario=text, sweep_mode=spec.mode,
                       sweep_axes=",".join(a.path for a in spec.axes))  # fmt: skip
        bar = tqdm(total=spec.n_cases, disable=quiet, unit="case", dynamic_ncols=True)
        bar.update(min(len(store.finished_keys()), spec.n_cases))

        def progress(done: int, total: int) -> None:
            bar.update(1)

        executor: Literal["auto", "serial", "processes", "dask"] = (
            "serial" if serial else ("dask" if scheduler else "auto")
        )
        try:
            summary = run_sweep(
                cases, evaluate_case, store, executor=executor, workers=workers,
                scheduler=scheduler, progress=progress, batching=BATCHING,
            )  # fmt: skip
        except KeyboardInterrupt:
            bar.close()
            n_done = len(store.finished_keys() & {c.key for c in cases})
            click.echo(
                f"{n_done} of {spec.n_cases} case(s) are finished and committed to "
                f"{store_path}; rerun the same command to compute only the rest",
                err=True,
            )
            raise
        bar.close()
        click.echo(f"done {summary.done}, skipped (already finished) {summary.skipped}, "
                   f"failed {summary.failed} of {summary.total}")  # fmt: skip
        if export_dir is not None:
            _export_sweep(store, spec, export_dir)
    if summary.failed:
        click.echo(
            f"{summary.failed} case(s) failed; see the 'error' column of the store", err=True
        )
        sys.exit(3)


_TOO_MANY_CASES = (
    "the sweep has {} cases, more than max_cases; raise max_cases in [sweep] or rerun with "
    "--yes to confirm"
)


def _export_sweep(store: ResultStore, spec: SweepSpec, export_dir: Path) -> None:
    """results.nc (labelled over the sweep's axes), results.parquet and results.csv."""
    ds = store.dataset(spec)
    frame = store.frame()
    with atomic_output(export_dir / "results.nc") as tmp:
        ds.to_netcdf(tmp, engine="scipy")
    with atomic_output(export_dir / "results.parquet") as tmp:
        frame.to_parquet(tmp, index=False)
    with atomic_output(export_dir / "results.csv") as tmp:
        frame.to_csv(tmp, index=False)
    click.echo(f"Exported to {export_dir}")


@main.command()
@click.argument("source", type=click.Path(path_type=Path))
@click.option(
    "--out",
    "out_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="HTML file to write (default: beside the source).",
)
@_clean_errors
def report(source: Path, out_path: Path | None) -> None:
    """Write one self-contained HTML report for SOURCE: a sweep results store, a folder
    written by `guideway run` on a [magnets] scenario (touchdowns, minimum gap, current and
    voltage, gap exceedance), or a folder written by `guideway reference` (figures
    embedded, no external resources)."""
    from guideway.io.html_report import write_report

    if out_path is not None:
        check_output_file(out_path)
    target = write_report(source, out_path)
    click.echo(f"Report: {target.resolve()}")


if __name__ == "__main__":  # pragma: no cover
    main()
