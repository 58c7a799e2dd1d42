"""Design inversion: the largest tolerable span-periodic perturbation for a ride limit.

The models are linear, so every RMS scales with the perturbation amplitude ``a``. For a
reference amplitude ``a_0`` with largest RMS body acceleration ``A_0`` anywhere along the
car(s) and largest RMS gap variation ``S_0``, the largest tolerable amplitude is ::

    a_max = a_0 min(acc_limit / A_0, gap_limit / S_0)

exactly ([NMI92 Tables 4.3, 4.6, 4.9]: ``acc_limit = 0.04 g``, no gap limit). The result
names the governing constraint (``acceleration`` or ``gap``) and where it governs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from guideway.errors import GuidewayValueError, check_positive
from guideway.models.span_profiles import PeriodicProfile
from guideway.models.vehicle import Car, Train
from guideway.solvers.periodic import PeriodicResponse, PeriodicSteadyStateSolver

__all__ = ["TOLERANCE_COLUMNS", "tolerable_amplitude", "tolerance_from_response"]

TOLERANCE_COLUMNS = [
    "design",
    "amplitude",
    "governing_constraint",
    "governing_car",
    "governing_location",
    "acc_rms_g",
    "gap_rms_m",
]


def _amplitude(profile: PeriodicProfile) -> float:
    a = getattr(profile, "amplitude", None)
    if a is None:
        raise GuidewayValueError(
            "profile", type(profile).__name__, "needs an 'amplitude' (step, ramp or camber profile)"
        )
    return float(a)


def tolerable_amplitude(
    vehicle: Car | Train | Sequence[Car | Train],
    *,
    profile: PeriodicProfile,
    speed_m_per_s: float,
    acc_limit_g: float = 0.04,
    gap_limit_m: float | None = None,
    standard_gravity: float = 9.81,
    solver: PeriodicSteadyStateSolver | None = None,
) -> xr.Dataset:
    """Largest amplitude of ``profile`` (its own unit: m for steps and camber, rad for
    slopes) that keeps every RMS body acceleration within ``acc_limit_g`` [g] and, if given,
    every RMS gap variation within ``gap_limit_m`` [m].

    Returns an :class:`xarray.Dataset` over dimension ``design`` (like every solver result)
    with the variables of :data:`TOLERANCE_COLUMNS` (each with its ``units``):
    ``amplitude``, ``governing_constraint`` (``acceleration`` or ``gap``),
    ``governing_car``, ``governing_location``, and ``acc_rms_g`` / ``gap_rms_m``, the
    largest values at the tolerable amplitude. ``.to_dataframe()`` gives the table (one
    row per design). The steady state at the profile's own amplitude is solved here;
    :func:`tolerance_from_response` does the rest.
    """
    _limits(acc_limit_g, gap_limit_m, standard_gravity)  # bad limits before the solve
    _amplitude(profile)
    response = (solver or PeriodicSteadyStateSolver()).solve(
        vehicle, profile=profile, speed_m_per_s=speed_m_per_s
    )
    return tolerance_from_response(
        response,
        acc_limit_g=acc_limit_g,
        gap_limit_m=gap_limit_m,
        standard_gravity=standard_gravity,
    )


def tolerance_from_response(
    response: PeriodicResponse,
    *,
    acc_limit_g: float = 0.04,
    gap_limit_m: float | None = None,
    standard_gravity: float = 9.81,
) -> xr.Dataset:
    """The tolerable amplitude (see :func:`tolerable_amplitude`) from a steady-state
    ``response`` already solved at its profile's amplitude ``a_0``: every RMS scales with
    the amplitude, so ``a_max = a_0 min(acc_limit / A_0, gap_limit / S_0)``."""
    acc_limit, gap_limit = _limits(acc_limit_g, gap_limit_m, standard_gravity)
    profile = response.profile
    a0 = _amplitude(profile)
    rms = response.rms
    if "design" not in rms.dims:
        rms = rms.expand_dims("design")
    rows = [
        {"design": d}
        | _governing(rms.isel(design=d), abs(a0), acc_limit, gap_limit, standard_gravity, profile)
        for d in range(rms.sizes["design"])
    ]
    frame = pd.DataFrame(rows, columns=TOLERANCE_COLUMNS).set_index("design")
    ds = xr.Dataset.from_dataframe(frame)
    amplitude_unit = "rad" if type(profile).__name__ == "RampProfile" else "m"
    for name, unit in zip(
        TOLERANCE_COLUMNS[1:], (amplitude_unit, "1", "1", "1", "g", "m"), strict=True
    ):
        ds[name].attrs["units"] = unit
    ds.attrs.update(
        profile=type(profile).__name__,
        speed_m_per_s=float(response.speed_m_per_s),
        acc_limit_g=float(acc_limit_g),
        standard_gravity=float(standard_gravity),
    )
    if gap_limit is not None:
        ds.attrs["gap_limit_m"] = gap_limit
    return ds


def _limits(
    acc_limit_g: float, gap_limit_m: float | None, standard_gravity: float
) -> tuple[float, float | None]:
    """The acceleration limit [m/s^2] and the gap limit [m] (None: no gap limit), checked."""
    acc_limit = check_positive("acc_limit_g", acc_limit_g) * check_positive(
        "standard_gravity", standard_gravity
    )
    return acc_limit, None if gap_limit_m is None else check_positive("gap_limit_m", gap_limit_m)


def _governing(
    r: xr.Dataset,
    a0: float,
    acc_limit: float,
    gap_limit: float | None,
    standard_gravity: float,
    profile: PeriodicProfile,
) -> dict[str, object]:
    """One design's row: the amplitude scale of the tighter constraint and where it governs."""
    acc = r["acceleration"]
    gap = r["gap"]
    i_acc = int(np.argmax(acc.values))
    i_gap = int(np.argmax(gap.values))
    acc0, gap0 = float(acc[i_acc]), float(gap[i_gap])
    if acc0 <= 0.0:
        raise GuidewayValueError(
            "profile", type(profile).__name__,
            "excites no acceleration (its amplitude is zero or too small to resolve); "
            "give it a non-zero step_height_m / camber_m / ramp height",
        )  # fmt: skip
    scale_acc = acc_limit / acc0
    scale_gap = gap_limit / gap0 if gap_limit is not None and gap0 > 0 else np.inf
    if scale_gap < scale_acc:
        scale, constraint = scale_gap, "gap"
        car, loc = int(r["suspension_car"][i_gap]), str(r["suspension_location"][i_gap].values)
    else:
        scale, constraint = scale_acc, "acceleration"
        car, loc = int(r["point_car"][i_acc]), str(r["point_location"][i_acc].values)
    return {
        "amplitude": a0 * scale,
        "governing_constraint": constraint,
        "governing_car": car,
        "governing_location": loc,
        "acc_rms_g": acc0 * scale / standard_gravity,
        "gap_rms_m": gap0 * scale,
    }


def rms_dataset_max(ds: xr.Dataset, quantity: str) -> float:
    """Largest value of ``quantity`` in an RMS dataset."""
    return float(ds[quantity].max())
