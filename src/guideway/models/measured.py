"""Measured guideway profiles: elevation samples along the guideway, read from CSV."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import numpy.typing as npt

from guideway.errors import GuidewayValueError

__all__ = ["MIN_PROFILE_POINTS", "MeasuredProfile"]

#: fewest samples a measured profile may have
MIN_PROFILE_POINTS = 3


@dataclasses.dataclass(frozen=True, eq=False)
class MeasuredProfile:
    """Guideway elevation ``z_g`` [m] at distances ``x`` [m], linearly interpolated.

    Distances must be finite and strictly increasing (no duplicates), elevations finite,
    at least :data:`MIN_PROFILE_POINTS` samples. Evaluating outside ``[x_0, x_end]`` is an
    error, never an extrapolation.
    """

    distance_m: npt.NDArray[np.float64]
    elevation_m: npt.NDArray[np.float64]
    name: str = "measured"

    def __post_init__(self) -> None:
        x = np.asarray(self.distance_m, dtype=float)
        z = np.asarray(self.elevation_m, dtype=float)
        if x.ndim != 1 or z.shape != x.shape:
            raise GuidewayValueError(
                "elevation_m", z.shape, f"needs one elevation per distance ({x.shape})"
            )
        if x.size < MIN_PROFILE_POINTS:
            raise GuidewayValueError(
                "distance_m", x.size, f"too few points: needs at least {MIN_PROFILE_POINTS}"
            )
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise GuidewayValueError(f"distance_m[{bad[0]}]", x[bad[0]], "must be finite")
        bad = np.flatnonzero(~np.isfinite(z))
        if bad.size:
            raise GuidewayValueError(
                f"elevation_m[{bad[0]}]", z[bad[0]], "must be finite (NaN found)"
            )
        step = np.diff(x)
        bad = np.flatnonzero(step <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            what = "duplicate" if step[bad[0]] == 0 else "unsorted"
            raise GuidewayValueError(
                f"distance_m[{i}]",
                x[i],
                f"distances must strictly increase ({what} distance after {x[i - 1]!r})",
            )
        object.__setattr__(self, "distance_m", x)
        object.__setattr__(self, "elevation_m", z)

    @property
    def start_m(self) -> float:
        return float(self.distance_m[0])

    @property
    def end_m(self) -> float:
        return float(self.distance_m[-1])

    def elevation(self, x_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        x = np.asarray(x_m, dtype=float)
        tol = 1e-9 * max(1.0, abs(self.end_m))
        if np.any(x < self.start_m - tol) or np.any(x > self.end_m + tol):
            raise GuidewayValueError(
                "distance",
                (float(np.min(x)), float(np.max(x))),
                f"the run leaves the measured profile [{self.start_m:g}, {self.end_m:g}] m",
            )
        return np.interp(x, self.distance_m, self.elevation_m)

    def gradient(self, x_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``dz/dx`` of the interpolant (the segment to the right at a sample)."""
        x = np.asarray(x_m, dtype=float)
        self.elevation(x)  # range check
        seg = np.clip(
            np.searchsorted(self.distance_m, x, side="right") - 1, 0, self.distance_m.size - 2
        )
        dz = np.diff(self.elevation_m) / np.diff(self.distance_m)
        return np.asarray(dz[seg], dtype=float)

    @classmethod
    def from_csv(cls, path: str | Path) -> MeasuredProfile:
        """Read ``distance_m,elevation_m`` (header optional; first two columns are used)."""
        p = Path(path)
        if not p.is_file():
            raise GuidewayValueError("profile_csv", str(p), "file not found")
        xs: list[float] = []
        zs: list[float] = []
        with p.open(newline="", encoding="utf-8") as fh:
            for line_no, row in enumerate(csv.reader(fh), start=1):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    x, z = float(row[0]), float(row[1])
                except (ValueError, IndexError):
                    if line_no == 1:
                        continue  # header
                    raise GuidewayValueError(
                        f"{p.name}: line {line_no}", row, "needs two numbers: distance, elevation"
                    ) from None
                xs.append(x)
                zs.append(z)
        return cls(np.array(xs), np.array(zs), name=p.stem)
