"""Command line: ``guideway reference`` and ``guideway run SCENARIO.toml``.

Thin by design: parse, call :mod:`guideway.studies` / solvers, write files, show progress,
and turn every input error into one clear line on stderr with exit status 2.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from guideway import __version__
from guideway.errors import GuidewayValueError, SolverError

F = TypeVar("F", bound=Callable[..., Any])


def _clean_errors(func: F) -> F:
    """Print input and solver errors as one line and exit 2, never a traceback."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except (GuidewayValueError, SolverError) as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)
        except KeyboardInterrupt:
            click.echo("interrupted: files already written are complete; rerun to finish", err=True)
            sys.exit(130)

    wrapper.__name__ = func.__name__
    wrapper.__doc__ = func.__doc__
    return wrapper  # type: ignore[return-value]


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
    help="Comma-separated tables, e.g. '3.1,3.3' (Table 1.1 and ph_cg_offset are always written).",
)
@click.option("--no-plots", is_flag=True, help="Skip the PNG figures.")
@click.option("--quiet", "-q", is_flag=True, help="No progress output.")
@_clean_errors
def reference(out_dir: Path, only: str | None, no_plots: bool, quiet: bool) -> None:
    """Recompute the built-in reference study ([NMI92] Tables 1.1, 3.1-3.4; [PH] modes).

    Needs no input files. Writes table_*.csv (OUTPUTS.md), comparison_*.csv (computed vs
    published with relative errors), summary.csv, figures and report.md.
    """
    from guideway.io.reference import write_reference_study
    from guideway.studies.reference import run_reference_study

    start = time.perf_counter()

    def progress(label: str, done: int, total: int) -> None:
        if not quiet:
            click.echo(f"  {label}: {done}/{total} designs", err=True)

    result = run_reference_study(only=only, progress=progress)
    report = write_reference_study(result, out_dir, plots=not no_plots)
    click.echo(
        f"Reference study written to {out_dir.resolve()} ({time.perf_counter() - start:.1f} s)"
    )
    click.echo(f"Report: {report.resolve()}")
    if result.skipped:
        click.echo(f"Not computed by this version: Tables {', '.join(result.skipped)}")
    if len(result.summary):
        click.echo("Agreement with published values (within one unit of the printed digit):")
        for rec in result.summary.to_dict(orient="records"):
            if rec["published_rows"]:
                click.echo(
                    f"  Table {rec['table']}: {rec['published_rows']} values, median |rel. error| "
                    f"{rec['median_abs_relative_error']:.2%}, "
                    f"max {rec['max_abs_relative_error']:.2%}, "
                    f"{rec['share_within_printed_digit']:.1%} within printed digit"
                )
            else:
                click.echo(
                    f"  Table {rec['table']}: {rec['rows']} values computed (none published here)"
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
    """
    from guideway.io.runner import run_scenario
    from guideway.io.scenario import load_scenario

    sc = load_scenario(scenario)
    out = out_dir or Path(f"results-{sc.name}")
    summary = run_scenario(sc, out, plots=plots)
    g = sc.outputs.standard_gravity
    click.echo(f"Scenario '{sc.name}': {sc.operation.speed_m_per_s:g} m/s")
    for name, frame in summary.rms.items():
        if not name.startswith("rms"):
            continue
        acc = frame[frame["quantity"] == "acceleration"]
        gap = frame[frame["quantity"] == "gap"]
        click.echo(f"  {name}:")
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
        click.echo(f"  ISO 2631 reduced comfort (1 h): worst band ratio {worst:.3f} ({verdict})")
    click.echo(f"Wrote {', '.join(str(p) for p in summary.written)}")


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
    out = out_dir or Path(f"results-{sc.name}")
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


if __name__ == "__main__":  # pragma: no cover
    main()
