"""Benchmark: coupled vehicle-guideway solver vs a straightforward ``solve_ivp`` (RK45).

Case: one six-suspension Model II car ([NMI92 Table 5.2], f_u = 3.5 Hz) crossing 10 single
25 m spans (y* = 0.5 cm, f* = 9.4 Hz, 6 modes each) at 125 m/s. The reference
implementation integrates the same equations (module docstring of
``guideway.solvers.coupled``) in first-order form with ``scipy.integrate.solve_ivp``
(RK45, rtol 1e-8, atol 1e-12), assembling the time-varying matrices at every evaluation.
Printed: both times, the ratio (and the ratio of CPU times, which a shared machine's load
disturbs less), and the relative differences of the peak values (largest
midspan deflection, peak body accelerations, peak gaps); they must agree within 1e-3.
Both are timed after a warm-up run of each on one span (one-time costs such as the lazy
imports of the first labelled result are not the solver's). ``--repeat N`` times each N
times and prints every ratio (the machine may be shared: compare runs made back to back).

Batched case (``--batch N``, default 8; 0 skips it): N crossings of the same car and chain
at speeds from 100 to 135 m/s, run one by one (``solve``) and as one
``CoupledSolver.solve_batch``: cases per second both ways, and the largest difference of
the two (RMS, peaks, largest deflections, relative to each quantity's largest value),
which must stay within 1e-12.

Run: ``python benchmarks/bench_coupled.py [--spans 10] [--repeat 3] [--batch 8]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.equations import assemble
from guideway.models.parameter_sets import (
    nmi92_flex_car,
    nmi92_flex_design,
)
from guideway.solvers.coupled import CoupledCase, CoupledSolver, static_reactions
from guideway.studies.flexible import span_for

V = 125.0
G = 9.81


def reference_peaks(
    car, guideway: Guideway, duration: float, origin0: float
) -> dict[str, np.ndarray]:
    model = assemble(car)
    modes = guideway.beam.modes()
    starts = guideway.beam_starts_m()
    nv, nm, nb = model.n_dof, modes.n_modes, starts.size
    nbm = nb * nm
    mv, cv, kv = model.mass[0], model.damping[0], model.stiffness[0]
    kg, cg = model.input_stiffness[0], model.input_damping[0]
    kgg, cgg = model.input_self_stiffness[0], model.input_self_damping[0]
    x_in, pads = model.input_positions_m, model.pad_lengths_m
    w = static_reactions(model, G)
    mm = modes.mass_per_length_kg_m * modes.length_m
    cb = np.tile(2 * modes.damping_ratio * modes.omega * mm, nb)
    kb = np.tile(modes.omega**2 * mm, nb)
    mv_inv = np.linalg.inv(mv)

    def operators(t: float) -> tuple[np.ndarray, np.ndarray]:
        x = origin0 + V * t + x_in
        p = np.zeros((nbm, x_in.size))
        dp = np.zeros_like(p)
        for j, x0 in enumerate(starts):
            p[j * nm : (j + 1) * nm] = modes.pad_average(x - x0, pads[0])
            dp[j * nm : (j + 1) * nm] = modes.pad_slope(x - x0, pads[0])
        return p, dp

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        q, eta = s[:nv], s[nv : nv + nbm]
        qd, etad = s[nv + nbm : 2 * nv + nbm], s[2 * nv + nbm :]
        p, dp = operators(t)
        u = -p.T @ eta
        ud = -p.T @ etad - V * dp.T @ eta
        qdd = mv_inv @ (kg @ u + cg @ ud - cv @ qd - kv @ q)
        force = w + kgg * u - kg.T @ q + cgg * ud - cg.T @ qd
        etadd = (p @ force - cb * etad - kb * eta) / mm
        return np.concatenate([qd, etad, qdd, etadd])

    t_eval = np.linspace(0.0, duration, 4001)
    sol = solve_ivp(rhs, (0.0, duration), np.zeros(2 * (nv + nbm)), method="RK45",
                    rtol=1e-8, atol=1e-12, t_eval=t_eval)  # fmt: skip
    mid = guideway.midspans_m()
    shape = np.zeros((mid.size, nbm))
    for j, x0 in enumerate(starts):
        shape[:, j * nm : (j + 1) * nm] = modes.shape(mid - x0).T
    eta_t = sol.y[nv : nv + nbm].T
    acc_rows = [i for i, o in enumerate(model.outputs) if o.quantity == "acceleration"]
    gap_rows = [i for i, o in enumerate(model.outputs) if o.quantity == "gap"]
    acc, gap = [], []
    for k, t in enumerate(sol.t):
        s = sol.y[:, k]
        ds = rhs(t, s)
        p, dp = operators(t)
        u = -p.T @ s[nv : nv + nbm]
        ud = -p.T @ s[2 * nv + nbm :] - V * dp.T @ s[nv : nv + nbm]
        q, qd, qdd = s[:nv], s[nv + nbm : 2 * nv + nbm], ds[nv + nbm : 2 * nv + nbm]
        y = model.y_q[0] @ q + model.y_v[0] @ qd + model.y_a[0] @ qdd
        y = y + model.w_u @ u + model.w_v @ ud
        acc.append(y[acc_rows])
        gap.append(y[gap_rows])
    return {
        "max deflection": np.array([float((eta_t @ shape.T).max())]),
        "peak acceleration": np.abs(np.array(acc)).max(axis=0),
        "peak gap": np.abs(np.array(gap)).max(axis=0),
    }


def batched(car, guideway: Guideway, n_cases: int, repeat: int) -> None:
    """Cases per second one by one and batched, and their agreement (module docstring)."""
    solver = CoupledSolver(store_history=False, standard_gravity=G)
    speeds = np.linspace(100.0, 135.0, n_cases)
    cases = [CoupledCase(vehicle=car, guideway=guideway, speed_m_per_s=v) for v in speeds]
    solver.solve_batch(cases[:2])  # warm-up (not timed)
    one_by_one, together = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        singles = [solver.solve(car, guideway, speed_m_per_s=v) for v in speeds]
        one_by_one.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        batch = solver.solve_batch(cases)
        together.append(time.perf_counter() - t0)
    worst = 0.0
    for i, single in enumerate(singles):
        pairs = [(single.max_deflection_m.values, batch.max_deflection_m.values[i])]
        for name in single.rms.data_vars:
            pairs.append((single.rms[name].values, batch.rms[name].values[i]))
            pairs.append((single.peak[name].values, batch.peak[name].values[i]))
        for a, b in pairs:
            worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300)))
    rate_one, rate_batch = n_cases / min(one_by_one), n_cases / min(together)
    print(f"batch of {n_cases} speeds (100-135 m/s), metrics only:")
    print(f"  one by one (solve)   : {rate_one:8.1f} cases/s")
    print(f"  batched (solve_batch): {rate_batch:8.1f} cases/s ({rate_batch / rate_one:.2f}x)")
    print(f"  batch vs one by one  : max difference {worst:.2e} of each quantity's largest value")
    if worst > 1e-12:
        raise SystemExit("batched results differ from the single runs by more than 1e-12")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spans", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--batch", type=int, default=8)
    args = parser.parse_args()
    car = nmi92_flex_car(nmi92_flex_design("II", 3.5))
    span = span_for(0.005, 9.4)
    guideway = Guideway(beam=ContinuousBeam(span=span, n_modes=6), n_beams=args.spans)
    solver = CoupledSolver(store_history=False, standard_gravity=G)
    warm = Guideway(beam=ContinuousBeam(span=span, n_modes=6), n_beams=1)
    solver.solve(car, warm, speed_m_per_s=V)  # warm-up (not timed)

    times_ours, times_ref, cpu_ours, cpu_ref = [], [], [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = solver.solve(car, guideway, speed_m_per_s=V)
        times_ours.append(time.perf_counter() - t0)
        cpu_ours.append(time.process_time() - c0)
    t_ours = min(times_ours)
    duration = res.window_s[1]
    model = assemble(car)
    front = float(np.max(model.input_positions_m + 0.5 * model.pad_lengths_m))
    rear = float(np.min(model.input_positions_m - 0.5 * model.pad_lengths_m))
    origin0 = guideway.start_m - (front - rear + 1e-6) - front
    ours = {
        "max deflection": np.array([float(res.max_deflection_m.max())]),
        "peak acceleration": res.peak.acceleration.values,
        "peak gap": res.peak.gap.values,
    }
    reference_peaks(car, warm, 0.05, origin0)  # warm-up (not timed)
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        ref = reference_peaks(car, guideway, duration, origin0)
        times_ref.append(time.perf_counter() - t0)
        cpu_ref.append(time.process_time() - c0)
    t_ref = min(times_ref)
    print(f"case: six-suspension Model II car, {args.spans} single spans, y* 0.5 cm, 125 m/s")
    print(f"guideway CoupledSolver : {t_ours:8.2f} s (step {res.time_step_s * 1e3:.3f} ms)")
    print(f"solve_ivp RK45 1e-8    : {t_ref:8.2f} s")
    print(f"speed-up               : {t_ref / t_ours:8.1f}x (best of {args.repeat} each)")
    if args.repeat > 1:
        ratios = ", ".join(f"{b / a:.1f}x" for a, b in zip(times_ours, times_ref, strict=True))
        print(f"  run by run           : {ratios}")
    # CPU time of this process: less sensitive than wall time to a shared machine's load
    print(f"speed-up in CPU time   : {min(cpu_ref) / min(cpu_ours):8.1f}x "
          f"({min(cpu_ours):.3f} s vs {min(cpu_ref):.2f} s)")  # fmt: skip
    worst = 0.0
    for key in ours:
        rel = float(np.max(np.abs(ours[key] / ref[key] - 1)))
        worst = max(worst, rel)
        print(f"  {key:18s}: max relative difference {rel:.2e}")
    if worst > 1e-3:
        raise SystemExit("peak values differ by more than 1e-3")
    if args.batch > 0:
        batched(car, guideway, args.batch, args.repeat)


if __name__ == "__main__":
    main()
