"""The common solver contract: argument order, the same accessors on every result
(``rms``, ``peak``, ``history``, ``psd`` as properties; ``to_dataframe()`` without
duplicated rows; ``plot()``), profiles typed by their protocol, and the deprecated call
forms of earlier versions warning and giving identical results."""

from __future__ import annotations

import functools
import inspect
import typing

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

import guideway as gw
from guideway.errors import SolverError
from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.profiles import GuidewayProfile
from guideway.models.span_profiles import StepProfile
from guideway.models.spectra import IrregularitySpectrum
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.moving_load import MovingLoad, MovingLoadSolver
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponseSolver
from guideway.solvers.results import SolverResult
from guideway.solvers.time_domain import TimeDomainSolver
from tests.solvers.test_coupled import two_suspension_car
from tests.validation.test_flexible_guideway import W, study_span

V = 100.0
ROUGH = gw.RandomRoughness(roughness_coefficient=1e-6)
STEP = StepProfile(step_height_m=0.005)
#: the properties of guideway.solvers.results.SolverResult
ACCESSORS = tuple(
    n for n, v in vars(SolverResult).items() if isinstance(v, property) and not n.startswith("_")
)


@pytest.fixture(scope="module")
def results() -> dict[str, object]:
    car = two_suspension_car()
    guideway = Guideway(beam=ContinuousBeam(span=study_span(0.01, 6.7), n_modes=3), n_beams=2)
    period = STEP.period_m / V
    return {
        "random": RandomResponseSolver().solve(car, speed_m_per_s=V, roughness=ROUGH),
        "periodic": PeriodicSteadyStateSolver().solve(car, profile=STEP, speed_m_per_s=V),
        "time": TimeDomainSolver(time_step_s=period / 200).solve(
            car, profile=STEP, speed_m_per_s=V, duration_s=4 * period
        ),
        "coupled": CoupledSolver(time_step_s=2e-3).solve(car, guideway, speed_m_per_s=V),
        "moving_load": MovingLoadSolver(time_step_s=2e-3).solve(
            [MovingLoad(force_n=W, position_m=-2.0)], guideway, speed_m_per_s=V, duration_s=0.6
        ),
    }


def _has_property(cls: type, name: str) -> bool:
    """A property (or cached property) of the class, or a field of the dataclass."""
    attr = inspect.getattr_static(cls, name, None)
    fields = getattr(cls, "__dataclass_fields__", {})
    return isinstance(attr, property | functools.cached_property) or name in fields


@pytest.mark.parametrize("kind", ["random", "periodic", "time", "coupled", "moving_load"])
def test_every_result_has_the_same_accessors(results, kind):
    res = results[kind]
    for name in ("to_dataframe", "plot"):
        assert callable(getattr(res, name))
    for name in ACCESSORS:
        assert _has_property(type(res), name), f"{type(res).__name__}.{name} is not a property"
    assert isinstance(res.rms, xr.Dataset)
    assert isinstance(res.psd, xr.Dataset)
    assert "frequency" in res.psd.dims
    assert np.all(np.isfinite(res.rms.to_array().values))
    if kind == "random":
        with pytest.raises(SolverError, match="no peak"):
            _ = res.peak
        with pytest.raises(SolverError, match="no time history"):
            _ = res.history
        return
    assert "time" in res.history.dims
    # peak >= rms for every variable and location (a real check of both accessors)
    for name in res.rms.data_vars:
        assert np.all(res.peak[name].values >= res.rms[name].values * (1 - 1e-12)), name


@pytest.mark.parametrize("kind", ["random", "periodic", "time", "coupled", "moving_load"])
def test_to_dataframe_has_one_row_per_value(results, kind):
    res = results[kind]
    df = res.to_dataframe()
    stats = {"rms": res.rms}
    if kind != "random":
        stats["peak"] = res.peak
    n_values = sum(int(da.size) for ds in stats.values() for da in ds.data_vars.values())
    assert len(df) == n_values
    assert set(df["statistic"]) == set(stats)
    keys = [c for c in df.columns if c not in ("value", "unit")]
    assert not df.duplicated(subset=keys).any()
    rms_rows = df[df["statistic"] == "rms"]
    first = next(iter(res.rms.data_vars))
    got = np.sort(rms_rows[rms_rows["quantity"] == first]["value"].to_numpy())
    np.testing.assert_array_equal(got, np.sort(res.rms[first].values.ravel()))


@pytest.mark.parametrize("kind", ["random", "periodic", "time", "coupled", "moving_load"])
def test_plot_draws_the_history_or_the_psd(results, kind):
    res = results[kind]
    fig = res.plot()
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.lines
    expected_x = "frequency" if kind == "random" else "time"
    assert ax.get_xlabel().startswith(expected_x)
    with pytest.raises(gw.GuidewayValueError, match="quantity"):
        res.plot("no such variable")


def test_time_domain_psd_integrates_to_the_mean_square():
    """Parseval on the Welch estimate of a long run: int S df ~ mean square (5 %)."""
    car = two_suspension_car()
    period = STEP.period_m / V
    run = TimeDomainSolver(time_step_s=period / 100).solve(
        car, profile=STEP, speed_m_per_s=V, duration_s=60 * period
    )
    steady_rms = run.rms_over(30 * period)["acceleration"].values
    psd = run.psd["acceleration"]
    f = psd["frequency"].values
    total = np.trapezoid(psd.values, f, axis=0)
    whole_rms = run.rms["acceleration"].values
    np.testing.assert_allclose(np.sqrt(total), whole_rms, rtol=0.05)
    assert np.all(steady_rms > 0)


def test_random_psd_property_is_the_psd_over_the_band(results):
    res = results["random"]
    f = res.psd["frequency"].values
    assert f[0] == pytest.approx(res.band_hz[0])
    assert f[-1] == pytest.approx(res.band_hz[1])
    np.testing.assert_array_equal(res.psd["acceleration"].values, res.psd_at(f)["acceleration"])


def test_argument_order_is_vehicle_or_loads_then_guideway_then_keyword_inputs():
    def params(method):
        return list(inspect.signature(method).parameters.values())[1:]

    for method, first, second in [
        (RandomResponseSolver.solve, "vehicle", None),
        (PeriodicSteadyStateSolver.solve, "vehicle", None),
        (TimeDomainSolver.solve, "vehicle", None),
        (CoupledSolver.solve, "vehicle", "guideway"),
        (MovingLoadSolver.solve, "loads", "guideway"),
    ]:
        ps = params(method)
        assert ps[0].name == first
        positional = [p.name for p in ps if p.kind is p.POSITIONAL_OR_KEYWORD]
        assert positional == [first] + ([second] if second else [])
        assert all(p.kind is p.KEYWORD_ONLY for p in ps[len(positional) :])


def test_profiles_are_typed_by_their_protocol():
    hints = typing.get_type_hints(TimeDomainSolver.solve)
    assert hints["profile"] is GuidewayProfile
    assert typing.get_type_hints(CoupledSolver.solve)["irregularity"] == GuidewayProfile | None
    assert typing.get_type_hints(RandomResponseSolver.solve)["roughness"] is IrregularitySpectrum
    assert isinstance(STEP, GuidewayProfile)
    assert isinstance(ROUGH.sample(100.0, spacing_m=0.2, seed=1), GuidewayProfile)
    assert isinstance(ROUGH, IrregularitySpectrum)


def test_deprecated_call_forms_warn_and_give_identical_results(results):
    run, periodic, random = results["time"], results["periodic"], results["random"]
    start = 0.5 * run.duration_s
    with pytest.warns(DeprecationWarning, match=r"TimeResponse.rms\(\.\.\.\) is deprecated"):
        old = run.rms(start_s=start)
    xr.testing.assert_identical(old, run.rms_over(start_s=start))
    with pytest.warns(DeprecationWarning, match="rms_over"):
        xr.testing.assert_identical(run.rms(), run.rms_over())
    with pytest.warns(DeprecationWarning, match="peak_over"):
        old = run.peak(start)
    xr.testing.assert_identical(old, run.peak_over(start))
    with pytest.warns(DeprecationWarning, match="peak_sampled"):
        old = periodic.peak(500)
    xr.testing.assert_identical(old, periodic.peak_sampled(500))
    f = np.array([0.5, 1.0, 3.0])
    with pytest.warns(DeprecationWarning, match="psd_at"):
        old = random.psd(f)
    xr.testing.assert_identical(old, random.psd_at(f))
    moving = results["moving_load"]
    with pytest.warns(DeprecationWarning, match="MovingLoadResponse"):
        old_defl = moving.deflection
    xr.testing.assert_identical(old_defl, moving.history.deflection)
    with pytest.warns(DeprecationWarning, match="MovingLoadResponse"):
        xr.testing.assert_identical(moving["modal_displacement"], moving.history.modal_displacement)
    with pytest.raises(AttributeError, match="no_such_thing"):
        _ = moving.no_such_thing
    # the property values are the whole-extent values
    assert run.rms.identical(run.rms_over())
    assert periodic.peak.identical(periodic.peak_sampled())
