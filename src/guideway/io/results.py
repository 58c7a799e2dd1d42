"""Results out: labelled xarray results as tidy CSV and NetCDF."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

__all__ = ["dataset_to_frame", "write_dataset"]


def dataset_to_frame(ds: xr.Dataset) -> pd.DataFrame:
    """Tidy rows: quantity, car, location, x_m, band/frequency, value, unit."""
    frames = []
    for name, da in ds.data_vars.items():
        dim = next((d for d in da.dims if d in ("point", "suspension", "car")), None)
        df = da.to_dataframe(name="value").reset_index()
        if dim is None:  # e.g. midspan deflections: keep their own coordinates
            df.insert(0, "quantity", str(name))
            df["unit"] = da.attrs.get("units", "")
            frames.append(df)
            continue
        if dim == "car":
            df["location"] = "center"
            df["x_m"] = 0.0
        else:
            df = df.rename(
                columns={f"{dim}_car": "car", f"{dim}_location": "location", f"{dim}_x_m": "x_m"}
            )
            df = df.drop(columns=[dim])
        df.insert(0, "quantity", str(name))
        df["unit"] = da.attrs.get("units", "")
        frames.append(df)
    out = pd.concat(frames, ignore_index=True)
    first = [c for c in ("quantity", "car", "location", "x_m") if c in out.columns]
    return out[first + [c for c in out.columns if c not in first]]


def write_dataset(ds: xr.Dataset, stem: Path, formats: list[str]) -> list[Path]:
    """Write ``stem.csv`` and/or ``stem.nc`` (NetCDF 3, readable by every NetCDF tool)."""
    written = []
    if "csv" in formats:
        p = stem.with_suffix(".csv")
        dataset_to_frame(ds).to_csv(p, index=False)
        written.append(p)
    if "netcdf" in formats:
        p = stem.with_suffix(".nc")
        clean = ds.copy()
        for name in list(clean.variables):
            if clean[name].dtype == bool:
                clean[name] = clean[name].astype(np.int8)
            if clean[name].dtype.kind == "U":
                clean[name] = clean[name].astype(object)
        clean.attrs = {k: (str(v) if isinstance(v, bool) else v) for k, v in clean.attrs.items()}
        clean.to_netcdf(p, engine="scipy")
        written.append(p)
    return written
