"""Time-domain solver for rigid guideways: exact discretisation of the linear model.

For any profile ``z_g(x)`` (span-periodic, measured, or a sum), the model
``M q'' + C q' + K q = K_g u + C_g u'`` is written without the input derivative, in the
states ``q`` and ``p = M q' - C_g u`` (the momentum less the damper's share of the input)::

    q' = M^-1 p + M^-1 C_g u
    p' = -K q - C M^-1 p + (K_g - C M^-1 C_g) u

``p`` is continuous across a step of ``u``; the jump of ``q'`` that the damper's impulse
causes is the ``M^-1 C_g u`` term. Between samples the inputs are taken linear (first-order
hold) and the state equation is integrated **exactly** with the matrix exponential of the
augmented system ``[[A, B, 0], [0, 0, I], [0, 0, 0]]``; with each input sampled at its left
and right limits, piecewise-linear inputs whose breakpoints fall on samples are reproduced
exactly. Accelerations are the regular part (the Dirac of an impulse excluded, as in
:mod:`guideway.solvers.periodic`): ``q''_reg = M^-1 (-C q' - K q + K_g u + C_g u'_reg)``
with ``u'_reg = v dz_g/dx`` the input rate away from jumps (from the profile's ``gradient``;
over a pad, ``v (z(x + L_p/2) - z(x - L_p/2)) / L_p`` exactly).

The vehicle starts at rest in static equilibrium on the profile at its starting position.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import scipy.linalg
import xarray as xr

from guideway.errors import GuidewayValueError, check_positive
from guideway.models.equations import LinearModel, assemble
from guideway.models.linear_system import momentum_state_space, vehicle_poles
from guideway.models.profiles import GuidewayProfile
from guideway.models.span_profiles import PeriodicProfile
from guideway.models.vehicle import Car, Train
from guideway.solvers.results import (
    DISPLACEMENT_VARIABLES,
    ResultAccessors,
    ResultDataset,
    add_displacements,
    as_result,
    callable_dataset,
    displacement_rows,
    history_psd,
    outputs_to_dataset,
)

__all__ = [
    "TimeDomainSolver",
    "TimeResponse",
    "discretise",
    "input_state_space",
    "pad_gradients",
    "pad_inputs",
    "periodic_steady_state",
    "simulate",
]

FloatArray = npt.NDArray[np.float64]
Elevation = Callable[[FloatArray], FloatArray]

#: Gauss-Legendre points for pad-averaged elevation
_PAD_NODES, _PAD_WEIGHTS = np.polynomial.legendre.leggauss(8)


def input_state_space(model: LinearModel, design: int = 0) -> tuple[FloatArray, ...]:
    """``(A, B, C, D, E)`` of :func:`guideway.models.linear_system.momentum_state_space`
    (states ``[q, p]``, input ``u``, ``y = C x + D u + E u'_reg``), as plain arrays of one
    design; kept for callers of the tuple form."""
    system = momentum_state_space(model, design)
    return system.a[0], system.b[0], system.c[0], system.d[0], system.e[0]


def discretise(
    a: FloatArray, b: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """First-order-hold exact discretisation: ``x+ = Phi x + G0 u_n + G1 u_{n+1}``."""
    n, m = b.shape
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n] = a * dt
    big[:n, n : n + m] = b * dt
    big[n : n + m, n + m :] = np.eye(m)
    e = scipy.linalg.expm(big)
    phi = e[:n, :n]
    gamma1 = e[:n, n : n + m]  # int_0^dt e^{As} ds B
    gamma2 = e[:n, n + m :]  # int_0^dt e^{As}(dt - s) ds B / dt
    return phi, gamma1 - gamma2, gamma2


@dataclasses.dataclass(frozen=True, kw_only=True)
class TimeResponse(ResultAccessors):
    """Time histories of every output (the accessors of
    :class:`~guideway.solvers.results.SolverResult`).

    ``history`` holds the values at each sample (right limits where an output jumps),
    ``history_left`` the left limits; they differ only at samples where an input steps.
    Besides the model's outputs both carry the absolute body ``displacement`` at every
    reported point [m, up] and each car's ``heave`` [m] and ``pitch`` [rad] (from static
    equilibrium on a rigid level guideway). ``rms`` and ``peak`` are over the whole run;
    :meth:`rms_over` and :meth:`peak_over` over a window.
    """

    history: xr.Dataset
    history_left: xr.Dataset
    time_step_s: float
    final_state: FloatArray

    @property
    def duration_s(self) -> float:
        """How long the run lasted [s] (its last step may be shorter than the others)."""
        return float(self.history["time"].values[-1])

    @staticmethod
    def _outputs(ds: xr.Dataset) -> xr.Dataset:
        """The model's outputs (RMS and peaks are of these, not of the displacements)."""
        return ds.drop_vars([v for v in DISPLACEMENT_VARIABLES if v in ds.data_vars])

    def _mask(self, start_s: float, end_s: float | None) -> npt.NDArray[np.bool_]:
        t = self.history["time"].values
        end = float(t[-1]) if end_s is None else end_s
        tol = 1e-9 * self.time_step_s
        return np.asarray((t >= start_s - tol) & (t <= end + tol))

    def window(self, start_s: float, end_s: float | None = None) -> xr.Dataset:
        return self.history.isel(time=self._mask(start_s, end_s))

    @functools.cached_property
    def rms(self) -> xr.Dataset:
        """RMS over the whole run (:meth:`rms_over`); calling it, the method form of
        earlier versions, is deprecated."""
        return callable_dataset(self.rms_over(), "TimeResponse.rms", "rms_over", self.rms_over)

    @functools.cached_property
    def peak(self) -> xr.Dataset:
        """Largest ``|y|`` over the whole run (:meth:`peak_over`); calling it is deprecated."""
        return callable_dataset(self.peak_over(), "TimeResponse.peak", "peak_over", self.peak_over)

    @functools.cached_property
    def psd(self) -> xr.Dataset:
        """Welch estimate of the PSDs of the history
        (:func:`~guideway.solvers.results.history_psd`)."""
        return history_psd(self._outputs(self.history).drop_vars("train_position_m"))

    def rms_over(self, start_s: float = 0.0, end_s: float | None = None) -> ResultDataset:
        """RMS over ``[start_s, end_s]``: trapezoidal in time, each interval from the right
        limit at its start to the left limit at its end (exact at steps)."""
        idx = np.flatnonzero(self._mask(start_s, end_s))
        right = self._outputs(self.history).isel(time=idx[:-1])
        left = self._outputs(self.history_left).isel(time=idx[1:])
        t = self.history["time"].values[idx]
        dt = xr.DataArray(np.diff(t), dims="time")
        sq = (
            right.drop_vars(["time", "train_position_m"]) ** 2
            + left.drop_vars(["time", "train_position_m"]) ** 2
        ) / 2
        return as_result(np.sqrt((sq * dt).sum("time") / (t[-1] - t[0])))

    def peak_over(self, start_s: float = 0.0, end_s: float | None = None) -> ResultDataset:
        """Largest ``|y|`` over the window (both limits at steps)."""
        mask = self._mask(start_s, end_s)
        right = abs(self._outputs(self.history).isel(time=mask)).max("time")
        left = abs(self._outputs(self.history_left).isel(time=mask)).max("time")
        return as_result(xr.concat([right, left], dim="limit").max("limit"))


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class TimeDomainSolver:
    """Linear time integration on a rigid guideway, exact for piecewise-linear inputs.

    Parameters
    ----------
    time_step_s
        Sample interval [s]; default ``1 / (100 f_max)`` with ``f_max`` the vehicle's
        highest natural frequency.
    points_m, model_i_pitch_quirk
        As for the other solvers.
    """

    time_step_s: float | None = None
    points_m: tuple[float, ...] = ()
    model_i_pitch_quirk: bool = False

    def solve(
        self,
        vehicle: Car | Train,
        *,
        profile: GuidewayProfile,
        speed_m_per_s: float,
        duration_s: float,
        start_m: float = 0.0,
    ) -> TimeResponse:
        """Run ``vehicle`` over ``profile`` (anything with ``elevation(x)``) for
        ``duration_s``, the train origin starting at ``start_m``."""
        if not callable(getattr(profile, "elevation", None)):
            raise GuidewayValueError("profile", profile, "needs an elevation(x) method")
        speed = check_positive("speed_m_per_s", speed_m_per_s)
        duration = check_positive("duration_s", duration_s)
        model = assemble(
            vehicle, points_m=self.points_m, model_i_pitch_quirk=self.model_i_pitch_quirk
        )
        poles = vehicle_poles(model, finite_run=True)
        f_max = float(np.abs(poles).max()) / (2 * np.pi)
        dt = check_positive("time_step_s", self.time_step_s or 1.0 / (100.0 * max(f_max, 1e-300)))
        # a shortened final step ends the run at duration_s exactly (never past the profile)
        n_steps = max(1, int(np.ceil(duration / dt - 1e-9)))
        t = np.arange(n_steps + 1, dtype=np.float64) * dt
        t[-1] = duration
        return simulate(model, profile, speed, t, start_m=start_m)


def simulate(
    model: LinearModel,
    profile: GuidewayProfile,
    speed: float,
    t: FloatArray,
    *,
    start_m: float = 0.0,
    initial_state: FloatArray | None = None,
    design: int = 0,
) -> TimeResponse:
    """Integrate design ``design`` of ``model`` over the time grid ``t`` (from 0): uniform,
    except that its last step may be shorter (a run that ends at a given time).

    ``initial_state`` is ``[q, p]`` at ``t = 0``; by default static equilibrium at rest on the
    profile under the starting position.
    """
    dt = float(t[1] - t[0])
    system = momentum_state_space(model, design)
    x_train = np.asarray(start_m + speed * t, dtype=np.float64)
    eps = 1e-9 * dt * speed
    u_right = pad_inputs(profile, model, x_train + eps)  # (N+1, m): u(t_n+)
    u_left = pad_inputs(profile, model, x_train - eps)  # u(t_n-)
    n = model.n_dof
    if initial_state is None:
        initial_state = np.concatenate(
            [
                np.linalg.solve(
                    model.stiffness[design], model.input_stiffness[design] @ u_right[0]
                ),
                -model.input_damping[design] @ u_right[0],
            ]
        )
    x = _step_states(system.a[0], system.b[0], t, u_right, u_left, initial_state)
    c_out, d_out, e_out = system.c[0], system.d[0], system.e[0]
    rate_right = speed * pad_gradients(profile, model, x_train + eps)
    rate_left = speed * pad_gradients(profile, model, x_train - eps)
    y_right = x @ c_out.T + u_right @ d_out.T + rate_right @ e_out.T
    y_left = x @ c_out.T + u_left @ d_out.T + rate_left @ e_out.T

    def dataset(y: FloatArray) -> xr.Dataset:
        return outputs_to_dataset(
            y[None],
            model,
            leading_dims=("design", "time"),
            leading_coords={
                "time": ("time", t, {"units": "s"}),
                "train_position_m": ("time", x_train, {"units": "m"}),
            },
            squeeze_design=True,
            attrs={"speed_m_per_s": speed, "time_step_s": dt, "start_m": start_m},
        )

    disp = x[:, :n] @ displacement_rows(model, design).T  # continuous: both limits
    return TimeResponse(
        history=add_displacements(dataset(y_right), model, disp),
        history_left=add_displacements(dataset(y_left), model, disp),
        time_step_s=dt,
        final_state=x[-1],
    )


def _step_states(
    a: FloatArray,
    b: FloatArray,
    t: FloatArray,
    u_right: FloatArray,
    u_left: FloatArray,
    initial_state: FloatArray,
) -> FloatArray:
    """States (T, 2n) by the exact first-order-hold recursion ``x+ = Phi x + G0 u_n+ +
    G1 u_(n+1)-`` (:func:`discretise`), the last step shortened where ``t`` ends so."""
    dt = float(t[1] - t[0])
    phi, g0, g1 = discretise(a, b, dt)
    forcing = u_right[:-1] @ g0.T + u_left[1:] @ g1.T
    last = float(t[-1] - t[-2])
    last_phi = phi
    if t.size > 2 and abs(last - dt) > 1e-9 * dt:
        last_phi, lg0, lg1 = discretise(a, b, last)
        forcing[-1] = u_right[-2] @ lg0.T + u_left[-1] @ lg1.T
    x = np.zeros((t.size, a.shape[0]))
    x[0] = initial_state
    for i in range(t.size - 2):
        x[i + 1] = phi @ x[i] + forcing[i]
    x[-1] = last_phi @ x[-2] + forcing[-1]
    return x


def periodic_steady_state(
    model: LinearModel, profile: PeriodicProfile, speed: float, n_samples: int, *, design: int = 0
) -> TimeResponse:
    """One period of the exact periodic steady state, by time integration.

    The state after one period from rest is ``x_T = Phi_T x_0 + f``; the periodic solution
    has ``x_T = x_0``, so ``x_0 = (I - Phi_T)^-1 f`` with ``Phi_T = Phi^N`` (the vehicle's
    stability makes ``I - Phi_T`` invertible). Then one more period from ``x_0``.
    """
    period = profile.period_m / speed
    t = np.linspace(0.0, period, n_samples + 1)
    n2 = 2 * model.n_dof
    from_rest = simulate(model, profile, speed, t, initial_state=np.zeros(n2), design=design)
    system = momentum_state_space(model, design)
    phi, _, _ = discretise(system.a[0], system.b[0], float(t[1] - t[0]))
    phi_t = np.linalg.matrix_power(phi, n_samples)
    x0 = np.linalg.solve(np.eye(n2) - phi_t, from_rest.final_state)
    return simulate(model, profile, speed, t, initial_state=x0, design=design)


def pad_gradients(profile: GuidewayProfile, model: LinearModel, x_train: FloatArray) -> FloatArray:
    """``dz/dx`` under every suspension, jumps excluded (pad average where pads are finite)."""
    x = x_train[:, None] + model.input_positions_m[None, :]
    slope = getattr(profile, "gradient", None)
    if slope is None:
        raise GuidewayValueError("profile", profile, "needs a gradient(x) method (dz/dx)")
    s = np.asarray(slope(x), dtype=float)
    pads = model.pad_lengths_m
    for j in np.flatnonzero(pads > 0):
        half = 0.5 * pads[j]
        s[:, j] = (profile.elevation(x[:, j] + half) - profile.elevation(x[:, j] - half)) / pads[j]
    return s


def pad_inputs(profile: GuidewayProfile, model: LinearModel, x_train: FloatArray) -> FloatArray:
    """Elevation under every suspension (pad-averaged where pads are finite)."""
    x = x_train[:, None] + model.input_positions_m[None, :]
    u = np.asarray(profile.elevation(x), dtype=float)
    pads = model.pad_lengths_m
    for j in np.flatnonzero(pads > 0):
        pts = x[:, j : j + 1] + 0.5 * pads[j] * _PAD_NODES[None, :]
        u[:, j] = 0.5 * np.asarray(profile.elevation(pts), dtype=float) @ _PAD_WEIGHTS
    return u
