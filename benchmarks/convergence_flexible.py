"""Convergence of the flexible-guideway solvers at default and tightened settings.

Case (25 m simply supported span, EI = 4.865e10 N m^2, 18,358 kg/m, no beam damping,
25 m/s, 0 <= t <= 1 s):

* moving force: the weight of the car (56,408 N) as a point force, ``MovingLoadSolver``,
  against the closed-form modal series of [Fryba] with 400 modes;
* sprung mass: a 5,750 kg point mass on k = 1.595e6 N/m, dashpot 0 or 4e5 N s/m,
  ``CoupledSolver``, against a run of the same modes at a 5 us step (and, for the modes
  column, a 5 us run with 32 modes);
* ramp profile: the sprung mass with the dashpot over 0 up to L/3, rising linearly to 1 cm
  at L/2, then flat; the observed order from successive halvings of the step.

Errors are the largest difference over the history, relative to the peak of the reference
(body acceleration, midspan deflection). Prints a Markdown table for docs/validation.md.

Run: ``python benchmarks/convergence_flexible.py``  (a few minutes)
"""

from __future__ import annotations

import math

import numpy as np

from guideway.models.beams import ContinuousBeam, Guideway, Span
from guideway.models.measured import MeasuredProfile
from guideway.models.suspension import Suspension, SuspensionModel
from guideway.models.vehicle import Car, SuspensionMount
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.moving_load import MovingLoad, MovingLoadSolver

L, EI, RHO, V, T = 25.0, 4.865e10, 18_358.0, 25.0, 1.0
MASS, K = 5_750.0, 1.595e6
G = 9.81
REF_STEP = 5e-6


def guideway(n_modes: int = 8) -> Guideway:
    span = Span(span_length_m=L, bending_stiffness_n_m2=EI, mass_per_length_kg_m=RHO,
                damping_ratio=0.0)  # fmt: skip
    return Guideway(beam=ContinuousBeam(span=span, n_modes=n_modes), n_beams=1)


def sprung_mass(dashpot: float) -> Car:
    s = Suspension(model=SuspensionModel.I, secondary_stiffness=K, secondary_damping=dashpot)
    return Car(sprung_mass=MASS, mounts=(SuspensionMount(position_m=0.0, suspension=s),))


def ramp() -> MeasuredProfile:
    return MeasuredProfile(np.array([-50.0, L / 3, L / 2, 100.0]),
                           np.array([0.0, 0.0, 0.01, 0.01]))  # fmt: skip


def coupled(dashpot: float, step: float | None, n_modes: int = 8, profile=None):
    res = CoupledSolver(time_step_s=step, standard_gravity=G).solve(
        sprung_mass(dashpot), guideway(n_modes), speed_m_per_s=V, duration_s=T,
        irregularity=profile,
    )  # fmt: skip
    h = res.history
    return (h.time.values, h.acceleration.values[:, 0], h.deflection.values[:, 0],
            res.time_step_s)  # fmt: skip


def errors(run, ref) -> tuple[float, float]:
    t, a, d, _ = run
    tr, ar, dr, _ = ref
    ea = float(np.max(np.abs(a - np.interp(t, tr, ar))) / np.max(np.abs(ar)))
    ed = float(np.max(np.abs(d - np.interp(t, tr, dr))) / np.max(np.abs(dr)))
    return ea, ed


def fryba_midspan(t: np.ndarray, force: float, n_modes: int = 400) -> np.ndarray:
    """Undamped closed form: mode m, forcing frequency W = m pi v/L, from rest."""
    out = np.zeros_like(t)
    for m in range(1, n_modes + 1):
        w = (m * math.pi / L) ** 2 * math.sqrt(EI / RHO)
        big_w = m * math.pi * V / L
        f0 = math.sqrt(2.0) * force / (RHO * L)
        eta = f0 / (w**2 - big_w**2) * (np.sin(big_w * t) - (big_w / w) * np.sin(w * t))
        out += eta * math.sqrt(2.0) * math.sin(m * math.pi / 2)
    return out


def moving_force_rows() -> list[str]:
    rows = []
    force = MASS * G
    for n_modes in (8, 16):
        for step in (None, 5e-4, 1e-4):
            res = MovingLoadSolver(time_step_s=step).solve(
                [MovingLoad(force_n=force)], guideway(n_modes), speed_m_per_s=V, duration_s=T,
                points_m=[L / 2],
            )  # fmt: skip
            t = res.history.time.values
            want = fryba_midspan(t, force)
            got = res.history.deflection.values[:, 0]
            err = float(np.max(np.abs(got - want)) / np.max(np.abs(want)))
            label = "default" if step is None else "tightened"
            rows.append(f"| moving force | {label} | {res.time_step_s * 1e3:.3g} | "
                        f"{n_modes} | - | {err:.1e} |")  # fmt: skip
    return rows


def sprung_rows() -> list[str]:
    rows = []
    for dashpot in (0.0, 4e5):
        name = f"sprung mass, dashpot {dashpot:g} N s/m"
        ref32 = coupled(dashpot, REF_STEP, 32)
        for n_modes in (8, 16):
            ref = ref32 if n_modes == 32 else coupled(dashpot, REF_STEP, n_modes)
            for step in (None, 2.5e-4, 5e-5, 2.5e-5):
                run = coupled(dashpot, step, n_modes)
                ea, ed = errors(run, ref)
                label = "default" if step is None else "tightened"
                rows.append(f"| {name} | {label} | {run[3] * 1e3:.3g} | {n_modes} | "
                            f"{ea:.2%} | {ed:.1e} |")  # fmt: skip
            ea, ed = errors(ref, ref32)
            rows.append(f"| {name} | modes only ({n_modes} vs 32) | {REF_STEP * 1e3:.3g} | "
                        f"{n_modes} | {ea:.2%} | {ed:.1e} |")  # fmt: skip
    return rows


def ramp_rows() -> tuple[list[str], float]:
    rows = []
    ref = coupled(4e5, REF_STEP, 8, ramp())
    prev = None
    order = float("nan")
    for step in (None, 4e-4, 2e-4, 1e-4):
        run = coupled(4e5, step, 8, ramp())
        ea, ed = errors(run, ref)
        if prev is not None and step is not None:
            order = math.log(prev[0] / ea) / math.log(prev[1] / run[3])
        note = f"{order:.2f}" if prev is not None and step is not None and step < 4e-4 else "-"
        label = "default" if step is None else "tightened"
        rows.append(f"| ramp profile, dashpot 4e5 N s/m | {label} | {run[3] * 1e3:.3g} | 8 | "
                    f"{ea:.2%} | {ed:.1e} | order {note} |")  # fmt: skip
        if step is not None:
            prev = (ea, run[3])
    return rows, order


def main() -> None:
    print("| case | settings | step [ms] | modes | body acceleration error | "
          "midspan deflection error |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for row in moving_force_rows():
        print(row, flush=True)
    for row in sprung_rows():
        print(row, flush=True)
    rows, order = ramp_rows()
    for row in rows:
        print(row, flush=True)
    print(f"\nobserved order on the ramp profile (last halving): {order:.2f}")


if __name__ == "__main__":
    main()
