"""Benchmark: periodic steady state on span-periodic guideways, four ways, one run.

For each case (the study's two- and six-suspension cars on 1 cm span steps, 1e-3 pier
slopes and 1 cm camber at 125 m/s) this times

* ``PeriodicSteadyStateSolver()`` (``method="auto"``: the exact per-piece solution of
  ``guideway.solvers.periodic_exact`` for these profiles),
* ``PeriodicSteadyStateSolver(method="harmonic")`` (converged harmonic sum),
* ``TimeDomainSolver`` (exact first-order-hold integration, 30 periods, RMS over the last),
* ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8, ``max_step`` = period/400 so that steps are
  not jumped over) on the same equations, RMS over the last of 30 periods,

and prints the times, the speed ratios against the exact solution and the largest relative
RMS difference of each to it (harmonic sum: <= 1e-6 checked; the time integrations: 0.5 %).

Run: ``python benchmarks/bench_periodic.py``
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from guideway.models.equations import assemble
from guideway.models.parameter_sets import NMI92_GEOMETRIES
from guideway.models.suspension import SuspensionDesign, SuspensionModel
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.time_domain import TimeDomainSolver, input_state_space
from guideway.studies.reference import STUDY_PROFILES

V = 125.0
N_PERIODS = 30


def solve_ivp_rms(car, profile) -> np.ndarray:
    model = assemble(car)
    a, b, c_out, d_out, e_out = input_state_space(model)
    x_in = model.input_positions_m
    k0 = model.stiffness[0]
    period = profile.period_m / V

    def u(t: float) -> np.ndarray:
        return profile.elevation(V * t + x_in)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return a @ x + b @ u(t)

    u0 = u(0.0)
    x0 = np.concatenate(
        [np.linalg.solve(k0, model.input_stiffness[0] @ u0), -model.input_damping[0] @ u0]
    )
    t_end = N_PERIODS * period
    sol = solve_ivp(rhs, (0.0, t_end), x0, method="RK45", rtol=1e-8, atol=1e-12,
                    max_step=period / 400, dense_output=True)  # fmt: skip
    t = np.linspace(t_end - period, t_end, 4001)[:-1] + period / 8000
    xs = sol.sol(t).T
    us = profile.elevation(V * t[:, None] + x_in[None, :])
    rates = V * profile.gradient(V * t[:, None] + x_in[None, :])
    y = xs @ c_out.T + us @ d_out.T + rates @ e_out.T
    return np.sqrt(np.mean(y**2, axis=0))


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one case only (a smoke test)")
    args = parser.parse_args()
    designs = {
        "Model II": SuspensionDesign(
            model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25
        ),
        "Model IV": SuspensionDesign(
            model=SuspensionModel.IV, f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25,
            zeta_u=0.25, zeta_a=0.25, mass_ratio=0.25,
        ),
    }  # fmt: skip
    heads = " ".join(f"{h:>10s}" for h in ("exact", "harmonic", "time-dom.", "solve_ivp"))
    ratios = " ".join(f"{h:>8s}" for h in ("harm/ex", "td/ex", "ivp/ex"))
    print(f"{'case':34s} {heads} {ratios} {'rel diff harm, td, ivp':>29s}")
    totals = np.zeros(2)
    warm = NMI92_GEOMETRIES[2].car(designs["Model II"])  # first-call imports, not timed
    PeriodicSteadyStateSolver().solve(warm, profile=STUDY_PROFILES["step"], speed_m_per_s=V)
    for n in (2, 6):
        for dname, design in designs.items():
            car = NMI92_GEOMETRIES[n].car(design)
            model = assemble(car)
            for pname, profile in STUDY_PROFILES.items():
                period = profile.period_m / V
                t0 = time.perf_counter()
                per = PeriodicSteadyStateSolver().solve(car, profile=profile, speed_m_per_s=V)
                t_per = time.perf_counter() - t0
                ref = np.concatenate([per.rms[q].values for q in ("acceleration", "gap")])

                t0 = time.perf_counter()
                har = PeriodicSteadyStateSolver(method="harmonic").solve(
                    car, profile=profile, speed_m_per_s=V
                )
                t_har = time.perf_counter() - t0
                harm = np.concatenate([har.rms[q].values for q in ("acceleration", "gap")])
                totals += (t_per, t_har)

                t0 = time.perf_counter()
                run = TimeDomainSolver(time_step_s=period / 400).solve(
                    car, profile=profile, speed_m_per_s=V, duration_s=N_PERIODS * period
                )
                rms = run.rms_over(start_s=(N_PERIODS - 1) * period)
                t_td = time.perf_counter() - t0
                td = np.concatenate([rms[q].values for q in ("acceleration", "gap")])

                t0 = time.perf_counter()
                ivp_all = solve_ivp_rms(car, profile)
                t_ivp = time.perf_counter() - t0
                idx = [i for i, o in enumerate(model.outputs) if o.quantity == "acceleration"]
                idx += [i for i, o in enumerate(model.outputs) if o.quantity == "gap"]
                ivp = ivp_all[idx]
                err_har = np.max(np.abs(harm / ref - 1))
                err_td = np.max(np.abs(td / ref - 1))
                err_ivp = np.max(np.abs(ivp / ref - 1))
                label = f"{n} susp., {dname}, {pname}"
                times = (f"{t_per * 1e3:8.1f}ms {t_har * 1e3:8.1f}ms {t_td * 1e3:8.1f}ms"
                         f" {t_ivp * 1e3:8.1f}ms")  # fmt: skip
                ratios = f"{t_har / t_per:8.1f} {t_td / t_per:8.1f} {t_ivp / t_per:8.1f}"
                errors = f"{err_har:9.1e} {err_td:9.1e} {err_ivp:9.1e}"
                print(f"{label:34s} {times} {ratios} {errors}")
                if err_har > 1e-6:
                    raise SystemExit(f"{label}: exact and harmonic sum disagree by {err_har:.1e}")
                if max(err_td, err_ivp) > 5e-3:
                    raise SystemExit(f"{label}: solvers disagree by more than 0.5 %")
                if args.quick:
                    return
    print(f"all cases: exact {totals[0] * 1e3:.1f} ms, harmonic sum {totals[1] * 1e3:.1f} ms: "
          f"{totals[1] / totals[0]:.1f}x")  # fmt: skip


if __name__ == "__main__":
    main()
