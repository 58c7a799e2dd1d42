"""Monte Carlo over sampled guideway profiles: percentiles of every ride metric, with
confidence intervals, on the sweep machinery (:func:`guideway.studies.sweeps.run_sweep`).

Each run draws a profile from an irregularity spectrum
(:func:`guideway.models.spectra.sample_profile`, seed ``seed0 + run``) and runs the
vehicle over it:

* :func:`monte_carlo_rigid` — rigid guideway, time domain, exact first-order-hold
  integration (:mod:`guideway.solvers.time_domain`), runs stepped together in chunks
  (one state-transition product per step for the whole chunk); each chunk is one case of
  a sweep, so chunks run in-process, on a local process pool or on Dask.
* :func:`monte_carlo_flexible` — one car (or train) on flexible spans, coupled solver
  (:func:`guideway.studies.flexible.run_train`), one run per case.

Per run and body point: ``acc_ms`` (mean-square acceleration over the window), ``acc_rms``
and the comfort metrics of :func:`guideway.metrics.comfort.comfort_time_domain`.
:meth:`MonteCarloResult.summary` gives the mean with its normal-theory confidence interval
and percentiles with distribution-free (order-statistic, binomial) confidence intervals.

Run length and convergence: the ensemble mean of a run's mean square over a window is the
frequency-domain mean square (exactly the sum over the record's harmonics, i.e. the band
integral by the rectangle rule at ``v / L`` Hz), whatever the window; the window length
``T`` sets the scatter of single runs (relative standard deviation about
``1/sqrt(B_eff T)``, ``B_eff`` the response's equivalent bandwidth), so the mean of ``N``
runs scatters by that over ``sqrt(N)``; the result reports that standard error.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import scipy.stats
import xarray as xr

from guideway.errors import GuidewayValueError, SolverError, check_positive
from guideway.metrics.comfort import comfort_time_domain
from guideway.models.equations import assemble
from guideway.models.linear_system import momentum_state_space, vehicle_poles
from guideway.models.spectra import sample_profile
from guideway.models.vehicle import Car, Train
from guideway.solvers.time_domain import (
    discretise,
    pad_gradients,
    pad_inputs,
)
from guideway.studies.sweeps import Case, ResultStore, case_key, run_sweep

__all__ = ["MonteCarloResult", "monte_carlo_flexible", "monte_carlo_rigid", "percentile_ci"]

Executor = Literal["auto", "serial", "processes", "dask"]


def percentile_ci(
    values: Sequence[float] | np.ndarray, q: float, confidence: float = 0.95
) -> tuple[float, float, float]:
    """``(estimate, low, high)`` of the ``q``-th percentile (0-100) of a sample.

    Distribution-free interval between the order statistics whose ranks bracket the
    binomial ``(N, q/100)`` quantiles ``(1 -+ confidence)/2``.
    """
    x = np.sort(np.asarray(values, dtype=float))
    n = x.size
    if n < 2:
        raise GuidewayValueError("runs", n, "percentiles need at least 2 runs")
    p = q / 100.0
    alpha = 1.0 - confidence
    lo = int(scipy.stats.binom.ppf(alpha / 2, n, p))
    hi = int(scipy.stats.binom.ppf(1 - alpha / 2, n, p)) + 1
    return float(np.percentile(x, q)), float(x[max(lo, 1) - 1]), float(x[min(hi, n) - 1])


@dataclasses.dataclass(frozen=True)
class MonteCarloResult:
    """Per-run metrics (``runs``: one row per run, columns ``metric`` and ``point``
    levels) and the run settings."""

    runs: pd.DataFrame
    settings: dict[str, Any]
    #: cases (chunks of runs) that failed; their runs are missing from ``runs``
    failed: int = 0

    def summary(
        self, percentiles: Sequence[float] = (5.0, 50.0, 95.0), confidence: float = 0.95
    ) -> xr.Dataset:
        """Mean (``mean``, ``mean_ci_low/high``, ``mean_se``) and percentiles
        (``percentile`` dim: ``value``, ``ci_low``, ``ci_high``) of every metric and point."""
        if not 0 < confidence < 1:
            raise GuidewayValueError("confidence", confidence, "must be in (0, 1)")
        cols: list[tuple[str, str]] = [(str(c[0]), str(c[1])) for c in self.runs.columns]
        metrics = sorted({m for m, _ in cols})
        points = list(dict.fromkeys(p for _, p in cols))
        shape = (len(metrics), len(points))
        mean = np.full(shape, np.nan)
        se = np.full(shape, np.nan)
        pct = np.full((*shape, len(percentiles), 3), np.nan)
        z = scipy.stats.norm.ppf(0.5 + confidence / 2)
        for i, m in enumerate(metrics):
            for j, p in enumerate(points):
                if (m, p) not in self.runs:
                    continue
                x = self.runs[(m, p)].to_numpy(dtype=float)
                mean[i, j] = x.mean()
                se[i, j] = x.std(ddof=1) / math.sqrt(x.size)
                for k, q in enumerate(percentiles):
                    pct[i, j, k] = percentile_ci(x, q, confidence)
        return xr.Dataset(
            {
                "mean": (("metric", "point"), mean),
                "mean_se": (("metric", "point"), se),
                "mean_ci_low": (("metric", "point"), mean - z * se),
                "mean_ci_high": (("metric", "point"), mean + z * se),
                "value": (("metric", "point", "percentile"), pct[..., 0]),
                "ci_low": (("metric", "point", "percentile"), pct[..., 1]),
                "ci_high": (("metric", "point", "percentile"), pct[..., 2]),
            },
            coords={"metric": metrics, "point": points, "percentile": list(percentiles)},
            attrs={"runs": len(self.runs), "confidence": confidence, **self.settings},
        )


# ------------------------------------------------------------------ rigid guideway


@dataclasses.dataclass(frozen=True)
class _RigidSetup:
    vehicle: Car | Train
    spectrum: Any
    speed: float
    duration_s: float
    warm_s: float
    spacing_m: float
    wavelength_band_m: tuple[float, float]
    time_step_s: float
    amplitudes: str


def _rigid_chunk(setup: _RigidSetup, resolved: dict[str, Any]) -> dict[str, float]:
    """Run the seeds of one chunk together; metrics keyed ``metric|point|seed``."""
    seeds = [int(s) for s in resolved["seeds"]]
    model = assemble(setup.vehicle)
    system = momentum_state_space(model)
    a, b, c_out, d_out, e_out = system.a[0], system.b[0], system.c[0], system.d[0], system.e[0]
    dt = setup.time_step_s
    phi, g0, g1 = discretise(a, b, dt)
    n_steps = round((setup.warm_s + setup.duration_s) / dt)
    t = np.arange(n_steps + 1) * dt
    x_rel = np.asarray(setup.speed * t, dtype=np.float64)
    pos = model.input_positions_m
    margin = 2 * setup.spacing_m
    # the pads see the profile at x_rel + pos: from the rearmost pad at t = 0 to the
    # foremost at the end (a train's pads are not symmetric about x_rel = 0)
    start = float(pos.min()) - margin
    length = float(x_rel[-1] + pos.max() - pos.min()) + 2 * margin
    eps = 1e-9 * dt * setup.speed
    n = model.n_dof
    # time-major: one contiguous (runs, states) slice per step
    states = np.zeros((t.size, len(seeds), 2 * n))
    forcing = np.empty((t.size - 1, len(seeds), 2 * n))
    u_all, rate_all = [], []
    for r, seed in enumerate(seeds):
        prof = sample_profile(
            setup.spectrum,
            length,
            spacing_m=setup.spacing_m,
            wavelength_band_m=setup.wavelength_band_m,
            seed=seed,
            start_m=start,
            amplitudes=setup.amplitudes,
        )
        u_r = pad_inputs(prof, model, x_rel + eps)
        u_l = pad_inputs(prof, model, x_rel - eps)
        forcing[:, r] = u_r[:-1] @ g0.T + u_l[1:] @ g1.T
        states[0, r, :n] = np.linalg.solve(model.stiffness[0], model.input_stiffness[0] @ u_r[0])
        states[0, r, n:] = -model.input_damping[0] @ u_r[0]
        u_all.append(u_r)
        rate_all.append(setup.speed * pad_gradients(prof, model, x_rel + eps))
    phi_t = phi.T
    for i in range(t.size - 1):
        states[i + 1] = states[i] @ phi_t + forcing[i]
    states = states.transpose(1, 0, 2)
    rows = [i for i, o in enumerate(model.outputs) if o.quantity == "acceleration"]
    acc = (
        states @ c_out[rows].T
        + np.stack(u_all) @ d_out[rows].T
        + np.stack(rate_all) @ e_out[rows].T
    )  # (runs, time, points)
    points = [f"{model.outputs[i].location}" for i in rows]
    if isinstance(setup.vehicle, Train):
        points = [f"car{model.outputs[i].car}_{model.outputs[i].location}" for i in rows]
    da = xr.DataArray(
        acc.transpose(0, 2, 1),
        dims=("run", "point", "time"),
        coords={"time": t, "point": points},
    )
    comfort = comfort_time_domain(da, start_s=setup.warm_s)
    window = da.sel(time=slice(setup.warm_s - 1e-9, None))
    ms = (window**2).mean("time")
    out: dict[str, float] = {}
    values: dict[str, xr.DataArray] = {"acc_ms": ms, "acc_rms": ms**0.5}
    for name in (
        "iso2631_wk_rms",
        "iso2631_mtvv",
        "iso2631_vdv",
        "iso2631_crest_factor",
        "en12299_wb_rms",
        "en12299_nmv_vertical",
        "sperling_wz",
    ):
        values[name] = comfort[name]
    for name, arr in values.items():
        v = np.asarray(arr.transpose("run", "point").values, dtype=float)
        for r, seed in enumerate(seeds):
            for j, p in enumerate(points):
                out[f"{name}|{p}|{seed}"] = float(v[r, j])
    return out


def _check_common(amplitudes: str, runs_per_case: int) -> None:
    if amplitudes not in ("gaussian", "deterministic"):
        raise GuidewayValueError("amplitudes", amplitudes, "must be 'gaussian' or 'deterministic'")
    if isinstance(runs_per_case, bool) or not isinstance(runs_per_case, int) or runs_per_case < 1:
        raise GuidewayValueError("runs_per_case", runs_per_case, "must be an integer >= 1")


def _digest(obj: Any) -> str:
    return hashlib.sha256(repr(obj).encode("utf-8")).hexdigest()[:16]


def _collect(store: ResultStore, seeds: Sequence[int]) -> tuple[pd.DataFrame, int]:
    frame = store.frame()
    done = frame[frame["status"] == "done"]
    data: dict[tuple[str, str], dict[int, float]] = {}
    for col in done.columns:
        if col.count("|") != 2:
            continue
        metric, point, seed = col.split("|")
        for val in done[col].dropna():
            data.setdefault((metric, point), {})[int(seed)] = float(val)
    runs = pd.DataFrame(data).reindex(list(seeds)).dropna(how="all")
    runs.index.name = "seed"
    runs.columns = pd.MultiIndex.from_tuples(list(data), names=("metric", "point"))
    bad = frame[frame["status"] != "done"] if len(frame) else frame
    if len(bad) and len(done) == 0:
        raise SolverError(f"every Monte Carlo case failed; the first: {bad['error'].iloc[0]}")
    return runs, len(bad)


def _run_cases(
    evaluate: Callable[[dict[str, Any]], dict[str, float]],
    resolved: list[dict[str, Any]],
    store_path: str | Path | None,
    executor: Executor,
    workers: int,
    scheduler: str | None,
    seeds: Sequence[int],
) -> tuple[pd.DataFrame, int]:
    cases = [
        Case(index=i, overrides={"chunk": i}, resolved=r, key=case_key(r))
        for i, r in enumerate(resolved)
    ]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(store_path) if store_path is not None else Path(tmp) / "monte_carlo.sqlite"
        with ResultStore(path, field="store_path") as store:
            run_sweep(
                cases, evaluate, store, executor=executor, workers=workers, scheduler=scheduler
            )
            return _collect(store, seeds)


def monte_carlo_rigid(
    vehicle: Car | Train,
    spectrum: Any,
    *,
    speed_m_per_s: float,
    n_runs: int,
    duration_s: float,
    warm_up_s: float = 10.0,
    band_hz: tuple[float, float] = (0.1, 80.0),
    spacing_m: float | None = None,
    time_step_s: float | None = None,
    seed: int = 0,
    amplitudes: str = "gaussian",
    runs_per_case: int = 10,
    executor: Executor = "auto",
    workers: int = 2,
    scheduler: str | None = None,
    store_path: str | Path | None = None,
) -> MonteCarloResult:
    """``n_runs`` rigid-guideway time-domain runs over profiles sampled from ``spectrum``.

    The profile band is the wavelengths ``v/band_hz``; the metrics use the ``duration_s``
    after ``warm_up_s`` (the start from static equilibrium decays). Default sampling:
    ``spacing_m = v dt`` with ``dt = 1/(12.5 f_high)`` (profile breakpoints on the time
    samples, so the first-order-hold integration is exact). Seeds
    ``seed .. seed + n_runs - 1``; ``amplitudes="gaussian"`` draws stationary Gaussian
    realisations (``"deterministic"``: fixed amplitudes, random phases).
    """
    speed = check_positive("speed_m_per_s", speed_m_per_s)
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 2:
        raise GuidewayValueError("n_runs", n_runs, "must be an integer >= 2")
    duration = check_positive("duration_s", duration_s)
    warm = check_positive("warm_up_s", warm_up_s)
    lo, hi = (check_positive("band_hz", f) for f in band_hz)
    if not lo < hi:
        raise GuidewayValueError("band_hz", band_hz, "needs low < high")
    _check_common(amplitudes, runs_per_case)
    vehicle_poles(assemble(vehicle))  # undamped or unstable vehicles: a clear error first
    dt = time_step_s or 1.0 / (12.5 * hi)
    dx = spacing_m or speed * dt
    setup = _RigidSetup(
        vehicle=vehicle,
        spectrum=spectrum,
        speed=speed,
        duration_s=duration,
        warm_s=warm,
        spacing_m=dx,
        wavelength_band_m=(speed / hi, speed / lo),
        time_step_s=check_positive("time_step_s", dt),
        amplitudes=amplitudes,
    )
    seeds = list(range(seed, seed + n_runs))
    digest = _digest(setup)
    chunks = [seeds[i : i + runs_per_case] for i in range(0, n_runs, runs_per_case)]
    resolved = [{"kind": "rigid", "setup": digest, "seeds": c} for c in chunks]
    runs, failed = _run_cases(
        functools.partial(_rigid_chunk, setup),
        resolved,
        store_path,
        executor,
        workers,
        scheduler,
        seeds,
    )
    settings = {
        "kind": "rigid guideway, time domain",
        "spectrum": str(getattr(spectrum, "name", spectrum)),
        "speed_m_per_s": speed,
        "duration_s": duration,
        "warm_up_s": warm,
        "band_low_hz": lo,
        "band_high_hz": hi,
        "spacing_m": dx,
        "time_step_s": dt,
        "amplitudes": amplitudes,
    }
    return MonteCarloResult(runs=runs, settings=settings, failed=failed)


# ------------------------------------------------------------------ flexible spans


@dataclasses.dataclass(frozen=True)
class _FlexSetup:
    model: str
    f_u_hz: float
    span_type: str
    train_cars: int
    y_star_m: float
    spectrum: Any
    wavelength_band_m: tuple[float, float]
    spacing_m: float
    amplitudes: str
    #: where the train on the smooth chain settles (flexible.settling_spans_for)
    settling_spans: int


def _flex_run(setup: _FlexSetup, resolved: dict[str, Any]) -> dict[str, float]:
    from guideway.studies.flexible import NMI92_FLEX_SPAN_M, run_train, train_run_length_m

    seed = int(resolved["seed"])
    # the run (settling spans of the smooth chain, two periods, the train) and margins
    run_m = train_run_length_m(setup.span_type, setup.train_cars, setup.settling_spans)
    length = run_m + (setup.train_cars + 6) * NMI92_FLEX_SPAN_M
    prof = sample_profile(
        setup.spectrum,
        length,
        spacing_m=setup.spacing_m,
        wavelength_band_m=setup.wavelength_band_m,
        seed=seed,
        start_m=-3 * NMI92_FLEX_SPAN_M,
        amplitudes=setup.amplitudes,
    )
    run = run_train(
        setup.model, setup.f_u_hz, setup.span_type, setup.train_cars, setup.y_star_m,
        irregularity=prof, settling_spans=setup.settling_spans,
    )  # fmt: skip
    return {
        f"acc_rms_g|center|{seed}": run.acc_rms_g_center,
        f"acc_rms_g|s1|{seed}": run.acc_rms_g_front,
        f"deflection_over_ystar|midspan|{seed}": run.max_midspan_deflection_over_ystar,
    }


def monte_carlo_flexible(
    spectrum: Any,
    *,
    model: str = "II",
    f_u_hz: float = 3.5,
    span_type: str = "single",
    train_cars: int = 1,
    y_star_m: float = 0.005,
    n_runs: int = 20,
    seed: int = 0,
    wavelength_band_m: tuple[float, float] = (1.0, 100.0),
    spacing_m: float = 0.1,
    amplitudes: str = "gaussian",
    executor: Executor = "auto",
    workers: int = 2,
    scheduler: str | None = None,
    store_path: str | Path | None = None,
) -> MonteCarloResult:
    """``n_runs`` coupled runs of the study's flexible-span car (or train) over profiles
    sampled from ``spectrum`` (:func:`guideway.studies.flexible.run_train`); per run the
    RMS accelerations [g] (centre, front) over one span period and the largest midspan
    deflection over ``y*``."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 2:
        raise GuidewayValueError("n_runs", n_runs, "must be an integer >= 2")
    _check_common(amplitudes, 1)
    from guideway.studies.flexible import settling_spans_for

    setup = _FlexSetup(
        model=model, f_u_hz=f_u_hz, span_type=span_type, train_cars=train_cars,
        y_star_m=y_star_m, spectrum=spectrum, wavelength_band_m=wavelength_band_m,
        spacing_m=spacing_m, amplitudes=amplitudes,
        # the contract step, as the runs over the profiles (run_train's time_step="auto")
        settling_spans=settling_spans_for(
            model, f_u_hz, span_type, train_cars, y_star_m, time_step="contract"
        ),
    )  # fmt: skip
    seeds = list(range(seed, seed + n_runs))
    digest = _digest(setup)
    resolved = [{"kind": "flexible", "setup": digest, "seed": s} for s in seeds]
    runs, failed = _run_cases(
        functools.partial(_flex_run, setup), resolved, store_path, executor, workers,
        scheduler, seeds,
    )  # fmt: skip
    settings = {
        "kind": "flexible spans, coupled",
        "spectrum": str(getattr(spectrum, "name", spectrum)),
        "model": model,
        "f_u_hz": f_u_hz,
        "span_type": span_type,
        "train_cars": train_cars,
        "y_star_m": y_star_m,
        "amplitudes": amplitudes,
    }
    return MonteCarloResult(runs=runs, settings=settings, failed=failed)
