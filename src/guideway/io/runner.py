"""Run a scenario file and write its results (used by ``guideway run`` / ``guideway tolerance``).

What a scenario asks for decides what is computed:

* ``[roughness]`` -- RMS over the band of every output, one-third-octave spectra and the
  ISO 2631 check (``rms_random``, ``third_octave``, ``comfort``);
* ``[comfort]`` (with ``[roughness]``) -- ``comfort_standards.csv``: ISO 2631-1 ``Wk``
  RMS and label, EN 12299 ``Wb`` RMS, ``aZP95`` and simplified vertical-only ``N_MV``,
  Sperling ``Wz`` for every body point (:func:`guideway.metrics.comfort_frequency_domain`);
* span-periodic ``[[profile]]`` entries (summed) -- the periodic steady state: RMS and peak
  over one period and one period of time history (``rms_periodic``, ``peak_periodic``,
  ``period_history``);
* with both: ``rms_combined = sqrt(rms_random^2 + rms_periodic^2)`` (a deterministic periodic
  response and a stationary random one are uncorrelated over a long run);
* a ``measured`` profile -- a time-domain run across it (plus any periodic profiles), from
  the rear suspension on its first sample to the front one on its last (``rms_measured``,
  ``peak_measured``, ``history_measured``);
* a flexible ``[guideway]`` -- the coupled run over the span-periodic profiles and, with
  ``[roughness]``, one sampled realisation of it (``RandomRoughness.sample``, ``seed``):
  ``rms_coupled``, ``peak_coupled``, ``history_coupled``, ``deflection_coupled`` (maximum
  midspan deflection, ``/y*``, dynamic amplification over the quasi-static deflection of
  the same train, bending moment) and the ISO 2631 comfort of that same run
  (``third_octave_coupled``, ``comfort_coupled.csv``) (docs/models.md §6).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from guideway.errors import GuidewayValueError, ScenarioError, SolverError
from guideway.files import atomic_output, prepare_output_dir
from guideway.io.magnet_scenario import run_magnets
from guideway.io.pipeline import ScenarioResult, single_profile_scenario, solve_scenario
from guideway.io.results import dataset_to_frame, write_dataset
from guideway.io.scenario import Scenario
from guideway.metrics.comfort import comfort_frequency_domain
from guideway.metrics.ride import comfort_assessment, history_third_octave_rms, third_octave_rms
from guideway.models.beams import Guideway
from guideway.models.equations import assemble
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledResponse, static_reactions
from guideway.studies.tolerance import tolerance_from_response

__all__ = ["RunSummary", "run_scenario", "run_tolerance"]


@dataclasses.dataclass(frozen=True)
class RunSummary:
    """What a run computed (tidy frames) and which files it wrote."""

    rms: dict[str, pd.DataFrame]
    comfort: pd.DataFrame | None
    written: list[Path]
    #: the coupled run on a flexible guideway: scalars (``max_deflection_m``, ...) or None
    flexible: dict[str, float | str] | None = None
    #: per point of the coupled run: RMS and peak acceleration [g], ISO 2631 worst ratio
    flexible_points: pd.DataFrame | None = None
    #: one line per run saying how long it ran (e.g. across a measured profile)
    notes: list[str] = dataclasses.field(default_factory=list)
    #: ``[magnets]`` runs: per speed, car and suspension (``magnet_summary.csv``), or None
    magnets: pd.DataFrame | None = None
    #: ``[magnets]`` runs: the touchdown events (``events.csv``; empty if none), or None
    events: pd.DataFrame | None = None


def run_scenario(sc: Scenario, out: Path, *, plots: bool | None = None) -> RunSummary:
    """Compute everything the scenario asks for (:func:`guideway.io.pipeline.solve_scenario`,
    or the magnet runs of ``[magnets]``) and write it to ``out`` (each file written
    atomically: a file under its final name is always complete)."""
    prepare_output_dir(out)
    want_plots = sc.outputs.plots if plots is None else plots
    if sc.magnets is not None:
        return _run_magnets(sc, out, want_plots)
    result = solve_scenario(sc)
    formats: list[str] = list(sc.outputs.formats)
    written: list[Path] = []
    computed = result.rms()
    # files in the order: random, then coupled or periodic (and combined), then measured
    datasets: dict[str, xr.Dataset] = {}
    notes: list[str] = []
    if "rms_random" in computed:
        datasets["rms_random"] = computed["rms_random"]
    comfort_frame = _random_outputs(sc, result, out, want_plots, written)
    flexible_summary = flexible_points = None
    if result.guideway is not None and result.coupled is not None:
        flexible_summary, flexible_points = _coupled_outputs(
            sc, result, out, want_plots, written, datasets
        )
    elif result.periodic is not None:
        _periodic_outputs(sc, result, out, want_plots, written, datasets)
    if result.measured is not None:
        notes.append(_measured_outputs(sc, result, out, written, datasets))
    rms: dict[str, pd.DataFrame] = {}
    for name, ds in datasets.items():
        written += write_dataset(_finite(name, ds), out / name, formats)
        rms[name] = dataset_to_frame(ds)
    return RunSummary(
        rms=rms, comfort=comfort_frame, written=written, notes=notes,
        flexible=flexible_summary, flexible_points=flexible_points,
    )  # fmt: skip


def _write_csv(frame: pd.DataFrame, path: Path, written: list[Path]) -> None:
    with atomic_output(path) as tmp:
        frame.to_csv(tmp, index=False)
    written.append(path)


def _random_outputs(
    sc: Scenario, result: ScenarioResult, out: Path, want_plots: bool, written: list[Path]
) -> pd.DataFrame | None:
    """Third-octave bands, the ISO 2631 check and the comfort standards of the random run;
    the comfort frame (or None)."""
    response = result.random
    if response is None:
        return None
    comfort_frame = None
    if sc.outputs.third_octave:
        bands = third_octave_rms(response)
        written += write_dataset(
            _finite("third_octave", bands), out / "third_octave", list(sc.outputs.formats)
        )
        comfort = comfort_assessment(bands)
        comfort_frame = comfort["worst_ratio"].to_dataframe(name="worst_ratio").reset_index()
        comfort_frame["worst_band_nominal_hz"] = comfort["worst_band_nominal_hz"].values
        comfort_frame["passes_iso2631_reduced_comfort"] = comfort["passes_all"].values
        _write_csv(comfort_frame, out / "comfort.csv", written)
        if want_plots:
            written.append(_third_octave_plot(plain_text(sc.name), bands, comfort, out))
    if sc.comfort is not None:
        standards = comfort_frequency_domain(response, standards=sc.comfort.standards)
        _write_csv(standards.to_dataframe().reset_index(), out / "comfort_standards.csv", written)
    return comfort_frame


def _coupled_outputs(
    sc: Scenario, result: ScenarioResult, out: Path, want_plots: bool, written: list[Path],
    datasets: dict[str, xr.Dataset],
) -> tuple[dict[str, float | str], pd.DataFrame]:  # fmt: skip
    """The coupled run's files; its summary scalars and per-point table."""
    coupled, flexible, vehicle = result.coupled, result.guideway, result.vehicle
    assert coupled is not None
    assert flexible is not None
    formats: list[str] = list(sc.outputs.formats)
    sample = result.roughness_sample
    sample_note = (
        f"{sample.name}, seed {sc.roughness.seed if sc.roughness else 0}" if sample else ""
    )
    datasets["rms_coupled"] = result.rms()["rms_coupled"]
    datasets["peak_coupled"] = coupled.peak
    g = sc.outputs.standard_gravity
    deflection, summary = _deflection_summary(
        coupled, vehicle, flexible, g, sc.operation.speed_m_per_s
    )
    summary["roughness_sample"] = sample_note or "none"
    written += write_dataset(
        _finite("deflection_coupled", deflection), out / "deflection_coupled", formats
    )
    if coupled.history is None:
        return summary, _point_table(coupled, None, g)
    written += write_dataset(
        _finite("history_coupled", coupled.history), out / "history_coupled", formats
    )
    on_beams = _time_on_guideway(coupled.history, vehicle, flexible)
    bands = history_third_octave_rms(
        coupled.history, start_s=on_beams[0], end_s=on_beams[1],
        low_hz=sc.outputs.band_hz[0], high_hz=sc.outputs.band_hz[1],
    )  # fmt: skip
    comfort_c = comfort_assessment(bands)
    written += write_dataset(
        _finite("third_octave_coupled", bands), out / "third_octave_coupled", formats
    )
    _write_csv(_comfort_frame(comfort_c), out / "comfort_coupled.csv", written)
    gov = int(comfort_c.attrs["governing_point"])
    summary.update(
        comfort_worst_ratio=float(comfort_c.worst_ratio.max()),
        comfort_worst_band_hz=float(comfort_c.worst_band_nominal_hz[gov]),
        comfort_governing=f"car {int(bands.point_car[gov])} {bands.point_location.values[gov]!s}",
        comfort_passes=str(bool(comfort_c.passes_all.all())),
        comfort_window_s=f"{on_beams[0]:.3f}-{on_beams[1]:.3f}",
    )
    if want_plots:
        y_star = float(summary["y_star_m"])
        written += _coupled_plots(plain_text(sc.name), coupled, y_star, g, out, bands, comfort_c)
    return summary, _point_table(coupled, comfort_c, g)


def _periodic_outputs(
    sc: Scenario, result: ScenarioResult, out: Path, want_plots: bool, written: list[Path],
    datasets: dict[str, xr.Dataset],
) -> None:  # fmt: skip
    assert result.periodic is not None
    computed = result.rms()
    history = result.periodic.time_history()
    datasets["rms_periodic"] = computed["rms_periodic"]
    datasets["peak_periodic"] = history.peak
    if "rms_combined" in computed:
        datasets["rms_combined"] = computed["rms_combined"]
    written += write_dataset(
        _finite("period_history", history.history), out / "period_history",
        list(sc.outputs.formats),
    )  # fmt: skip
    periodic = sc.periodic_profile()
    if want_plots and periodic is not None:
        from guideway.plots.periodic import plot_period

        fig, _ = plot_period(history.history, periodic, title=f"{plain_text(sc.name)}: one period")
        with atomic_output(out / "period.png") as tmp:
            fig.savefig(tmp, dpi=130, format="png")
        _release(fig)
        written.append(out / "period.png")


def _measured_outputs(
    sc: Scenario, result: ScenarioResult, out: Path, written: list[Path],
    datasets: dict[str, xr.Dataset],
) -> str:  # fmt: skip
    """The measured-profile run's files; the note saying how long it ran."""
    run, profile = result.measured, result.measured_profile
    assert run is not None
    assert profile is not None
    speed = sc.operation.speed_m_per_s
    times = run.history["time"].values
    datasets["rms_measured"] = result.rms()["rms_measured"]
    datasets["peak_measured"] = run.peak
    written += write_dataset(
        _finite("history_measured", run.history), out / "history_measured",
        list(sc.outputs.formats),
    )  # fmt: skip
    return (
        f"measured profile: ran {run.duration_s:.6g} s ({speed * run.duration_s:.6g} m), "
        f"from the rear suspension on the first sample ({profile.start_m:g} m) to the "
        f"front one on the last ({profile.end_m:g} m); {times.size - 1} steps of "
        f"{run.time_step_s:.4g} s, the last {times[-1] - times[-2]:.4g} s"
    )


def _run_magnets(sc: Scenario, out: Path, want_plots: bool) -> RunSummary:
    """The ``[magnets]`` runs: ``magnet_summary.csv`` (per speed, car and suspension: gap
    statistics against the nominal gap, current, voltage demand, drag, body acceleration,
    touchdown), ``events.csv`` (always written; empty without touchdown) and
    ``magnet_history`` (the operation speed's run)."""
    res = run_magnets(sc)
    written: list[Path] = []
    _write_csv(res.summary, out / "magnet_summary.csv", written)
    _write_csv(res.events, out / "events.csv", written)
    run = res.runs[res.speed_m_per_s]
    history = run.result.reset_coords(["suspension_car", "suspension_in_car"], drop=True)
    written += write_dataset(
        _finite("magnet_history", history), out / "magnet_history", list(sc.outputs.formats)
    )
    if want_plots:
        from guideway.plots.magnets import plot_gaps

        fig, _ = plot_gaps(run, title=f"{plain_text(sc.name)}: magnet gaps")
        with atomic_output(out / "magnet_gaps.png") as tmp:
            fig.savefig(tmp, dpi=130, format="png")
        _release(fig)
        written.append(out / "magnet_gaps.png")
    notes = [
        f"magnet run at {v:g} m/s ({sc.magnets.model if sc.magnets else ''}): "
        f"{'stopped at a TOUCHDOWN' if r.touchdown else 'no touchdown'}, "
        f"{r.result.attrs['end_time_s']:.4g} of {r.result.attrs['requested_duration_s']:.4g} s"
        for v, r in res.runs.items()
    ]
    return RunSummary(
        rms={}, comfort=None, written=written, notes=notes, magnets=res.summary, events=res.events
    )


def _static_max_deflection(vehicle: Train, guideway: Guideway, g: float) -> float:
    """Largest quasi-static midspan deflection [m] of the first beam under the train's static
    weights (pads as in the coupled run, the same modes) as the train moves across it."""
    model = assemble(vehicle)
    weights = static_reactions(model, g)
    modes = guideway.beam.modes()
    stiffness = modes.mass_per_length_kg_m * modes.length_m * modes.omega**2
    x_in, pads = model.input_positions_m, model.pad_lengths_m
    x0 = guideway.start_m
    mids = x0 + (np.arange(guideway.beam.n_spans) + 0.5) * guideway.beam.span.span_length_m
    origins = np.linspace(x0 - x_in.max() - 5.0, x0 + modes.length_m - x_in.min() + 5.0, 801)
    eta = np.zeros((origins.size, modes.n_modes))
    for k in range(x_in.size):
        eta += weights[k] * modes.pad_average(origins + x_in[k] - x0, float(pads[k])).T
    eta /= stiffness
    return float((eta @ modes.shape(mids - x0)).max())


def _deflection_summary(
    coupled: CoupledResponse, vehicle: Train, guideway: Guideway, g: float, speed: float
) -> tuple[xr.Dataset, dict[str, float | str]]:
    span = guideway.beam.span
    weight = g * sum(c.total_mass for c in vehicle.cars) / vehicle.n_cars
    y_star = span.y_star_m(weight)
    static = _static_max_deflection(vehicle, guideway, g)
    d = coupled.max_deflection_m
    ratio = (d / y_star).assign_attrs(units="1", long_name="max midspan deflection / y*")
    amplification = (d / static).assign_attrs(
        units="1", long_name="max midspan deflection / quasi-static max deflection"
    )
    ds = xr.Dataset(
        {
            "max_deflection_m": d.assign_attrs(units="m", sign="down"),
            "max_deflection_over_ystar": ratio,
            "dynamic_amplification": amplification,
            "max_moment_n_m": coupled.max_moment_n_m.assign_attrs(units="N m", sign="sagging"),
        },
        attrs={
            "y_star_m": y_star,
            "f_star_hz": span.f_star_hz,
            "crossing_frequency_ratio": span.crossing_frequency_ratio(speed),
            "static_max_deflection_m": static,
            "vehicle_weight_n": weight,
        },
    )
    i = int(np.argmax(d.values))
    summary: dict[str, float | str] = {
        "max_deflection_m": float(d.values[i]),
        "max_deflection_midspan_x_m": float(d.midspan_x_m.values[i]),
        "max_deflection_over_ystar": float(d.values[i]) / y_star,
        "static_max_deflection_m": static,
        "dynamic_amplification": float(d.values[i]) / static,
        "max_moment_n_m": float(coupled.max_moment_n_m.max()),
        "y_star_m": y_star,
        "f_star_hz": span.f_star_hz,
        "crossing_frequency_ratio": span.crossing_frequency_ratio(speed),
        "n_beams": guideway.n_beams,
    }
    return ds, summary


def _time_on_guideway(
    history: xr.Dataset, vehicle: Train, guideway: Guideway
) -> tuple[float, float]:
    """The part of the run with every suspension on the flexible guideway (the whole run if
    the train is longer than the guideway)."""
    x_in = [xc + m.position_m for car, xc in zip(vehicle.cars, vehicle.car_positions_m,
                                                  strict=True) for m in car.mounts]  # fmt: skip
    t = history["time"].values
    origin = history["train_position_m"].values
    on = (origin + min(x_in) >= guideway.start_m) & (origin + max(x_in) <= guideway.end_m)
    if on.sum() < 8:
        return float(t[0]), float(t[-1])
    return float(t[on][0]), float(t[on][-1])


def _comfort_frame(comfort: xr.Dataset) -> pd.DataFrame:
    frame = comfort["worst_ratio"].to_dataframe(name="worst_ratio").reset_index()
    frame["worst_band_nominal_hz"] = comfort["worst_band_nominal_hz"].values
    frame["passes_iso2631_reduced_comfort"] = comfort["passes_all"].values
    frame["assessed_range_hz"] = comfort.attrs["range_hz"]
    return frame


def _point_table(coupled: CoupledResponse, comfort: xr.Dataset | None, g: float) -> pd.DataFrame:
    rms, peak = coupled.rms["acceleration"], coupled.peak["acceleration"]
    frame = pd.DataFrame(
        {
            "car": rms["point_car"].values,
            "location": rms["point_location"].values,
            "x_m": rms["point_x_m"].values,
            "acc_rms_g": rms.values / g,
            "acc_peak_g": peak.values / g,
        }
    )
    if comfort is not None:
        frame["iso2631_worst_ratio"] = comfort["worst_ratio"].values
    return frame


def _coupled_plots(
    name: str, coupled: CoupledResponse, y_star: float, g: float, out: Path,
    bands: xr.Dataset, comfort: xr.Dataset,
) -> list[Path]:  # fmt: skip
    from guideway.plots.flexible import plot_coupled_acceleration, plot_coupled_deflection

    assert coupled.history is not None
    paths = []
    fig, _ = plot_coupled_deflection(
        coupled.history, y_star_m=y_star, title=f"{name}: midspan deflection and bending moment"
    )
    paths.append(out / "coupled_deflection.png")
    with atomic_output(paths[-1]) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    _release(fig)
    fig, _ = plot_coupled_acceleration(
        coupled.history, standard_gravity=g, title=f"{name}: car-body accelerations (coupled run)"
    )
    paths.append(out / "coupled_acceleration.png")
    with atomic_output(paths[-1]) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    _release(fig)
    paths.append(_third_octave_plot(f"{name} (coupled run)", bands, comfort, out,
                                    stem="third_octave_coupled"))  # fmt: skip
    return paths


def run_tolerance(sc: Scenario, out: Path) -> tuple[pd.DataFrame, list[Path]]:
    """Largest tolerable amplitude of each span-periodic profile of the scenario: each
    profile's steady state solved by the scenario pipeline (:func:`~guideway.io.pipeline.
    solve_scenario` of :func:`~guideway.io.pipeline.single_profile_scenario`, the solve of
    ``guideway run``, ``[outputs] points_m`` included), scaled to the limits by
    :func:`~guideway.studies.tolerance.tolerance_from_response`."""
    if sc.guideway is not None:
        raise ScenarioError(
            "guideway", "[guideway]",
            "guideway tolerance answers for a rigid guideway only; remove [guideway] from the "
            "scenario (or use guideway run / guideway sweep for the flexible guideway)",
        )  # fmt: skip
    profiles = sc.periodic_profiles()
    if not profiles:
        raise ScenarioError(
            "profile", None, "guideway tolerance needs at least one span-periodic [[profile]]"
        )
    prepare_output_dir(out)
    rows = []
    for i, profile in enumerate(profiles):
        try:
            response = solve_scenario(single_profile_scenario(sc, i)).periodic
            assert response is not None  # a span-periodic profile on a rigid guideway
            tol = tolerance_from_response(
                response,
                acc_limit_g=sc.tolerance.acc_limit_g,
                gap_limit_m=sc.tolerance.gap_limit_m,
                standard_gravity=sc.outputs.standard_gravity,
            ).to_dataframe()
        except GuidewayValueError as exc:
            if exc.field != "profile":
                raise
            key = _amplitude_field(profile)  # name the user's key, not the class
            raise GuidewayValueError(
                f"profile[{i}].{key}", getattr(profile, key, None), exc.allowed
            ) from None
        tol = tol.reset_index()
        tol.insert(0, "profile", f"profile[{i}] {type(profile).__name__}")
        tol.insert(1, "amplitude_field", _amplitude_field(profile))
        rows.append(tol.drop(columns="design"))
    table = pd.concat(rows, ignore_index=True)
    path = out / "tolerance.csv"
    with atomic_output(path) as tmp:
        table.to_csv(tmp, index=False)
    return table, [path]


def _finite(name: str, ds: xr.Dataset) -> xr.Dataset:
    """``ds`` if its results are finite numbers; otherwise refuse (an overflow is never
    reported as a number, and nothing more is written). NaN is accepted only where it marks
    a value that is not computed: one-third-octave bands a run cannot resolve (below ``1/T``),
    never a whole variable."""
    for var, arr in ds.data_vars.items():
        values = np.asarray(arr.values)
        if values.dtype.kind not in "fc":
            continue
        bad = np.isinf(values).any()
        nan = np.isnan(values)
        if nan.any():
            bad = bad or not name.startswith("third_octave") or bool(nan.all())
        if bad:
            raise SolverError(
                f"the {name} results are not finite ({var} overflows): the inputs are beyond "
                "what the model can represent (e.g. profile elevations far too large); the "
                "files of this run are incomplete"
            )
    return ds


def plain_text(text: str) -> str:
    """``text`` for a matplotlib label: ``$`` escaped so that it is never read as mathtext."""
    return text.replace("$", r"\$")


def _release(fig: Any) -> None:
    from guideway.plots.figures import release

    release(fig)


def _amplitude_field(profile: object) -> str:
    for name in ("step_height_m", "slope", "camber_m", "amplitude_m"):
        if hasattr(profile, name):
            return name
    return "amplitude"


def third_octave_figure_frame(bands: xr.Dataset, comfort: xr.Dataset) -> pd.DataFrame:
    """The spectra drawn in ``third_octave.png``: the c.g. of the front car and, if another
    point governs the ISO 2631 check (largest ratio to the boundary inside 1-80 Hz), that
    point, labelled ``(governing)``; with the boundary and the front gap."""
    gov = int(comfort.attrs.get("governing_point", 0))
    locs = bands.point_location.values
    cars = bands.point_car.values
    frames = []
    for i in [0] if gov == 0 else [0, gov]:
        label = f"car {int(cars[i])} {locs[i]!s}" + (" (governing)" if i == gov else "")
        gap = (
            bands.gap.isel(suspension=0).values
            if "gap" in bands
            else np.full(bands.sizes["band"], np.nan)
        )
        frames.append(
            pd.DataFrame(
                {
                    "design": label,
                    "nominal_hz": bands.nominal_hz.values,
                    "acc_rms_m_s2": bands.acceleration.isel(point=i).values,
                    "gap_rms_m": gap,
                    "iso2631_boundary_m_s2": comfort.boundary.values,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def _third_octave_plot(
    name: str, bands: xr.Dataset, comfort: xr.Dataset, out: Path, *, stem: str = "third_octave"
) -> Path:
    from guideway.plots.ride import plot_third_octave

    gov = int(comfort.attrs.get("governing_point", 0))
    locs, cars = bands.point_location.values, bands.point_car.values
    worst = float(comfort.worst_ratio.isel(point=gov))
    fig, _ = plot_third_octave(
        third_octave_figure_frame(bands, comfort),
        title=f"{name}: car {int(cars[gov])} {locs[gov]!s} governs "
        f"(worst ratio {worst:.2f} at {float(comfort.worst_band_nominal_hz[gov]):g} Hz); front gap",
    )
    path = out / f"{stem}.png"
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    _release(fig)
    return path
