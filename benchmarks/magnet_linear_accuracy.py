"""Where the linear model of a magnet suspension stops being accurate (docs/magnets.md).

For the study's Model IV car as an EMS design (10 mm gap, 400 V) and the 3.5 Hz and
1.75 Hz Model II cars as EDS designs (w = 10 m/s), over a 25 m harmonic at 125 m/s (5 Hz):
the RMS difference of the body acceleration, nonlinear vs linearised, at amplitudes 0.5-16
mm, and the amplitude where it first exceeds 10 % (doubling, then geometric bisection to
within 2 %). Prints the tables and writes ``docs/images/magnets_linear_accuracy.png``.

    python benchmarks/magnet_linear_accuracy.py [--out docs/images/magnets_linear_accuracy.png]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from guideway.models.magnets import EdsSuspension, EmsMagnet, EmsSuspension
from guideway.models.parameter_sets import nmi92_flex_design
from guideway.plots.magnets import plot_amplitude_accuracy
from guideway.solvers.magnet_time_domain import MagnetCar
from guideway.studies.magnets import amplitude_of_linear_error, linearisation_difference

M_S = 53_840.0 * 0.75
AMPLITUDES_M = [0.5e-3, 1e-3, 2e-3, 4e-3, 8e-3, 16e-3]


def designs() -> dict[str, MagnetCar]:
    magnet = EmsMagnet(force_constant_n_m2_per_a2=0.0211, resistance_ohm=1.0)
    ems = EmsSuspension.from_design(
        nmi92_flex_design("IV", 3.5),
        sprung_mass_kg=M_S,
        magnet=magnet,
        nominal_gap_m=0.01,
        voltage_limit_v=400.0,
    )
    out = {"EMS Model IV 3.5 Hz (g0 10 mm)": MagnetCar(suspensions=(ems,))}
    for f_u in (3.5, 1.75):
        eds = EdsSuspension.from_design(
            nmi92_flex_design("II", f_u), sprung_mass_kg=M_S, characteristic_speed_m_per_s=10.0
        )
        h0 = eds.nominal_gap_m(125.0) * 1000
        out[f"EDS Model II {f_u:g} Hz (h0 {h0:.1f} mm)"] = MagnetCar(suspensions=(eds,))
    return out  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", type=Path, default=Path("docs/images/magnets_linear_accuracy.png"))
    args = parser.parse_args()
    frames, rows = [], []
    for name, car in designs().items():
        frame = linearisation_difference([car], AMPLITUDES_M, duration_s=2.0)
        frames.append(frame.assign(design=name))
        search = amplitude_of_linear_error([car], rel_tol=0.02, duration_s=2.0)
        rows.append(
            {
                "design": name,
                "below_mm": search.below_m * 1e3,
                "above_mm": search.above_m * 1e3,
                "runs": len(search.evaluations),
            }
        )
    table = pd.concat(frames, ignore_index=True)
    finite = table[table["difference"].map(math.isfinite)]
    with pd.option_context("display.width", 120):
        print(table.pivot(index="amplitude_m", columns="design", values="difference").to_string())
        print(pd.DataFrame(rows).to_string())
    fig, _ = plot_amplitude_accuracy(finite, title="nonlinear vs linear: 25 m harmonic, 125 m/s")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
