"""Modal analysis of a car or train [PH 11-21]: natural frequencies, damping, mode shapes.

The free vibration of ``M q'' + C q' + K q = 0`` (guideway held still) has poles ``p``
(eigenvalues of the first-order state matrix). For each underdamped mode (a complex pair,
reported once with ``Im p > 0``)::

    natural frequency  f_n = |p| / 2 pi,    damping ratio  zeta = -Re p / |p|

An overdamped mode gives two real poles, each reported with ``zeta = 1`` and ``f_n = |p|/2pi``.
Heave/pitch *participation* of a mode is the share of the body's kinetic energy in each
motion: ``m_s |z|^2`` vs ``I_v |theta|^2`` (magnet modules excluded).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import xarray as xr

from guideway.models.equations import assemble
from guideway.models.linear_system import held_still_matrix
from guideway.models.vehicle import Car, Train
from guideway.solvers.frequency import frequency_response_array

__all__ = ["heave_pitch_phase", "modal_analysis"]


def modal_analysis(vehicle: Car | Train) -> xr.Dataset:
    """Modes of one vehicle, by ascending natural frequency (dim ``mode``).

    Variables: ``natural_frequency_hz``, ``damped_frequency_hz``, ``damping_ratio``,
    ``heave_participation``, ``pitch_participation`` (first car's body), ``car`` (the car
    whose body moves most) and ``shape`` (complex, dims ``mode``, ``dof``).
    """
    model = assemble(vehicle)
    n = model.n_dof
    poles, vecs = np.linalg.eig(held_still_matrix(model)[0])
    keep = poles.imag >= -1e-12 * np.abs(poles)
    poles, shapes = poles[keep], vecs[:n, keep]
    order = np.argsort(np.abs(poles))
    poles, shapes = poles[order], shapes[:, order]
    mags = np.abs(poles)
    shapes = shapes / shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    masses = np.diag(model.mass[0])
    labels = model.dof_labels
    heave = np.zeros(poles.size)
    pitch = np.zeros(poles.size)
    car_of = np.zeros(poles.size, dtype=int)
    for k in range(poles.size):
        energies = []
        for c in range(model.n_cars):
            ez = sum(
                masses[i] * abs(shapes[i, k]) ** 2
                for i, lab in enumerate(labels)
                if lab == f"car{c}.heave"
            )
            ep = sum(
                masses[i] * abs(shapes[i, k]) ** 2
                for i, lab in enumerate(labels)
                if lab == f"car{c}.pitch"
            )
            energies.append((ez + ep, ez, ep))
        c_best = int(np.argmax([e[0] for e in energies]))
        total, ez, ep = energies[c_best]
        car_of[k] = c_best
        heave[k] = ez / total if total > 0 else 0.0
        pitch[k] = ep / total if total > 0 else 0.0
    return xr.Dataset(
        {
            "natural_frequency_hz": ("mode", mags / (2 * np.pi)),
            "damped_frequency_hz": ("mode", np.abs(poles.imag) / (2 * np.pi)),
            "damping_ratio": ("mode", -poles.real / mags),
            "heave_participation": ("mode", heave),
            "pitch_participation": ("mode", pitch),
            "car": ("mode", car_of),
            "pole": ("mode", poles),
            "shape": (("dof", "mode"), shapes),
        },
        coords={"dof": list(labels)},
    )


def heave_pitch_phase(
    car: Car, *, frequency_hz: npt.ArrayLike, speed_m_per_s: float
) -> xr.DataArray:
    """Heave-pitch phase difference ``arg(H_z) - arg(H_theta)`` [rad], in ``(-pi, pi]``.

    Phase of the c.g. heave response minus that of the pitch response (nose up positive) to
    the guideway profile at ``speed_m_per_s`` [PH 20]. For a symmetric car the heave and
    pitch input sums ``sum_n exp(-T_n s)`` (real) and ``sum_n x_n exp(-T_n s)`` (imaginary)
    are 90 degrees apart at every frequency, so when the two modes have equal frequency and
    damping this is the constant ``-pi/2`` of [PH] -- reported here as ``+-pi/2``, the sign
    flipping where one of the (real-valued) sums changes sign.
    """
    model = assemble(car)
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    h = frequency_response_array(model, f, speed_m_per_s)[0]
    idx = {o.quantity: i for i, o in enumerate(model.outputs) if o.car == 0}
    phase = np.angle(h[:, idx["heave_acceleration"]] / h[:, idx["pitch_acceleration"]])
    return xr.DataArray(phase, dims=("frequency",), coords={"frequency": f}, attrs={"units": "rad"})
