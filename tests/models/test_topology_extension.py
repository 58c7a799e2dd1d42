"""A suspension model defined entirely in this file, registered, and run through every solver
and a scenario file (issue 12 item 1: topologies are units; nothing in the package changes).

The model: Model IV with an *inerter* ``b`` [kg] in parallel with the secondary spring
(body to magnet module). Its kinetic energy adds ``b (z_b' - z_u')^2 / 2``, so the mass
matrix is no longer diagonal. Design parameter ``inertance_ratio = b / m_s``.

Checks: with ``b = 0`` it is Model IV to rounding in the random, periodic, time-domain and
coupled solvers and through ``guideway run``; with ``b > 0`` the random RMS equals an
independent frequency-domain integral of a hand-written two-mass model, the periodic
steady state equals the settled time-domain run, and the scenario run writes the solver's
values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from scipy.integrate import quad

import guideway as gw
from guideway.cli import main
from guideway.models.equations import assemble
from guideway.models.topologies import (
    INERTIAL,
    MountNodes,
    Parameter,
    Stamp,
    Topology,
    lookup,
    register,
    registered,
    unregister,
)
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponseSolver
from guideway.solvers.time_domain import TimeDomainSolver

INERTANCE_RATIO = Parameter(
    "inertance_ratio", "-", "inerter b / body mass m_s", "nonnegative", typical=(0.0, 0.5)
)
INERTANCE = Parameter("inertance_kg", "kg", "inerter b, body to module", "nonnegative")


class InerterModelIV(Topology):
    """Model IV plus an inerter from the body to the magnet module."""

    name = "IV+inerter"
    dofs = ("module",)

    def __init__(self) -> None:
        iv = lookup("IV")  # Model IV's parameters, reused as they are
        self.design_parameters = (*iv.design_parameters, INERTANCE_RATIO)
        self.element_parameters = (*iv.element_parameters, INERTANCE)

    def to_physical(self, design: Mapping[str, float | None], sprung_mass: float) -> dict:
        m_s = sprung_mass
        ratio = float(design["mass_ratio"] or 0.0)
        m_u = ratio / (1 - ratio) * m_s
        k_s = (2 * math.pi * float(design["f_s_hz"] or 0.0)) ** 2 * m_s
        k_u = (2 * math.pi * float(design["f_u_hz"] or 0.0)) ** 2 * (m_u + m_s)
        root = math.sqrt(k_u * m_u)
        return {
            "secondary_stiffness": k_s,
            "secondary_damping": 2 * float(design["zeta_s"] or 0.0) * math.sqrt(k_s * m_s),
            "absolute_damping": 2 * float(design["zeta_a"] or 0.0) * root,
            "magnet_mass": m_u,
            "magnetic_stiffness": k_u,
            "magnetic_damping": 2 * float(design["zeta_u"] or 0.0) * root,
            "inertance_kg": float(design["inertance_ratio"] or 0.0) * m_s,
        }

    def to_design(self, elements: Mapping[str, float], sprung_mass: float) -> dict:
        m_s, k_s = sprung_mass, elements["secondary_stiffness"]
        m_u, k_u = elements["magnet_mass"], elements["magnetic_stiffness"]
        root = 2 * math.sqrt(k_u * m_u)
        return {
            "f_s_hz": math.sqrt(k_s / m_s) / (2 * math.pi),
            "zeta_s": elements["secondary_damping"] / (2 * math.sqrt(k_s * m_s)),
            "zeta_a": elements["absolute_damping"] / root,
            "f_u_hz": math.sqrt(k_u / (m_u + m_s)) / (2 * math.pi),
            "zeta_u": elements["magnetic_damping"] / root,
            "mass_ratio": m_u / (m_u + m_s),
            "inertance_ratio": elements["inertance_kg"] / m_s,
        }

    def stamp(self, s: Stamp, nodes: MountNodes, e: Mapping[str, np.ndarray]) -> None:
        body, module, ground = nodes.body, nodes.dofs["module"], nodes.guideway
        s.spring(body, module, e["secondary_stiffness"])
        s.damper(body, module, e["secondary_damping"])
        s.inerter(body, module, e["inertance_kg"])
        s.point_mass(module, e["magnet_mass"])
        s.spring(module, ground, e["magnetic_stiffness"])
        s.damper(module, ground, e["magnetic_damping"])
        s.damper(module, INERTIAL, e["absolute_damping"])


IV = dict(f_s_hz=1.0, zeta_s=0.25, zeta_a=0.25, f_u_hz=5.0, zeta_u=0.25, mass_ratio=0.25)
M_S = 40380.0
SPEED = 125.0
STEP = gw.StepProfile(span_length_m=25.0, step_height_m=0.01)


@pytest.fixture(scope="module", autouse=True)
def inerter_model():
    topology = register(InerterModelIV())
    yield topology
    unregister(topology.name)


def _design(ratio: float) -> gw.SuspensionDesign:
    return gw.SuspensionDesign(model="IV+inerter", **IV, extra={"inertance_ratio": ratio})


def _two_suspension_car(design: gw.SuspensionDesign) -> gw.Car:
    return gw.Car.with_equal_shares(
        design=design, sprung_mass=M_S, positions_m=[10.0, -10.0], pitch_inertia=0.0576 * M_S * 625
    )


def _rms(result):
    return result.rms  # the common solver contract: a property on every result


def _close(a, b, rtol=1e-12):
    for name in ("acceleration", "gap", "stroke"):
        np.testing.assert_allclose(a[name].values, b[name].values, rtol=rtol, atol=1e-300)


def test_the_registered_model_is_a_unit_of_its_own():
    assert "IV+inerter" in registered()
    design = _design(0.2)
    assert design.parameters()["inertance_ratio"] == 0.2
    phys = design.to_physical(M_S)
    assert phys.extra["inertance_kg"] == pytest.approx(0.2 * M_S, rel=1e-15)
    back = phys.to_design(M_S)
    for name, value in design.parameters().items():
        assert back.parameters()[name] == pytest.approx(value, rel=1e-12, abs=1e-15)
    assert phys.share(2).extra["inertance_kg"] == pytest.approx(0.1 * M_S, rel=1e-15)
    model = assemble(_two_suspension_car(design))
    assert model.dof_labels == ("car0.heave", "car0.pitch", "car0.module.s1", "car0.module.s2")
    assert model.mass[0, 2, 0] == pytest.approx(-0.1 * M_S, rel=1e-15)  # the inerter couples
    with pytest.raises(gw.GuidewayValueError, match="inertance_ratio"):
        _design(-1.0)
    with pytest.raises(gw.GuidewayValueError, match=r"inertance_ratio.*not a parameter"):
        gw.SuspensionDesign(model="IV", **IV, extra={"inertance_ratio": 0.1})


def test_with_no_inertance_every_solver_gives_model_iv():
    ours = _two_suspension_car(_design(0.0))
    iv = _two_suspension_car(gw.SuspensionDesign(model="IV", **IV))
    random = RandomResponseSolver()
    kw = dict(speed_m_per_s=SPEED, roughness=gw.NMI92_ROUGHNESS)
    _close(_rms(random.solve(ours, **kw)), _rms(random.solve(iv, **kw)))
    periodic = PeriodicSteadyStateSolver()
    kw = dict(profile=STEP, speed_m_per_s=SPEED)
    _close(_rms(periodic.solve(ours, **kw)), _rms(periodic.solve(iv, **kw)))
    td = TimeDomainSolver()
    kw = dict(profile=STEP, speed_m_per_s=SPEED, duration_s=1.0)
    _close(_rms(td.solve(ours, **kw)), _rms(td.solve(iv, **kw)))
    guideway = _small_guideway()
    coupled = CoupledSolver(store_history=False)
    a = coupled.solve(ours, guideway, speed_m_per_s=SPEED)
    b = coupled.solve(iv, guideway, speed_m_per_s=SPEED)
    _close(_rms(a), _rms(b))
    np.testing.assert_allclose(a.max_deflection_m, b.max_deflection_m, rtol=1e-12)


def _small_guideway() -> gw.Guideway:
    span = gw.Span.from_scales(
        span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4, vehicle_weight_n=9.81 * M_S / 0.75
    )
    return gw.Guideway(beam=gw.ContinuousBeam(span=span, n_modes=3), n_beams=3)


def test_random_rms_with_an_inerter_equals_an_independent_integral():
    """A heave car: ``[m_s+b, -b; -b, m_u+b] q'' + C q' + K q = [0, K_u] u + [0, B_u] u'``."""
    design = _design(0.3)
    car = gw.Car.heave_model(design=design, sprung_mass=M_S)
    e = design.to_physical(M_S)
    b, m_u = e.extra["inertance_kg"], e.magnet_mass
    m = np.array([[M_S + b, -b], [-b, m_u + b]])
    k_s, b_s, b_a = e.secondary_stiffness, e.secondary_damping, e.absolute_damping
    k_u, b_u = e.magnetic_stiffness, e.magnetic_damping
    k = np.array([[k_s, -k_s], [-k_s, k_s + k_u]])
    c = np.array([[b_s, -b_s], [-b_s, b_s + b_u + b_a]])
    rough = gw.NMI92_ROUGHNESS

    def acc_psd(f: float) -> float:
        w = 2 * math.pi * f
        h = np.linalg.solve(k - w * w * m + 1j * w * c, np.array([0.0, k_u + 1j * w * b_u]))
        return float(abs(w * w * h[0]) ** 2 * rough.temporal_psd(np.array([f]), SPEED)[0])

    poles = np.linalg.eigvals(assemble(car).state_matrix()[0])
    points = sorted({abs(p.imag) / (2 * math.pi) for p in poles if 0.1 < abs(p.imag) / 6.283 < 80})
    expected = math.sqrt(quad(acc_psd, 0.1, 80.0, points=points, limit=500, epsrel=1e-10)[0])
    got = _rms(
        RandomResponseSolver(band_hz=(0.1, 80.0)).solve(car, speed_m_per_s=SPEED, roughness=rough)
    )
    assert got.acceleration.sel(point=0).item() == pytest.approx(expected, rel=1e-7)
    iv = gw.Car.heave_model(design=gw.SuspensionDesign(model="IV", **IV), sprung_mass=M_S)
    plain = _rms(
        RandomResponseSolver(band_hz=(0.1, 80.0)).solve(iv, speed_m_per_s=SPEED, roughness=rough)
    )
    assert (
        abs(got.acceleration.sel(point=0).item() / plain.acceleration.sel(point=0).item() - 1)
        > 0.01
    )


def test_periodic_steady_state_with_an_inerter_equals_the_settled_time_domain_run():
    car = _two_suspension_car(_design(0.3))
    periodic = _rms(PeriodicSteadyStateSolver().solve(car, profile=STEP, speed_m_per_s=SPEED))
    period_s = 2 * 25.0 / SPEED
    settle = 20 * period_s  # the slowest mode (about 1 Hz, zeta 0.25) has long decayed
    run = TimeDomainSolver().solve(
        car, profile=STEP, speed_m_per_s=SPEED, duration_s=settle + 4 * period_s
    )
    td = run.rms_over(settle, settle + 4 * period_s)
    for name in ("acceleration", "gap"):
        np.testing.assert_allclose(td[name].values, periodic[name].values, rtol=2e-3)


SCENARIO = f"""
[suspension]
model = "IV+inerter"
f_s_hz = 1.0
zeta_s = 0.25
zeta_a = 0.25
f_u_hz = 5.0
zeta_u = 0.25
mass_ratio = 0.25
inertance_ratio = 0.3

[vehicle]
sprung_mass_kg = {M_S}
suspension_positions_m = [10.0, -10.0]
pitch_inertia_kg_m2 = {0.0576 * M_S * 625}

[operation]
speed_m_per_s = {SPEED}

[[profile]]
type = "step"
span_length_m = 25.0
step_height_m = 0.01

[outputs]
formats = ["csv"]
"""
RIGID = (
    SCENARIO
    + """
[roughness]
coefficient_m = 6.1e-8
"""
)
FLEXIBLE = (
    SCENARIO
    + """
[guideway]
span_length_m = 25.0
y_star_m = 0.005
f_star_hz = 9.4
n_beams = 3
n_modes = 3
"""
)


def _guideway_run(tmp_path, name: str, text: str) -> dict[str, pd.DataFrame]:
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / name
    result = CliRunner().invoke(main, ["run", str(path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    return {p.stem: pd.read_csv(p) for p in out.glob("rms_*.csv")}


def _acceleration(rows: pd.DataFrame) -> np.ndarray:
    acc = rows[rows["quantity"] == "acceleration"]
    return acc.set_index("location").loc[["center", "s1", "s2"], "value"].to_numpy()


def test_a_scenario_file_runs_the_registered_model_through_guideway_run(tmp_path):
    car = _two_suspension_car(_design(0.3))
    files = _guideway_run(tmp_path, "rigid", RIGID)
    rough = gw.RandomRoughness(roughness_coefficient=6.1e-8)
    random = _rms(RandomResponseSolver().solve(car, speed_m_per_s=SPEED, roughness=rough))
    periodic = _rms(PeriodicSteadyStateSolver().solve(car, profile=STEP, speed_m_per_s=SPEED))
    for kind, expected in (("rms_random", random), ("rms_periodic", periodic)):
        got = _acceleration(files[kind])
        np.testing.assert_allclose(got, expected.acceleration.values.ravel(), rtol=1e-12)

    files = _guideway_run(tmp_path, "flexible", FLEXIBLE)
    span = gw.Span.from_scales(
        span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4, vehicle_weight_n=9.81 * car.total_mass
    )
    guideway = gw.Guideway(beam=gw.ContinuousBeam(span=span, n_modes=3), n_beams=3)
    coupled = CoupledSolver(store_history=False).solve(
        car, guideway, speed_m_per_s=SPEED, irregularity=STEP
    )
    got = _acceleration(files["rms_coupled"])
    np.testing.assert_allclose(got, _rms(coupled).acceleration.values.ravel(), rtol=1e-9)
    # the inerter changes the coupled response (it is really in the model that ran)
    iv = _two_suspension_car(gw.SuspensionDesign(model="IV", **IV))
    plain = CoupledSolver(store_history=False).solve(
        iv, guideway, speed_m_per_s=SPEED, irregularity=STEP
    )
    assert not np.allclose(got, _rms(plain).acceleration.values.ravel(), rtol=1e-3)


def test_a_misspelt_key_of_the_registered_model_is_named(tmp_path):
    from guideway.errors import ScenarioError
    from guideway.io.scenario import parse_scenario

    data = {
        "suspension": {"model": "IV+inerter", **IV, "inertance_ration": 0.3},
        "vehicle": {"sprung_mass_kg": M_S},
        "operation": {"speed_m_per_s": SPEED},
        "roughness": {},
    }
    with pytest.raises(ScenarioError, match=r"suspension\.inertance_ration.*inertance_ratio"):
        parse_scenario(data)
    data["suspension"] = {"model": "IV+inerter", **IV, "inertance_ratio": -0.1}
    with pytest.raises(ScenarioError, match=r"suspension\.inertance_ratio"):
        parse_scenario(data)


# ---- a second secondary stage: two internal degrees of freedom per suspension -------------

BOGIE_RATIO = Parameter("bogie_ratio", "-", "bogie mass / body mass", "positive", None, True)
F_P = Parameter("f_p_hz", "Hz", "bogie stage sqrt(K_p/m_b)/2pi", default=None, required=True)
ZETA_P = Parameter("zeta_p", "-", "bogie stage B_p/(2 sqrt(K_p m_b))", "ratio")
M_B = Parameter("bogie_mass", "kg", "m_b, between the two stages", required=True)
K_P = Parameter("bogie_stiffness", "N/m", "K_p, bogie to module", required=True)
B_P = Parameter("bogie_damping", "N s/m", "B_p, bogie to module", "nonnegative")


class TwoStage(Topology):
    """body --(K_s, B_s)-- bogie m_b --(K_p, B_p)-- module m_u --(K_u, B_u)-- guideway."""

    name = "two-stage"
    dofs = ("bogie", "module")  # gap and module acceleration at the module, stroke to bogie

    def __init__(self) -> None:
        iii = {p.name: p for p in (*lookup("III").design_parameters,)}
        phys = {p.name: p for p in lookup("III").element_parameters}
        self.design_parameters = (*iii.values(), BOGIE_RATIO, F_P, ZETA_P)
        self.element_parameters = (*phys.values(), M_B, K_P, B_P)

    def to_physical(self, design, sprung_mass):
        m_s = sprung_mass
        e = lookup("III").to_physical(design, m_s)
        m_b = float(design["bogie_ratio"]) * m_s
        k_p = (2 * math.pi * float(design["f_p_hz"])) ** 2 * m_b
        b_p = 2 * float(design["zeta_p"] or 0.0) * math.sqrt(k_p * m_b)
        del e["absolute_damping"]
        return {**e, "bogie_mass": m_b, "bogie_stiffness": k_p, "bogie_damping": b_p}

    def to_design(self, elements, sprung_mass):
        d = lookup("III").to_design({**elements, "absolute_damping": 0.0}, sprung_mass)
        del d["zeta_a"]
        m_b, k_p = elements["bogie_mass"], elements["bogie_stiffness"]
        return {
            **d,
            "bogie_ratio": m_b / sprung_mass,
            "f_p_hz": math.sqrt(k_p / m_b) / (2 * math.pi),
            "zeta_p": elements["bogie_damping"] / (2 * math.sqrt(k_p * m_b)),
        }

    def sprung_fraction(self, design):
        r, beta = float(design["mass_ratio"]), float(design["bogie_ratio"])
        return 1.0 / (1.0 + beta + r / (1.0 - r))

    def unsprung_mass(self, elements):
        return elements["magnet_mass"] + elements["bogie_mass"]

    def stamp(self, s, nodes, e):
        bogie, module = nodes.dofs["bogie"], nodes.dofs["module"]
        s.spring(nodes.body, bogie, e["secondary_stiffness"])
        s.damper(nodes.body, bogie, e["secondary_damping"])
        s.point_mass(bogie, e["bogie_mass"])
        s.spring(bogie, module, e["bogie_stiffness"])
        s.damper(bogie, module, e["bogie_damping"])
        s.point_mass(module, e["magnet_mass"])
        s.spring(module, nodes.guideway, e["magnetic_stiffness"])
        s.damper(module, nodes.guideway, e["magnetic_damping"])


TWO_STAGE = dict(
    f_s_hz=1.0, zeta_s=0.3, f_u_hz=5.0, zeta_u=0.3, mass_ratio=0.2,
    extra={"bogie_ratio": 0.1, "f_p_hz": 4.0, "zeta_p": 0.2},
)  # fmt: skip


@pytest.fixture
def two_stage():
    topology = register(TwoStage())
    yield topology
    unregister(topology.name)


def test_a_second_secondary_stage_against_its_hand_written_three_mass_model(two_stage):
    design = gw.SuspensionDesign(model="two-stage", **TWO_STAGE)
    car = gw.Car.heave_model(design=design, sprung_mass=M_S)
    model = assemble(car)
    assert model.dof_labels == ("car0.heave", "car0.bogie.s1", "car0.module.s1")
    e = design.to_physical(M_S)
    m_b = e.extra["bogie_mass"]
    assert car.total_mass == pytest.approx(M_S + m_b + e.magnet_mass, rel=1e-15)
    assert design.sprung_mass_from_total(car.total_mass) == pytest.approx(M_S, rel=1e-12)
    k_s, b_s = e.secondary_stiffness, e.secondary_damping
    k_p, b_p = e.extra["bogie_stiffness"], e.extra["bogie_damping"]
    k_u, b_u = e.magnetic_stiffness, e.magnetic_damping
    m = np.diag([M_S, m_b, e.magnet_mass])
    k = np.array([[k_s, -k_s, 0], [-k_s, k_s + k_p, -k_p], [0, -k_p, k_p + k_u]])
    c = np.array([[b_s, -b_s, 0], [-b_s, b_s + b_p, -b_p], [0, -b_p, b_p + b_u]])
    rough = gw.NMI92_ROUGHNESS
    poles = np.linalg.eigvals(model.state_matrix()[0])
    points = sorted({abs(p.imag) / (2 * math.pi) for p in poles if 0.6 < abs(p.imag) < 500})

    def psd(f: float, which: str) -> float:
        w = 2 * math.pi * f
        h = np.linalg.solve(k - w * w * m + 1j * w * c, np.array([0, 0, k_u + 1j * w * b_u]))
        y = {"acc": -w * w * h[0], "gap": h[2] - 1.0, "stroke": h[0] - h[1]}[which]
        return float(abs(y) ** 2 * rough.temporal_psd(np.array([f]), SPEED)[0])

    got = _rms(
        RandomResponseSolver(band_hz=(0.1, 80.0)).solve(car, speed_m_per_s=SPEED, roughness=rough)
    )
    kw = dict(points=points, limit=500, epsrel=1e-10)
    for which, value in (
        ("acc", got.acceleration.sel(point=0).item()),
        ("gap", got.gap.item()),
        ("stroke", got.stroke.item()),
    ):
        expected = math.sqrt(quad(psd, 0.1, 80.0, args=(which,), **kw)[0])
        assert value == pytest.approx(expected, rel=1e-7), which
