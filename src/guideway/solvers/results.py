"""Labelled results: rows of a :class:`~guideway.models.equations.LinearModel` -> xarray.

Every solver returns numbers per output row (the last axis); :func:`outputs_to_dataset`
turns them into an :class:`xarray.Dataset` with one variable per quantity along the
dimension of ``docs/conventions.md`` (``point``, ``suspension`` or ``car``), units as
attributes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.errors import GuidewayValueError
from guideway.models.equations import QUANTITY_DIM, QUANTITY_UNITS, LinearModel

__all__ = ["outputs_to_dataset"]


def outputs_to_dataset(
    values: npt.NDArray[Any],
    model: LinearModel,
    *,
    leading_dims: Sequence[str],
    leading_coords: Mapping[str, Any] | None = None,
    units_suffix: str = "",
    squeeze_design: bool = False,
    attrs: Mapping[str, Any] | None = None,
) -> xr.Dataset:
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
    ds = xr.Dataset(variables, coords=coords, attrs=dict(attrs or {}))
    if squeeze_design and "design" in ds.dims and ds.sizes["design"] == 1:
        ds = ds.isel(design=0, drop=True)
    return ds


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
