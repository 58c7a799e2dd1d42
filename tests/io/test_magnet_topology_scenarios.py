"""Scenario files with ``[suspension] model = "EMS"`` / ``"EDS"`` (the registered magnet
topologies) through ``guideway run``, ``guideway sweep`` and ``guideway tolerance``.

What each command writes is compared with the solvers run directly on the car built by
hand from one magnet's linearisation (``guideway.models.magnets``), or, for the EMS tuned
to a Model IV target, with the same scenario written as that Model IV.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import guideway as gw
from guideway.cli import main
from guideway.models.magnets import GRAVITY_M_S2, EdsLevitation, EdsSuspension
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponseSolver

M_S = 40380.0
SPEED = 125.0
PITCH = 0.0576 * M_S * 625
STEP = gw.StepProfile(span_length_m=25.0, step_height_m=0.01)

COMMON = f"""
[vehicle]
sprung_mass_kg = {M_S}
suspension_positions_m = [10.0, -10.0]
pitch_inertia_kg_m2 = {PITCH}

[operation]
speed_m_per_s = {SPEED}

[[profile]]
type = "step"
span_length_m = 25.0
step_height_m = 0.01

[outputs]
formats = ["csv"]
"""
IV_TARGET = """
f_s_hz = 1.0
zeta_s = 0.25
zeta_a = 0.25
f_u_hz = 3.5
zeta_u = 0.25
mass_ratio = 0.25
"""
EMS = (
    f"""
[suspension]
model = "EMS"
{IV_TARGET}
force_constant_n_m2_per_a2 = 0.0422   # the two magnets together
resistance_ohm = 1.0
nominal_gap_m = 0.01
voltage_limit_v = 400.0
"""
    + COMMON
)
MODEL_IV = (
    f"""
[suspension]
model = "IV"
{IV_TARGET}
"""
    + COMMON
)
EDS = (
    """
[suspension]
model = "EDS"
f_s_hz = 1.0
zeta_s = 0.25
mass_ratio = 0.25
lift_constant_n_m = 12000.0   # the two magnets together
characteristic_speed_m_per_s = 10.0
field_wavelength_m = 0.2
added_damping_ratio = 0.3
"""
    + COMMON
)
ROUGHNESS = """
[roughness]
coefficient_m = 6.1e-8
"""
FLEXIBLE = """
[guideway]
span_length_m = 25.0
y_star_m = 0.005
f_star_hz = 9.4
n_beams = 2
n_modes = 2
"""


def _invoke(tmp_path, name: str, text: str, *args: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return CliRunner().invoke(main, [args[0], str(path), *args[1:]]), path


def _run(tmp_path, name: str, text: str) -> dict[str, pd.DataFrame]:
    out = tmp_path / name
    result, _ = _invoke(tmp_path, name, text, "run", "--out", str(out))
    assert result.exit_code == 0, result.output
    return {p.stem: pd.read_csv(p) for p in out.glob("rms_*.csv")}


def _acceleration(rows: pd.DataFrame) -> np.ndarray:
    acc = rows[rows["quantity"] == "acceleration"]
    return acc.set_index("location").loc[["center", "s1", "s2"], "value"].to_numpy()


def _eds_by_hand(lift_constant_n_m: float = 12000.0, speed: float = SPEED) -> gw.Car:
    """Each mount: one of the two EDS magnets (half the body, half of C) linearised."""
    m_s = M_S / 2
    m_u = 0.25 / 0.75 * m_s
    k_s = (2 * math.pi) ** 2 * m_s
    weight = (m_s + m_u) * GRAVITY_M_S2
    lev = EdsLevitation(
        lift_constant_n_m=lift_constant_n_m / 2, characteristic_speed_m_per_s=10.0,
        field_wavelength_m=0.2,
    )  # fmt: skip
    k_u = weight / lev.nominal_gap_m(weight, speed)
    one = EdsSuspension(
        levitation=lev, sprung_mass_kg=m_s, magnet_mass_kg=m_u, secondary_stiffness_n_per_m=k_s,
        secondary_damping_n_s_per_m=0.5 * math.sqrt(k_s * m_s),
        added_damping_n_s_per_m=0.6 * math.sqrt(k_u * m_u),
    ).linearise(speed).suspension  # fmt: skip
    mounts = tuple(gw.SuspensionMount(position_m=x, suspension=one) for x in (10.0, -10.0))
    return gw.Car(sprung_mass=M_S, mounts=mounts, pitch_inertia=PITCH)


def test_an_eds_scenario_runs_the_linearised_magnets_in_every_solver(tmp_path):
    car = _eds_by_hand()
    files = _run(tmp_path, "eds", EDS + ROUGHNESS)
    rough = gw.RandomRoughness(roughness_coefficient=6.1e-8)
    random = RandomResponseSolver().solve(car, speed_m_per_s=SPEED, roughness=rough).rms
    periodic = PeriodicSteadyStateSolver().solve(car, profile=STEP, speed_m_per_s=SPEED).rms
    for kind, expected in (("rms_random", random), ("rms_periodic", periodic)):
        got = _acceleration(files[kind])
        np.testing.assert_allclose(got, expected.acceleration.values.ravel(), rtol=1e-12)
    files = _run(tmp_path, "eds_flex", EDS + FLEXIBLE)
    span = gw.Span.from_scales(
        span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4, vehicle_weight_n=9.81 * car.total_mass
    )
    guideway = gw.Guideway(beam=gw.ContinuousBeam(span=span, n_modes=2), n_beams=2)
    coupled = CoupledSolver(store_history=False).solve(
        car, guideway, speed_m_per_s=SPEED, irregularity=STEP
    )
    got = _acceleration(files["rms_coupled"])
    np.testing.assert_allclose(got, coupled.rms.acceleration.values.ravel(), rtol=1e-9)


def test_an_ems_scenario_equals_its_model_iv_target_in_run_and_tolerance(tmp_path):
    for extra, kinds in ((ROUGHNESS, ("rms_random", "rms_periodic")), (FLEXIBLE, ("rms_coupled",))):
        ems = _run(tmp_path, "ems" + str(len(kinds)), EMS + extra)
        iv = _run(tmp_path, "iv" + str(len(kinds)), MODEL_IV + extra)
        for kind in kinds:
            np.testing.assert_allclose(
                _acceleration(ems[kind]), _acceleration(iv[kind]), rtol=1e-10
            )
    tables = []
    for name, text in (("ems_tol", EMS), ("iv_tol", MODEL_IV)):
        result, _ = _invoke(tmp_path, name, text, "tolerance", "--out", str(tmp_path / name))
        assert result.exit_code == 0, result.output
        tables.append(pd.read_csv(tmp_path / name / "tolerance.csv"))
    assert tables[0]["amplitude"].iloc[0] > 0
    np.testing.assert_allclose(tables[0]["amplitude"], tables[1]["amplitude"], rtol=1e-9)


SWEEP = """
[sweep]
mode = "cross"
[[sweep.axis]]
path = "suspension.lift_constant_n_m"
values = [9000.0, 15000.0]
[[sweep.axis]]
path = "operation.speed_m_per_s"
values = [60.0, 125.0]
"""


def test_a_sweep_over_a_magnet_parameter_solves_each_linearisation(tmp_path):
    text = EDS.replace(COMMON, COMMON.split("[[profile]]")[0]) + ROUGHNESS + SWEEP
    store, export = tmp_path / "s.sqlite", tmp_path / "export"
    result, _ = _invoke(
        tmp_path, "sweep", text, "sweep", "--store", str(store), "--export", str(export), "-q",
        "--serial",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    table = pd.read_csv(export / "results.csv")
    assert list(table["status"]) == ["done"] * 4
    rough = gw.RandomRoughness(roughness_coefficient=6.1e-8)
    for _, row in table.iterrows():
        c, v = row["suspension.lift_constant_n_m"], row["operation.speed_m_per_s"]
        rms = RandomResponseSolver().solve(_eds_by_hand(c, v), speed_m_per_s=v, roughness=rough)
        got = row["random.acc_rms_g.max"] * 9.81  # in g (outputs.standard_gravity)
        assert got == pytest.approx(float(rms.rms.acceleration.max()), rel=1e-9)
    assert table["random.acc_rms_g.max"].nunique() == 4  # each case its own linearisation


def test_an_ems_sweep_case_the_amplifier_cannot_hold_fails_with_its_message(tmp_path):
    text = (
        EMS.replace(COMMON, COMMON.split("[[profile]]")[0])
        + ROUGHNESS
        + '[sweep]\n[[sweep.axis]]\npath = "suspension.voltage_limit_v"\nvalues = [400.0, 20.0]\n'
    )
    store, export = tmp_path / "s.sqlite", tmp_path / "export"
    result, _ = _invoke(
        tmp_path, "sweep", text, "sweep", "--store", str(store), "--export", str(export), "-q",
        "--serial",
    )  # fmt: skip
    assert result.exit_code == 3, result.output  # some cases failed (each with its message)
    table = pd.read_csv(export / "results.csv").set_index("suspension.voltage_limit_v")
    assert table.loc[400.0, "status"] == "done"
    assert table.loc[20.0, "status"] == "failed"
    assert "voltage_limit_v = 20.0" in table.loc[20.0, "error"]
    assert "cannot hold the weight" in table.loc[20.0, "error"]


@pytest.mark.parametrize(
    ("text", "key", "message"),
    [
        (EMS.replace("voltage_limit_v = 400.0", "voltage_limit_v = 20.0"),
         "suspension.voltage_limit_v", "cannot hold the weight"),
        (EMS.replace("nominal_gap_m = 0.01", "nominal_gap_m = 0.0"),
         "suspension.nominal_gap_m", "must be in"),
        (EMS.replace("voltage_limit_v = 400.0", "voltage_limit_v = 400.0\ncurrent_bandwidth_hz = 2.0"),
         "suspension.current_bandwidth_hz", "eigenvalues"),
        (EDS.replace("speed_m_per_s = 125.0", "speed_m_per_s = 2.0"),
         "operation.speed_m_per_s", "negatively damped"),
        (EDS.replace("mass_ratio = 0.25", "mass_ratio = 0.25\ndesign_speed_m_per_s = 100.0"),
         "suspension.design_speed_m_per_s", "must equal operation.speed_m_per_s"),
        (EDS.replace("mass_ratio = 0.25", "mass_ratio = 0.25\nf_u_hz = 3.5"),
         "suspension.f_u_hz", "must be unset for Model EDS"),
        (EDS.replace("lift_constant_n_m", "lift_constant_nm"),
         "suspension.lift_constant_nm", "did you mean 'suspension.lift_constant_n_m'"),
    ],
)  # fmt: skip
def test_bad_magnet_input_in_a_scenario_names_the_key(tmp_path, text, key, message):
    result, _ = _invoke(tmp_path, "bad", text + ROUGHNESS, "run", "--out", str(tmp_path / "o"))
    assert result.exit_code != 0
    assert f"{key} = " in result.output, result.output
    assert message in result.output, result.output


EMS_GAINS = """
[suspension]
model = "EMS"
f_s_hz = 1.0
zeta_s = 0.25
mass_ratio = 0.25
force_constant_n_m2_per_a2 = 0.0422
resistance_ohm = 1.0
nominal_gap_m = 0.012
voltage_limit_v = 400.0
gap_gain_a_per_m = 4500.0
gap_rate_gain_a_s_per_m = 60.0
velocity_gain_a_s_per_m = 60.0
""" + COMMON.split("[[profile]]")[0]


def test_an_ems_scenario_given_by_its_gains_runs_each_magnets_linearisation(tmp_path):
    from guideway.models.magnets import EmsGapController, EmsMagnet, EmsSuspension

    m_s = M_S / 2
    k_s = (2 * math.pi) ** 2 * m_s
    one = EmsSuspension(
        magnet=EmsMagnet(force_constant_n_m2_per_a2=0.0211, resistance_ohm=1.0),
        controller=EmsGapController(
            gap_gain_a_per_m=4500.0, gap_rate_gain_a_s_per_m=60.0, velocity_gain_a_s_per_m=60.0,
            voltage_limit_v=400.0,
        ),
        nominal_gap_m=0.012, sprung_mass_kg=m_s, magnet_mass_kg=m_s / 3,
        secondary_stiffness_n_per_m=k_s, secondary_damping_n_s_per_m=0.5 * math.sqrt(k_s * m_s),
    ).equivalent_suspension()  # fmt: skip
    mounts = tuple(gw.SuspensionMount(position_m=x, suspension=one) for x in (10.0, -10.0))
    car = gw.Car(sprung_mass=M_S, mounts=mounts, pitch_inertia=PITCH)
    files = _run(tmp_path, "gains", EMS_GAINS + ROUGHNESS)
    rough = gw.RandomRoughness(roughness_coefficient=6.1e-8)
    random = RandomResponseSolver().solve(car, speed_m_per_s=SPEED, roughness=rough).rms
    got = _acceleration(files["rms_random"])
    np.testing.assert_allclose(got, random.acceleration.values.ravel(), rtol=1e-12)
    bad = EMS_GAINS.replace("gap_gain_a_per_m = 4500.0", "gap_gain_a_per_m = 1500.0")
    result, _ = _invoke(tmp_path, "bad", bad + ROUGHNESS, "run", "--out", str(tmp_path / "o"))
    assert result.exit_code != 0
    assert "suspension.gap_gain_a_per_m = 1500.0" in result.output
    assert "closed-loop eigenvalues" in result.output
