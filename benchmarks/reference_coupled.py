"""A research-grade reference implementation of the flexible-guideway study (Section 5:
Figs. 5.1/5.2, Section 5.3, Table 5.3), for ``bench_reference.py``.

What a careful researcher would write with numpy, independent of guideway's solvers: the
vehicle matrices ``M, C, K, K_g, C_g, K_gg, C_gg`` and output rows come from
``guideway.models.equations.assemble`` and the beam modes (frequencies, modal masses, mode
shapes) from ``guideway.models.beams`` (the physics being reproduced); the cases and the
span scaling from ``guideway.studies.flexible`` (the study's inputs). Everything else is
here:

* the coupled equations in first-order form (docs/models.md §5.2): beam modes ``eta`` and
  vehicle dofs ``q``, each suspension ``k`` seeing ``u_k = -P_k eta`` and
  ``u'_k = -P_k eta' - v P'_k eta`` (``P`` the pad average of the modes under its pad,
  ``P'`` its slope) and loading the beams with ``W_k + K_gg u + C_gg u' - K_g^T q - C_g^T q'``
  spread over the pad;
* classical fourth-order Runge-Kutta with a fixed step, **vectorised over cases**: the cases
  of one batch share the train and the beam type (their spans differ in ``y*``, ``f*``), so
  the dense pad operators ``P(t), P'(t)`` (closed-form pad integrals of ``sqrt(2) sin``
  for single spans, the beam's finite-element shapes for two-span beams) are computed
  once per chunk of steps for the whole batch;
* RMS over each guideway period by the trapezoidal rule on the step samples; the largest
  midspan deflection over the last two periods;
* the pressure-load figures: RK4 on the modal equations of a uniform load crossing the
  beam, all ``(L_p/L_s, V_c)`` cases of a figure in one batch (each with its own step).

Each run settles by the study's own criterion (the same periods as guideway's where both
settle at the same span). The step of a batch is the finest of its cases' study steps
(``guideway.studies.flexible.train_time_step``: what guideway's study takes, a whole
number per span; RK4 is fourth order, guideway's generalised-alpha second), unless
classical RK4 is unstable there: then the largest stable step, a whole number per span --
the fewest steps per span at which ``|R(lambda dt)| <= 1``, ``R(z) = 1 + z + z^2/2 + z^3/6
+ z^4/24``, for every eigenvalue ``lambda`` of the coupled system's matrix (beam modes
under the train and the vehicle, sampled at eight instants over a span crossing with the
train on the chain; the stability boundary is ``|lambda dt| ~ 2.8`` for the lightly damped
beam modes). :data:`STEPS` counts the cases run and those that needed the stable step
(the fastest eigenvalues are the highest beam modes, ``|lambda dt| <= 1.6`` at the study
step: none of the study's cases needs it) and the check's CPU time.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.equations import assemble
from guideway.models.parameter_sets import (
    NMI92_FLEX_SPAN_M,
    NMI92_FLEX_VEHICLE_MASS_KG,
    nmi92_flex_car,
    nmi92_flex_design,
)
from guideway.models.vehicle import Train
from guideway.studies.flexible import (
    MAX_SETTLING_SPANS,
    SETTLING_CHECKS,
    SETTLING_TOLERANCE,
    G,
    span_for,
    train_time_step,
)

CHUNK = 256  # steps whose pad operators are evaluated together
#: train runs made, those whose step was made finer than the study step for RK4's
#: stability (the batch's step is then the largest stable one), and the CPU time [s] of the
#: stability checks (not part of the reference's computation: bench_reference.py leaves it
#: out of the reference's time)
STEPS = {"cases": 0, "stability_limited": 0, "check_cpu_s": 0.0}


@dataclasses.dataclass(frozen=True)
class TrainCase:
    """One train run of the study."""

    model: str
    f_u_hz: float
    span_type: str
    train_cars: int
    y_star_m: float
    f_star_hz: float | None
    speed_m_per_s: float = 125.0

    @property
    def structure(self) -> tuple[Any, ...]:
        return (self.model, self.f_u_hz, self.span_type, self.train_cars, self.speed_m_per_s)


def _pad_operators(modes: Any, starts: np.ndarray, x: np.ndarray, pad: float, nm: int,
                   closed_form: bool) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Dense ``P, P'`` ``(T, beams x modes, suspensions)`` at pad centres ``x`` ``(T, m)``."""
    n_t, m = x.shape
    length = modes.length_m
    p = np.zeros((n_t, starts.size * nm, m))
    dp = np.zeros_like(p)
    half = 0.5 * pad
    first = np.floor((x - half - starts[0]) / length).astype(int)
    k = np.arange(1, nm + 1) * np.pi / (length if closed_form else 1.0)
    for slot in (0, 1):
        beam = first + slot
        ok = (beam >= 0) & (beam < starts.size)
        xr = x - starts[np.clip(beam, 0, starts.size - 1)]
        ok &= (xr + half > 0.0) & (xr - half < length)
        ti, si = np.nonzero(ok)
        xs = xr[ti, si]
        a, b = np.clip(xs - half, 0.0, length), np.clip(xs + half, 0.0, length)
        if closed_form:  # (1/L_p) int sqrt(2) sin(k x) dx, and its derivative in the centre
            avg = math.sqrt(2.0) * (np.cos(k[:, None] * a) - np.cos(k[:, None] * b)) / k[:, None]
            slope = math.sqrt(2.0) * (np.sin(k[:, None] * b) - np.sin(k[:, None] * a))
            avg, slope = avg / pad, slope / pad
        else:
            avg = modes.pad_average(xs, pad)
            slope = (modes.shape(xs + half) - modes.shape(xs - half)) / pad
        rows = beam[ti, si][None, :] * nm + np.arange(nm)[:, None]
        p[ti[None, :], rows, si[None, :]] = avg
        dp[ti[None, :], rows, si[None, :]] = slope
    return p, dp


class _Batch:
    """Cases sharing a train and a beam type: the arrays of the batched right-hand side."""

    def __init__(self, cases: Sequence[TrainCase]) -> None:
        c0 = cases[0]
        car = nmi92_flex_car(nmi92_flex_design(c0.model, c0.f_u_hz))
        self.train = Train.of_identical_cars(car, c0.train_cars, NMI92_FLEX_SPAN_M)
        model = assemble(self.train)
        self.model = model
        self.n_spans, n_modes = (1, 6) if c0.span_type == "single" else (2, 12)
        self.speed = c0.speed_m_per_s
        self.period_m = self.n_spans * NMI92_FLEX_SPAN_M
        self.spans = [span_for(c.y_star_m, c.f_star_hz) for c in cases]
        n_beams = math.ceil((MAX_SETTLING_SPANS + 2 * self.n_spans + 1) / self.n_spans)
        self.guideways = [
            Guideway(beam=ContinuousBeam(span=s, n_spans=self.n_spans, n_modes=n_modes),
                     n_beams=n_beams) for s in self.spans
        ]  # fmt: skip
        self.modes = [g.beam.modes() for g in self.guideways]
        m0 = self.modes[0]
        self.nm = m0.n_modes
        self.closed_form = c0.span_type == "single"
        self.starts = self.guideways[0].beam_starts_m()
        nb = self.starts.size
        # per case: modal mass, damping, stiffness of every mode of every beam (B, nb*nm)
        mass = np.array([md.mass_per_length_kg_m * md.length_m for md in self.modes])
        self.mb = np.repeat(mass[:, None], nb * self.nm, axis=1)
        self.cb = np.array([np.tile(2 * md.damping_ratio * md.omega, nb) for md in self.modes])
        self.cb *= self.mb
        self.kb = np.array([np.tile(md.omega**2, nb) for md in self.modes]) * self.mb
        mid = self.guideways[0].midspans_m()
        self.mid_shape = np.zeros((mid.size, nb * self.nm))
        for j, x0 in enumerate(self.starts):
            self.mid_shape[:, j * self.nm : (j + 1) * self.nm] = m0.shape(mid - x0).T
        # vehicle: the same for every case of the batch
        self.minv = np.linalg.inv(model.mass[0])
        self.c, self.k = model.damping[0], model.stiffness[0]
        self.kg, self.cg = model.input_stiffness[0], model.input_damping[0]
        self.kgg, self.cgg = model.input_self_stiffness[0], model.input_self_damping[0]
        gravity = -G * np.diag(model.mass[0]) * model.translation
        self.weights = -(self.kg.T @ np.linalg.solve(self.k, gravity))
        self.x_in, self.pads = model.input_positions_m, model.pad_lengths_m
        front = float(np.max(self.x_in + 0.5 * self.pads))
        rear = float(np.min(self.x_in - 0.5 * self.pads))
        self.origin0 = self.starts[0] - (front - rear + 1e-6) - front
        self.nv = model.n_dof
        self.dt = self._step(cases)

    def _step(self, cases: Sequence[TrainCase]) -> float:
        """The finest of the cases' study steps (a whole number per span), or the largest
        step (a whole number per span) at which RK4 is stable for every case if finer."""
        span_s = NMI92_FLEX_SPAN_M / self.speed
        cpu = time.process_time()
        lam = self._eigenvalues(span_s, cases[0].train_cars)  # (B, eigenvalues)
        n = 1
        for b, guideway in enumerate(self.guideways):
            study = round(span_s / train_time_step(self.train, guideway, speed_m_per_s=self.speed))
            stable = study
            while np.max(np.abs(_rk4_factor(lam[b] * span_s / stable))) > 1.0 + 1e-9:
                stable += 1
            STEPS["cases"] += 1
            STEPS["stability_limited"] += int(stable > study)
            n = max(n, stable)
        STEPS["check_cpu_s"] += time.process_time() - cpu
        return span_s / n

    def _eigenvalues(self, span_s: float, cars: int) -> np.ndarray:
        """Eigenvalues ``(B, k)`` of the coupled system's matrix ``ds/dt = A(t) s + f`` per
        case at eight instants over a span crossing, the train's front a period onto the
        chain (``A``'s columns: the right-hand side of unit states less that of zero)."""
        out, n_b = [], len(self.spans)
        for t in (cars + self.n_spans + np.arange(8) / 8.0) * span_s:
            rows = self.active(t, t)
            p, dp = self.operators(np.array([t]), rows)
            n = 2 * (self.nv + rows.stop - rows.start)
            units = np.tile(np.vstack([np.zeros(n), np.eye(n)]), (n_b, 1))  # zero, then e_i
            beams = tuple(np.repeat(a[:, rows], n + 1, axis=0) for a in (self.mb, self.cb, self.kb))
            d = self.rhs(units, p[0], dp[0], rows, beams)[0].reshape(n_b, n + 1, n)
            out.append(np.linalg.eigvals(np.swapaxes(d[:, 1:] - d[:, :1], 1, 2)))
        return np.concatenate(out, axis=1)

    def active(self, t0: float, t1: float) -> slice:
        """Modes of the beams under some pad between ``t0`` and ``t1`` (the beams the train
        has left cannot act on it again and are no longer stepped; those ahead are at
        rest until it arrives)."""
        x = self.origin0 + self.speed * np.array([t0, t1])
        rear = x[0] + float(np.min(self.x_in - 0.5 * self.pads))
        front = x[1] + float(np.max(self.x_in + 0.5 * self.pads))
        length = self.modes[0].length_m
        lo = max(0, int(np.floor((rear - self.starts[0]) / length)))
        hi = min(self.starts.size, int(np.floor((front - self.starts[0]) / length)) + 1)
        hi = max(hi, lo + 1)
        return slice(lo * self.nm, hi * self.nm)

    def operators(self, t: np.ndarray, rows: slice) -> tuple[np.ndarray, np.ndarray]:
        """Dense ``P, P'`` of the modes ``rows`` at the times ``t``."""
        x = self.origin0 + self.speed * t[:, None] + self.x_in[None, :]
        starts = self.starts[rows.start // self.nm : rows.stop // self.nm]
        p = np.zeros((t.size, rows.stop - rows.start, self.x_in.size))
        dp = np.zeros_like(p)
        for pad in np.unique(self.pads):
            cols = np.flatnonzero(self.pads == pad)
            pp, dd = _pad_operators(self.modes[0], starts, x[:, cols], float(pad),
                                    self.nm, self.closed_form)  # fmt: skip
            p[:, :, cols], dp[:, :, cols] = pp, dd
        return p, dp

    def rhs(self, s: np.ndarray, p: np.ndarray, dp: np.ndarray, rows: slice,
            beams: tuple[np.ndarray, ...] | None = None,
            ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Time derivative of the states ``s = [q, q', eta, eta']`` ``(B, n)`` (``eta`` the
        modes ``rows``) and the vehicle accelerations ``q''`` under the operators of one
        instant (``beams``: the modal masses, dampings, stiffnesses of the modes ``rows``
        per row of ``s``, if not the batch's cases)."""
        nv, na = self.nv, rows.stop - rows.start
        q, qd = s[:, :nv], s[:, nv : 2 * nv]
        eta, etad = s[:, 2 * nv : 2 * nv + na], s[:, 2 * nv + na :]
        u = -(eta @ p)
        ud = -(etad @ p) - self.speed * (eta @ dp)
        qdd = (u @ self.kg.T + ud @ self.cg.T - q @ self.k.T - qd @ self.c.T) @ self.minv.T
        force = self.weights + self.kgg * u + self.cgg * ud - q @ self.kg - qd @ self.cg
        mb, cb, kb = beams or (self.mb[:, rows], self.cb[:, rows], self.kb[:, rows])
        etadd = (force @ np.swapaxes(p, -1, -2) - cb * etad - kb * eta) / mb
        return np.concatenate([qd, qdd, etad, etadd], axis=1), qdd

    def outputs(self, s: np.ndarray, qdd: np.ndarray, p: np.ndarray, dp: np.ndarray,
                rows: slice) -> np.ndarray:  # fmt: skip
        """Vehicle outputs ``(B, outputs)`` at a sample."""
        nv, na, model = self.nv, rows.stop - rows.start, self.model
        q, qd = s[:, :nv], s[:, nv : 2 * nv]
        eta, etad = s[:, 2 * nv : 2 * nv + na], s[:, 2 * nv + na :]
        u = -(eta @ p)
        ud = -(etad @ p) - self.speed * (eta @ dp)
        return (q @ model.y_q[0].T + qd @ model.y_v[0].T + qdd @ model.y_a[0].T
                + u @ model.w_u.T + ud @ model.w_v.T)  # fmt: skip


def _rk4_factor(z: np.ndarray) -> np.ndarray:
    """Classical RK4's amplification factor ``R(z)`` of ``y' = lambda y``, ``z = lambda dt``."""
    return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


def _run_batch(cases: Sequence[TrainCase]) -> list[dict[str, float]]:
    """RK4 over the batch, period by period until every case has settled (the study's
    criterion: the reported RMS values change by at most ``SETTLING_TOLERANCE`` over
    ``SETTLING_CHECKS`` successive periods); per case the metrics of its settled period."""
    batch = _Batch(cases)
    dt, n_b = batch.dt, len(cases)
    steps_per_span = round(NMI92_FLEX_SPAN_M / batch.speed / dt)
    per = steps_per_span * batch.n_spans
    first = steps_per_span * (cases[0].train_cars + batch.n_spans)  # front one period in
    n_steps = first + per * (MAX_SETTLING_SPANS // batch.n_spans)
    outputs = batch.model.outputs
    sum_sq = np.zeros((n_b, len(outputs)))
    defl = np.full(n_b, -np.inf)
    history: list[np.ndarray] = []  # reported values per period (B, 4)
    deflections: list[np.ndarray] = []
    result: list[dict[str, float] | None] = [None] * n_b
    prev = None
    nv, nbm = batch.nv, batch.mb.shape[1]
    q = np.zeros((n_b, 2 * nv))
    eta = np.zeros((n_b, 2, nbm))  # displacements and velocities of every mode
    for c0 in range(0, n_steps + 1, CHUNK):
        c1 = min(c0 + CHUNK, n_steps + 1)
        rows = batch.active(c0 * dt, c1 * dt)
        t = dt * np.arange(2 * c0, 2 * c1 + 1) / 2  # samples and half steps
        p_all, dp_all = batch.operators(t, rows)
        mid = batch.mid_shape[:, rows].T
        state = np.concatenate([q, eta[:, 0, rows], eta[:, 1, rows]], axis=1)
        na = rows.stop - rows.start
        for i in range(c0, c1):
            j = 2 * (i - c0)
            k1, qdd = batch.rhs(state, p_all[j], dp_all[j], rows)
            y2 = batch.outputs(state, qdd, p_all[j], dp_all[j], rows) ** 2
            if i > first:
                sum_sq += 0.5 * dt * (y2 + prev)
            prev = y2
            if i >= first:
                np.maximum(defl, (state[:, 2 * nv : 2 * nv + na] @ mid).max(axis=1), out=defl)
            if i > first and (i - first) % per == 0:  # a period ends
                history.append(_reported(outputs, np.sqrt(sum_sq / (per * dt))))
                deflections.append(defl.copy())
                _settle(batch, history, deflections, result)
                if all(r is not None for r in result):
                    return [r for r in result if r is not None]
                sum_sq[:] = 0.0
                defl = (state[:, 2 * nv : 2 * nv + na] @ mid).max(axis=1)
            if i == n_steps:
                break
            k2, _ = batch.rhs(state + 0.5 * dt * k1, p_all[j + 1], dp_all[j + 1], rows)
            k3, _ = batch.rhs(state + 0.5 * dt * k2, p_all[j + 1], dp_all[j + 1], rows)
            k4, _ = batch.rhs(state + dt * k3, p_all[j + 2], dp_all[j + 2], rows)
            state = state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        q = state[:, : 2 * nv]
        eta[:, 0, rows], eta[:, 1, rows] = state[:, 2 * nv : 2 * nv + na], state[:, 2 * nv + na :]
    raise RuntimeError(f"reference: not settled within {MAX_SETTLING_SPANS} spans: {cases}")


def _reported(outputs: Any, rms: np.ndarray) -> np.ndarray:
    """(centre, front, rear) RMS acceleration [g] of the worst car and the largest RMS gap
    ``(B, 4)`` from the RMS of every output ``(B, outputs)``."""
    cols = {"center": [], "s1": [], "s6": [], "gap": []}
    for n, info in enumerate(outputs):
        if info.quantity == "acceleration" and info.location in cols:
            cols[info.location].append(n)
        elif info.quantity == "gap":
            cols["gap"].append(n)
    out = [rms[:, cols[k]].max(axis=1) / G for k in ("center", "s1", "s6")]
    return np.stack([*out, rms[:, cols["gap"]].max(axis=1)], axis=1)


def _settle(batch: _Batch, history: list[np.ndarray], deflections: list[np.ndarray],
            result: list[dict[str, float] | None]) -> None:  # fmt: skip
    """Store the metrics of every case that has just settled."""
    if len(history) <= SETTLING_CHECKS:
        return
    v = np.stack(history[-SETTLING_CHECKS - 1 :])  # (checks + 1, B, 4)
    change = np.max(np.abs(v[1:] / v[:-1] - 1.0), axis=(0, 2))
    for b in np.flatnonzero(change <= SETTLING_TOLERANCE):
        if result[b] is None:
            y_star = batch.spans[b].y_star_m(NMI92_FLEX_VEHICLE_MASS_KG * G)
            last = history[-1][b]
            result[b] = {
                "acc_rms_g_center": float(last[0]), "acc_rms_g_front": float(last[1]),
                "acc_rms_g_rear": float(last[2]), "gap_rms_m": float(last[3]),
                "max_midspan_deflection_over_ystar":
                    float(max(deflections[-1][b], deflections[-2][b])) / y_star,
                "settled_spans": float(batch.n_spans * len(history)),
            }  # fmt: skip


def run_trains(cases: Sequence[TrainCase]) -> list[dict[str, float]]:
    """Every case's metrics, the cases sharing a structure stepped together."""
    out: list[dict[str, float] | None] = [None] * len(cases)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault(c.structure, []).append(i)
    for idx in groups.values():
        for i, res in zip(idx, _run_batch([cases[i] for i in idx]), strict=True):
            out[i] = res
    return [r for r in out if r is not None]


def pressure_figure(span_type: str, lp_over_ls: Sequence[float],
                    crossing_frequency_ratios: Sequence[float]) -> np.ndarray:  # fmt: skip
    """[NMI92 Figs. 5.1/5.2]: largest deflection at the first midspan over ``y*`` for a
    uniform load ``W / L_s`` of length ``L_p`` crossing at ``V_c`` (the study's beam:
    ``y* = 1 cm``, ``f* = 5 Hz``), every ``(L_p/L_s, V_c)`` case in one RK4 batch with its own
    step (guideway's moving-load step, so the maxima are taken at the same instants).
    Returns the values in the order ``[(lp, vc) for lp in lp_over_ls for vc in ...]``."""
    from guideway.models.beams import Span
    from guideway.solvers.moving_load import default_time_step as load_step

    span = Span.from_scales(span_length_m=NMI92_FLEX_SPAN_M, y_star_m=0.01, f_star_hz=5.0,
                            vehicle_weight_n=1.0)  # fmt: skip
    n_spans, n_modes = (1, 8) if span_type == "single" else (2, 12)
    guideway = Guideway(beam=ContinuousBeam(span=span, n_spans=n_spans, n_modes=n_modes),
                        n_beams=1)  # fmt: skip
    modes = guideway.beam.modes()
    cases = [(lp, vc) for lp in lp_over_ls for vc in crossing_frequency_ratios]
    lengths = np.array([lp * NMI92_FLEX_SPAN_M for lp, _ in cases])
    speeds = np.array([vc * 5.0 * NMI92_FLEX_SPAN_M for _, vc in cases])
    durations = (guideway.length_m + lengths) / speeds
    dts = np.array([load_step(guideway, v, d) for v, d in zip(speeds, durations, strict=True)])
    n_steps = np.ceil(durations / dts).astype(int)
    mass = modes.mass_per_length_kg_m * modes.length_m
    two_zw, w2 = 2 * modes.damping_ratio * modes.omega, modes.omega**2
    mid_shape = modes.shape(np.array([0.5 * NMI92_FLEX_SPAN_M]))[:, 0]
    forces = lengths / NMI92_FLEX_SPAN_M  # W L_p / L_s with W = 1

    def load(t: np.ndarray) -> np.ndarray:  # generalised forces (T, B, modes) / modal mass
        x = -0.5 * lengths + speeds * t  # load centre
        if span_type == "single":
            k = np.arange(1, n_modes + 1) * np.pi / modes.length_m
            half = 0.5 * lengths
            a = np.clip(x - half, 0.0, modes.length_m)[..., None]
            b = np.clip(x + half, 0.0, modes.length_m)[..., None]
            avg = math.sqrt(2.0) * (np.cos(k * a) - np.cos(k * b)) / (k * lengths[:, None])
        else:
            avg = np.zeros((*x.shape, n_modes))
            for length in np.unique(lengths):
                cols = np.flatnonzero(lengths == length)
                avg[:, cols] = np.moveaxis(modes.pad_average(x[:, cols], float(length)), 0, -1)
        return np.asarray(forces[:, None] * avg / mass)

    eta = np.zeros((len(cases), 2, n_modes))
    peak = np.zeros(len(cases))
    dt = dts[:, None]

    def rhs(s: np.ndarray, f: np.ndarray) -> np.ndarray:
        return np.stack([s[:, 1], f - two_zw * s[:, 1] - w2 * s[:, 0]], axis=1)

    for c0 in range(0, int(n_steps.max()) + 1, CHUNK):
        c1 = min(c0 + CHUNK, int(n_steps.max()) + 1)
        f_all = load(dts[None, :] * (np.arange(2 * c0, 2 * c1 + 1) / 2)[:, None])
        for i in range(c0, c1):
            j = 2 * (i - c0)
            live = i <= n_steps
            peak = np.where(live, np.maximum(peak, eta[:, 0] @ mid_shape), peak)
            k1 = rhs(eta, f_all[j])
            k2 = rhs(eta + 0.5 * dt[..., None] * k1, f_all[j + 1])
            k3 = rhs(eta + 0.5 * dt[..., None] * k2, f_all[j + 1])
            k4 = rhs(eta + dt[..., None] * k3, f_all[j + 2])
            eta = eta + (dt[..., None] / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return peak / span.y_star_m(1.0)


def span_design(
    model: str, f_u_hz: float, span_type: str, limits_g: Sequence[float] = (0.04, 0.06, 0.08)
) -> list[tuple[float, float]]:
    """[NMI92 Table 5.3] by the reference runs: the study's search (runs at 0.25, 1, 2.5 cm,
    then rounds of one run per open limit at the log-log interpolated crossing until a run
    within ``SPAN_DESIGN_TOLERANCE`` of the limit brackets it), each round one RK4 batch.
    ``(y* [cm], RMS gap / y*)`` per limit, NaN beyond 2.5 cm."""
    from guideway.studies.flexible import (
        SPAN_DESIGN_GRID_M,
        SPAN_DESIGN_TOLERANCE,
        _bracket,
        _crossing,
    )

    evals: dict[float, tuple[float, float]] = {}

    def run(ys: Sequence[float]) -> None:
        got = run_trains([TrainCase(model, f_u_hz, span_type, 3, y, None) for y in ys])
        for y, r in zip(ys, got, strict=True):
            worst = max(r["acc_rms_g_center"], r["acc_rms_g_front"], r["acc_rms_g_rear"])
            evals[y] = (worst, r["gap_rms_m"])

    run(sorted(SPAN_DESIGN_GRID_M))
    done: dict[float, tuple[float, float]] = {}
    for _ in range(10):
        todo = []
        for limit in (lim for lim in limits_g if lim not in done):
            bracket = _bracket(evals, limit)
            if bracket is None:
                done[limit] = (math.nan, math.nan)
            elif (
                min(abs(evals[y][0] / limit - 1) for y in bracket if y > 0) <= SPAN_DESIGN_TOLERANCE
            ):
                done[limit] = _crossing(evals, *bracket, limit)
            else:
                todo.append(_crossing(evals, *bracket, limit)[0])
        if not todo:
            break
        run(sorted(set(todo) - set(evals)))
    return [(done[lim][0] * 100, done[lim][1] / done[lim][0]) for lim in limits_g]
