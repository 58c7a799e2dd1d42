"""Labelled results: rows of a :class:`~guideway.models.equations.LinearModel` -> xarray.

Every solver returns numbers per output row (the last axis); :func:`outputs_to_dataset`
turns them into an :class:`xarray.Dataset` with one variable per quantity along the
dimension of ``docs/conventions.md`` (``point``, ``suspension`` or ``car``), units as
attributes. The dataset is a :class:`ResultDataset`: its ``to_dataframe()`` gives one row
per value (quantity, car, location, x_m, value, unit), not xarray's product of every
dimension, which would repeat each acceleration once per suspension and each gap once per
point.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import numpy as np
import numpy.typing as npt
import pandas as pd
import scipy.signal
import xarray as xr

from guideway.errors import GuidewayValueError, SolverError
from guideway.models.equations import QUANTITY_DIM, QUANTITY_UNITS, LinearModel

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DISPLACEMENT_VARIABLES",
    "ResultAccessors",
    "ResultDataset",
    "SolverResult",
    "add_displacements",
    "as_result",
    "displacement_rows",
    "history_psd",
    "in_g",
    "outputs_to_dataset",
    "tidy_frame",
]

#: history variables of absolute body motion added beside the model outputs
DISPLACEMENT_VARIABLES = ("displacement", "heave", "pitch")

_OUTPUT_DIMS = ("point", "suspension", "car")


def tidy_frame(ds: xr.Dataset) -> pd.DataFrame:
    """One row per value of every variable: ``quantity``, ``car``, ``location``, ``x_m``, the
    variable's other coordinates (``design``, ``band``, ``frequency_hz``, ...), ``value`` and
    ``unit``. A variable along ``point`` is not repeated along ``suspension`` (and the
    reverse), unlike :meth:`xarray.Dataset.to_dataframe`."""
    frames = []
    for name, da in ds.data_vars.items():
        dim = next((d for d in da.dims if d in _OUTPUT_DIMS), None)
        df = xr.DataArray(da).to_dataframe(name="value").reset_index()
        if dim == "car":
            df["location"] = "center"
            df["x_m"] = 0.0
        elif dim is not None:
            df = df.rename(
                columns={f"{dim}_car": "car", f"{dim}_location": "location", f"{dim}_x_m": "x_m"}
            )
            df = df.drop(columns=[dim])
        df.insert(0, "quantity", str(name))
        df["unit"] = da.attrs.get("units", "")
        frames.append(df)
    if not frames:
        return pd.DataFrame(columns=["quantity", "value", "unit"])
    out = pd.concat(frames, ignore_index=True)
    first = [c for c in ("quantity", "car", "location", "x_m") if c in out.columns]
    return out[first + [c for c in out.columns if c not in first]]


class ResultDataset(xr.Dataset):
    """An :class:`xarray.Dataset` of solver outputs (everything xarray offers works on it).

    ``to_dataframe()`` returns :func:`tidy_frame` (one row per value); pass ``dim_order`` to
    get xarray's own product-of-dimensions frame instead.
    """

    __slots__ = ()

    def to_dataframe(self, dim_order: Sequence[Any] | None = None) -> pd.DataFrame:
        if dim_order is not None:
            return super().to_dataframe(dim_order=dim_order)
        return tidy_frame(self)


def outputs_to_dataset(
    values: npt.NDArray[Any],
    model: LinearModel,
    *,
    leading_dims: Sequence[str],
    leading_coords: Mapping[str, Any] | None = None,
    units_suffix: str = "",
    squeeze_design: bool = False,
    attrs: Mapping[str, Any] | None = None,
) -> ResultDataset:
    """Split the last axis of ``values`` (one entry per output row) into labelled variables.

    ``values`` has shape ``(*leading, n_outputs)``; ``leading_dims`` names the leading axes.
    ``units_suffix`` is appended to each variable's unit (e.g. ``"^2/Hz"`` for PSDs).
    """
    variables: dict[str, Any] = {}
    coords: dict[str, Any] = dict(leading_coords or {})
    by_quantity: dict[str, list[int]] = {}
    for i, info in enumerate(model.outputs):
        by_quantity.setdefault(info.quantity, []).append(i)
    for dim in ("point", "suspension", "car"):
        idx = next((rows for q, rows in by_quantity.items() if QUANTITY_DIM[q] == dim), None)
        if idx is None:
            continue
        infos = [model.outputs[i] for i in idx]
        if dim == "car":
            coords["car"] = np.array([inf.car for inf in infos])
        else:
            coords[f"{dim}_car"] = (dim, np.array([inf.car for inf in infos]))
            coords[f"{dim}_location"] = (dim, np.array([inf.location for inf in infos]))
            coords[f"{dim}_x_m"] = (dim, np.array([inf.x_m for inf in infos]))
    for quantity, idx in by_quantity.items():
        dim = QUANTITY_DIM[quantity]
        unit = QUANTITY_UNITS[quantity]
        unit = f"({unit}){units_suffix}" if units_suffix else unit
        variables[quantity] = (
            (*leading_dims, dim),
            values[..., idx],
            {"units": unit},
        )
    ds = ResultDataset(variables, coords=coords, attrs=dict(attrs or {}))
    if squeeze_design and "design" in ds.dims and ds.sizes["design"] == 1:
        ds = ds.isel(design=0, drop=True)
    return ds


_ACC_UNITS = {"m/s^2": ("g", 1), "(m/s^2)^2/Hz": ("g^2/Hz", 2)}


def in_g(
    values: xr.Dataset | xr.DataArray, standard_gravity: float = 9.81
) -> xr.Dataset | xr.DataArray:
    """Accelerations in units of ``g``: every variable whose ``units`` is ``m/s^2`` divided by
    ``standard_gravity`` [m/s^2] and labelled ``g`` (PSDs ``(m/s^2)^2/Hz`` by ``g^2`` and
    labelled ``g^2/Hz``). Other variables of a Dataset are kept as they are; a DataArray in
    another unit is an error (dividing it by ``g`` would mislabel it)."""
    g = float(standard_gravity)
    if not np.isfinite(g) or g <= 0.0:
        raise GuidewayValueError("standard_gravity", standard_gravity, "must be finite and > 0")

    def convert(da: xr.DataArray) -> xr.DataArray:
        unit, power = _ACC_UNITS[str(da.attrs.get("units"))]
        out = da / g**power
        out.attrs = {**da.attrs, "units": unit, "standard_gravity_m_s2": g}
        return out

    if isinstance(values, xr.DataArray):
        if str(values.attrs.get("units")) not in _ACC_UNITS:
            raise GuidewayValueError(
                "units", values.attrs.get("units"), "in_g converts accelerations in m/s^2 only"
            )
        return convert(values)
    out = values.copy()
    for name, da in values.data_vars.items():
        if str(da.attrs.get("units")) in _ACC_UNITS:
            out[name] = convert(da)
    return out


def select_location(ds: xr.Dataset, quantity: str, location: str, car: int = 0) -> xr.DataArray:
    """``ds[quantity]`` at ``location`` (``center``, ``s1``.., or ``front``/``rear``) of a car."""
    da = ds[quantity]
    dim = next(d for d in da.dims if d in ("point", "suspension", "car"))
    if dim == "car":
        return da.sel(car=car)
    cars = ds[f"{dim}_car"].values
    locs = ds[f"{dim}_location"].values
    if location in ("front", "rear"):
        labels = [
            str(v) for v, cc in zip(locs, cars, strict=True) if cc == car and str(v).startswith("s")
        ]
        location = labels[0] if location == "front" else labels[-1]
    mask = (cars == car) & (locs == location)
    hits = np.flatnonzero(mask)
    if hits.size != 1:
        raise GuidewayValueError(
            "location",
            location,
            f"must be one of {sorted(set(locs[cars == car].tolist()))} for car {car}",
        )
    return da.isel({dim: int(hits[0])})


def displacement_rows(model: LinearModel, design: int = 0) -> npt.NDArray[np.float64]:
    """Rows ``D`` (k, n) with ``D q`` = the absolute body displacements of every reported
    point (``z + x theta`` [m], up, from static equilibrium on a rigid level guideway), then
    every car's heave ``z`` [m] and pitch ``theta`` [rad] (cars without pitch: 0)."""
    ya = model.y_a[design]
    outs = list(enumerate(model.outputs))
    heave = {o.car: ya[i] for i, o in outs if o.quantity == "heave_acceleration"}
    pitch = {o.car: ya[i] for i, o in outs if o.quantity == "pitch_acceleration"}
    zero = np.zeros(ya.shape[1])
    rows = [
        heave[o.car] + o.x_m * pitch.get(o.car, zero)
        for o in model.outputs
        if o.quantity == "acceleration"
    ]
    cars = sorted(heave)
    rows += [heave[c] for c in cars] + [pitch.get(c, zero) for c in cars]
    return np.asarray(rows, dtype=float).reshape(len(rows), ya.shape[1])


_DS = TypeVar("_DS", bound=xr.Dataset)


def add_displacements(ds: _DS, model: LinearModel, values: npt.NDArray[Any]) -> _DS:
    """``ds`` with ``displacement`` (dims ``time, point``), ``heave`` and ``pitch`` (``time,
    car``) from ``values = q @ displacement_rows(model).T`` (T, k)."""
    n_points = sum(o.quantity == "acceleration" for o in model.outputs)
    n_cars = (values.shape[1] - n_points) // 2
    out = ds.copy()
    out["displacement"] = (
        ("time", "point"), values[:, :n_points], {"units": "m", "sign": "up, absolute"},
    )  # fmt: skip
    if "car" in ds.dims and ds.sizes["car"] == n_cars:
        heave = values[:, n_points : n_points + n_cars]
        pitch = values[:, n_points + n_cars :]
        out["heave"] = (("time", "car"), heave, {"units": "m", "sign": "up, absolute"})
        out["pitch"] = (("time", "car"), pitch, {"units": "rad", "sign": "nose up"})
    return out


def as_result(ds: xr.Dataset) -> ResultDataset:
    """``ds`` as a :class:`ResultDataset` (same variables, coordinates and attributes)."""
    if isinstance(ds, ResultDataset):
        return ds
    return ResultDataset(ds.data_vars, coords=ds.coords, attrs=ds.attrs)


class _CallableDataset(ResultDataset):
    """A :class:`ResultDataset` that still answers the call form of an accessor that was a
    method before (``response.rms(start_s, end_s)``), with a :class:`DeprecationWarning`."""

    __slots__ = ("_deprecated_call",)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        call = getattr(self, "_deprecated_call", None)
        if call is None:
            raise TypeError("a result dataset is not callable")
        old, new, function = call
        warnings.warn(
            f"{old}(...) is deprecated: {old} is a property now; call {new}(...)",
            DeprecationWarning,
            stacklevel=2,
        )
        return function(*args, **kwargs)


def callable_dataset(
    ds: xr.Dataset, old: str, new: str, function: Callable[..., Any]
) -> ResultDataset:
    """``ds`` as a dataset that, called, warns and returns ``function(...)`` (``old`` the
    deprecated call form, ``new`` the method to use instead)."""
    out = _CallableDataset(ds.data_vars, coords=ds.coords, attrs=ds.attrs)
    out._deprecated_call = (old, new, function)
    return out


def history_psd(history: xr.Dataset, *, max_segment: int = 4096) -> ResultDataset:
    """One-sided PSDs [unit^2/Hz] of every variable of a time history (dim ``time``), by
    Welch's method (Hann windows, half overlap, segments of at most ``max_segment``
    samples; one segment, a periodogram, for a shorter history) on its uniform samples (a
    shortened last step is left out). Dim ``frequency`` [Hz]."""
    t = np.asarray(history["time"].values, dtype=float)
    if t.size < 8:
        raise SolverError(f"a PSD needs at least 8 samples of the history, got {t.size}")
    dt = float(t[1] - t[0])
    keep = t.size - 1 if abs((t[-1] - t[-2]) - dt) > 1e-9 * dt else t.size
    nperseg = min(keep, max_segment)
    variables = {}
    freq = np.zeros(0)
    for name, da in history.data_vars.items():
        if "time" not in da.dims:
            continue
        moved = da.isel(time=slice(0, keep)).transpose("time", ...)
        freq, power = scipy.signal.welch(
            moved.values, fs=1.0 / dt, nperseg=nperseg, axis=0, detrend=False
        )
        unit = da.attrs.get("units", "")
        dims = ("frequency", *moved.dims[1:])
        variables[name] = (dims, power, {"units": f"({unit})^2/Hz" if unit else "1/Hz"})
    coords = {
        k: v for k, v in history.coords.items() if "time" not in v.dims and k not in ("time",)
    }
    coords["frequency"] = ("frequency", freq, {"units": "Hz"})
    return ResultDataset(
        variables,
        coords=coords,
        attrs={**history.attrs, "quantity": "psd", "psd": "one-sided, per Hz (Welch)"},
    )


def _figure(nrows: int) -> tuple[Figure, Any]:
    """Through pyplot when the caller uses it (its backend, ``plt.show()``), else a
    stand-alone figure: never a backend switch (as :mod:`guideway.plots.figures`)."""
    import sys

    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        return plt.subplots(nrows, 1, squeeze=False, layout="constrained")
    from matplotlib.figure import Figure

    fig = Figure(layout="constrained")
    return fig, fig.subplots(nrows, 1, squeeze=False)


class SolverResult(Protocol):
    """What every solver result provides (the solver contract, docs/architecture.md).

    ``rms``, ``peak``, ``history`` and ``psd`` are all **properties**, each a labelled
    :class:`ResultDataset` over the result's own extent (the band of a random response, one
    period of a periodic steady state, the whole run of a time history, the window of a
    coupled run):

    ``rms``
        RMS of every output.
    ``peak``
        Largest ``|y|`` of every output (a stationary random response has none: raises
        :class:`~guideway.errors.SolverError`).
    ``history``
        Time histories, dim ``time`` (a random response has none: raises).
    ``psd``
        One-sided PSDs [unit^2/Hz], dim ``frequency``: exact for a random response, a
        Welch estimate of the history otherwise.

    Another extent (a time window, other frequencies, more samples) is a method taking
    that argument (``rms_over``, ``peak_over``, ``psd_at``, ...). ``to_dataframe()`` gives
    one row per value of ``rms`` and ``peak`` (column ``statistic``), never the product of
    the dimensions; ``plot()`` draws the history (or the PSD where there is no history).
    """

    @property
    def rms(self) -> xr.Dataset: ...

    @property
    def peak(self) -> xr.Dataset: ...

    @property
    def history(self) -> xr.Dataset | None: ...

    @property
    def psd(self) -> xr.Dataset: ...

    def to_dataframe(self) -> pd.DataFrame: ...

    def plot(self, quantity: str | None = None, *, ax: Axes | None = None) -> Figure: ...


class ResultAccessors:
    """``to_dataframe()`` and ``plot()`` of :class:`SolverResult`, from its accessors."""

    __slots__ = ()

    def to_dataframe(self) -> pd.DataFrame:
        """One row per value of ``rms`` and ``peak`` (where there is one): ``statistic``,
        ``quantity``, ``car``, ``location``, ``x_m``, other coordinates, ``value``, ``unit``."""
        result: Any = self
        stats: dict[str, xr.Dataset] = {"rms": result.rms}
        with contextlib.suppress(SolverError):
            stats["peak"] = result.peak
        frames = []
        for name, ds in stats.items():
            df = tidy_frame(ds)
            df.insert(0, "statistic", name)
            frames.append(df)
        return pd.concat(frames, ignore_index=True)

    def _plot_data(self) -> tuple[xr.Dataset, str]:
        result: Any = self
        try:
            history = result.history
        except SolverError:
            history = None
        if history is not None:
            return history, "time"
        return result.psd, "frequency"

    def plot(self, quantity: str | None = None, *, ax: Axes | None = None) -> Figure:
        """A figure of ``quantity`` (default: the first variable) against time (the
        history) or frequency (the PSD, where there is no history), one line per
        location."""
        data, x = self._plot_data()
        name = quantity or str(next(iter(data.data_vars)))
        if name not in data.data_vars:
            raise GuidewayValueError(
                "quantity", name, f"must be one of {sorted(map(str, data.data_vars))}"
            )
        da = data[name]
        if ax is None:
            fig, axes = _figure(1)
            ax = axes[0, 0]
        else:
            fig = ax.get_figure(root=True)  # type: ignore[assignment]
        values = da.transpose(x, ...).values.reshape(da.sizes[x], -1)
        ax.plot(data[x].values, values)
        if x == "frequency":
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.set_xlabel(f"{x} [{data[x].attrs.get('units', '')}]")
        ax.set_ylabel(f"{name} [{da.attrs.get('units', '')}]")
        return fig
