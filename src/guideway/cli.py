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
    """Run SCENARIO (TOML): a car or train on random roughness.

    Writes rms.csv/.nc (RMS of every output over the band) and, with
    outputs.third_octave, third_octave.csv/.nc and comfort.csv (ISO 2631 check).
    """
    from guideway.io.results import dataset_to_frame, write_dataset
    from guideway.io.scenario import load_scenario
    from guideway.metrics.ride import comfort_assessment, third_octave_rms
    from guideway.solvers.random import RandomResponseSolver

    sc = load_scenario(scenario)
    out = out_dir or Path(f"results-{sc.name}")
    out.mkdir(parents=True, exist_ok=True)
    solver = RandomResponseSolver(band_hz=sc.outputs.band_hz, points_m=tuple(sc.outputs.points_m))
    response = solver.solve(
        sc.vehicle_model(), speed_m_per_s=sc.operation.speed_m_per_s, roughness=sc.roughness_model()
    )
    g = sc.outputs.standard_gravity
    written = write_dataset(response.rms, out / "rms", list(sc.outputs.formats))
    rms = dataset_to_frame(response.rms)
    acc = rms[rms["quantity"] == "acceleration"]
    click.echo(
        f"Scenario '{sc.name}': {sc.operation.speed_m_per_s:g} m/s, band {sc.outputs.band_hz} Hz"
    )
    for car, loc, x, value in zip(
        acc["car"], acc["location"], acc["x_m"], acc["value"], strict=True
    ):
        click.echo(
            f"  car {car} {loc!s:>8} (x = {float(x):+.3g} m): "
            f"RMS acceleration {float(value) / g:.4f} g"
        )
    gaps = rms[rms["quantity"] == "gap"]
    click.echo(f"  largest RMS gap variation: {gaps['value'].max() * 100:.3f} cm")
    if sc.outputs.third_octave:
        bands = third_octave_rms(response)
        written += write_dataset(bands, out / "third_octave", list(sc.outputs.formats))
        comfort = comfort_assessment(bands)
        worst = comfort["worst_ratio"]
        cf = worst.to_dataframe(name="worst_ratio").reset_index()
        cf["worst_band_nominal_hz"] = comfort["worst_band_nominal_hz"].values
        cf["passes_iso2631_reduced_comfort"] = comfort["passes_all"].values
        cf.to_csv(out / "comfort.csv", index=False)
        written.append(out / "comfort.csv")
        click.echo(
            f"  ISO 2631 reduced comfort (1 h): worst band ratio {float(worst.max()):.3f} "
            f"({'passes' if bool(comfort['passes_all'].all()) else 'FAILS'})"
        )
        if sc.outputs.plots if plots is None else plots:
            import matplotlib.pyplot as plt
            import pandas as pd

            from guideway.plots.ride import plot_third_octave

            spec = pd.DataFrame(
                {
                    "design": sc.name,
                    "nominal_hz": bands.nominal_hz.values,
                    "acc_rms_m_s2": bands.acceleration.isel(point=0).values,
                    "gap_rms_m": bands.gap.isel(suspension=0).values,
                    "iso2631_boundary_m_s2": comfort.boundary.values,
                }
            )
            fig, _ = plot_third_octave(spec, title=f"{sc.name}: c.g. acceleration and front gap")
            fig.savefig(out / "third_octave.png", dpi=130)
            plt.close(fig)
            written.append(out / "third_octave.png")
    click.echo(f"Wrote {', '.join(str(p) for p in written)}")


if __name__ == "__main__":  # pragma: no cover
    main()
