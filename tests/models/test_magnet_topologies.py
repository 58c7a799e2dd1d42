"""EMS and EDS as registered topologies: their stamp is the magnets' linearisation.

Each check builds the comparison by hand from the existing magnet models of
``guideway.models.magnets`` -- one magnet at a time (``EmsSuspension.from_design(...)
.equivalent_suspension()``, ``EdsSuspension(...).linearise(v).suspension``) placed on the
car's mounts -- and compares the assembled matrices (1e-12) and the random, periodic,
time-domain and coupled results (1e-12; coupled 1e-10) with those of the car whose design
is ``model = "EMS"`` / ``"EDS"``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import guideway as gw
from guideway.models.equations import assemble
from guideway.models.magnets import (
    GRAVITY_M_S2,
    EdsLevitation,
    EdsSuspension,
    EmsGapController,
    EmsMagnet,
    EmsSuspension,
)
from guideway.models.topologies import lookup, registered
from guideway.solvers.coupled import CoupledSolver
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponseSolver
from guideway.solvers.time_domain import TimeDomainSolver

M_S = 40380.0
SPEED = 125.0
POSITIONS = (10.0, -10.0)
PITCH = 0.0576 * M_S * 625
STEP = gw.StepProfile(span_length_m=25.0, step_height_m=0.01)
TARGET = dict(f_s_hz=1.0, zeta_s=0.25, zeta_a=0.25, f_u_hz=3.5, zeta_u=0.25, mass_ratio=0.25)
K_MAGNET = 0.0211  # N m^2/A^2 of one magnet (the car has two)
EMS = dict(
    TARGET, force_constant_n_m2_per_a2=2 * K_MAGNET, resistance_ohm=1.0, nominal_gap_m=0.01,
    voltage_limit_v=400.0,
)  # fmt: skip
EDS = dict(
    f_s_hz=1.0, zeta_s=0.25, mass_ratio=0.25, lift_constant_n_m=12000.0,
    characteristic_speed_m_per_s=10.0, design_speed_m_per_s=SPEED, field_wavelength_m=0.2,
    added_damping_ratio=0.3,
)  # fmt: skip


def _car(model: str, values: dict, **kw) -> gw.Car:
    design = gw.SuspensionDesign.from_parameters(model, values)
    return gw.Car.with_equal_shares(
        design=design, sprung_mass=M_S, positions_m=list(POSITIONS), pitch_inertia=PITCH, **kw
    )


def _by_hand(per_magnet: gw.Suspension) -> gw.Car:
    """The car with one magnet's linearisation on each mount (built without the topology)."""
    mounts = tuple(gw.SuspensionMount(position_m=x, suspension=per_magnet) for x in POSITIONS)
    return gw.Car(sprung_mass=M_S, mounts=mounts, pitch_inertia=PITCH)


def _ems_magnet_by_hand() -> EmsSuspension:
    """One of the two magnets: half the body, the magnet's own k."""
    return EmsSuspension.from_design(
        gw.SuspensionDesign(model="IV", **TARGET), sprung_mass_kg=M_S / 2,
        magnet=EmsMagnet(force_constant_n_m2_per_a2=K_MAGNET, resistance_ohm=1.0),
        nominal_gap_m=0.01, voltage_limit_v=400.0,
    )  # fmt: skip


def _eds_magnet_by_hand(speed: float = SPEED) -> EdsSuspension:
    m_s = M_S / 2
    m_u = 0.25 / 0.75 * m_s
    k_s = (2 * math.pi * 1.0) ** 2 * m_s
    weight = (m_s + m_u) * GRAVITY_M_S2
    lev = EdsLevitation(
        lift_constant_n_m=EDS["lift_constant_n_m"] / 2, characteristic_speed_m_per_s=10.0,
        field_wavelength_m=0.2,
    )  # fmt: skip
    k_u = weight / lev.nominal_gap_m(weight, speed)
    return EdsSuspension(
        levitation=lev, sprung_mass_kg=m_s, magnet_mass_kg=m_u, secondary_stiffness_n_per_m=k_s,
        secondary_damping_n_s_per_m=2 * 0.25 * math.sqrt(k_s * m_s),
        added_damping_n_s_per_m=2 * 0.3 * math.sqrt(k_u * m_u),
    )  # fmt: skip


def _same_matrices(a: gw.Car, b: gw.Car) -> None:
    ma, mb = assemble(a), assemble(b)
    assert ma.dof_labels == mb.dof_labels
    for name in (
        "mass", "damping", "stiffness", "input_stiffness", "input_damping", "absolute_damping",
    ):  # fmt: skip
        x, y = getattr(ma, name), getattr(mb, name)
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12 * np.abs(y).max())


def _close(a, b, rtol=1e-12):
    for name in ("acceleration", "gap", "stroke"):
        np.testing.assert_allclose(a[name].values, b[name].values, rtol=rtol, atol=1e-300)


def test_ems_and_eds_are_registered_with_the_magnet_module_structure():
    assert {"EMS", "EDS"} <= set(registered())
    for name in ("EMS", "EDS"):
        assert lookup(name).structure == lookup("IV").structure
        assert lookup(name).dofs == ("module",)


def test_ems_stamp_is_the_model_iv_of_each_magnets_linearisation():
    one = _ems_magnet_by_hand()
    by_hand = _by_hand(one.equivalent_suspension())
    ours = _car("EMS", EMS)
    _same_matrices(ours, by_hand)
    # each mount is one magnet: its linearised elements and its own gap / resistance
    sus = ours.mounts[0].suspension
    for name, value in one.equivalent_suspension().parameters().items():
        assert sus.element(name) == pytest.approx(value, rel=1e-12)
    assert sus.extra["force_constant_n_m2_per_a2"] == pytest.approx(K_MAGNET, rel=1e-15)
    assert sus.extra["nominal_gap_m"] == 0.01
    assert sus.extra["voltage_limit_v"] == 400.0
    # and the tuned linearisation is the target Model IV (K_u = F_i k_p + F_g etc.)
    _same_matrices(ours, _car("IV", TARGET))


def test_eds_stamp_is_the_model_iii_of_each_magnets_linearisation():
    one = _eds_magnet_by_hand().linearise(SPEED)
    assert str(one.suspension.model) == "III"
    ours = _car("EDS", EDS)
    _same_matrices(ours, _by_hand(one.suspension))
    assert ours.mounts[0].suspension.magnetic_stiffness == pytest.approx(
        one.stiffness_n_per_m, rel=1e-12
    )
    # without lag or added damper the equivalent is Model II (no magnetic damping)
    plain = _car("EDS", {**EDS, "field_wavelength_m": 0.0, "added_damping_ratio": 0.0})
    assert plain.mounts[0].suspension.magnetic_damping == 0.0


def test_eds_linearisation_reproduces_eq_2_1_and_its_high_speed_limit():
    """``f_u = (1/2 pi) sqrt(g / h_0)`` at every speed; ``h_0 -> C / W`` as ``v -> inf``."""
    weight = (M_S + 0.25 / 0.75 * M_S) * GRAVITY_M_S2
    for speed in (20.0, 125.0, 1e4):
        values = {**EDS, "design_speed_m_per_s": speed}
        design = gw.SuspensionDesign.from_parameters("EDS", values)
        phys = design.to_physical(M_S)
        f_u = math.sqrt(phys.magnetic_stiffness / (phys.magnet_mass + M_S)) / (2 * math.pi)
        h0 = 12000.0 * speed**2 / ((speed**2 + 100.0) * weight)
        assert f_u == pytest.approx(math.sqrt(GRAVITY_M_S2 / h0) / (2 * math.pi), rel=1e-12)
    h_inf = 12000.0 / weight
    assert f_u == pytest.approx(math.sqrt(GRAVITY_M_S2 / h_inf) / (2 * math.pi), rel=1e-6)


def test_every_linear_solver_gives_the_hand_built_linearisation():
    for ours, by_hand in (
        (_car("EMS", EMS), _by_hand(_ems_magnet_by_hand().equivalent_suspension())),
        (_car("EDS", EDS), _by_hand(_eds_magnet_by_hand().linearise(SPEED).suspension)),
    ):
        random = RandomResponseSolver()
        kw = dict(speed_m_per_s=SPEED, roughness=gw.NMI92_ROUGHNESS)
        _close(random.solve(ours, **kw).rms, random.solve(by_hand, **kw).rms)
        periodic = PeriodicSteadyStateSolver()
        kw = dict(profile=STEP, speed_m_per_s=SPEED)
        _close(periodic.solve(ours, **kw).rms, periodic.solve(by_hand, **kw).rms)
        td = TimeDomainSolver()
        kw = dict(profile=STEP, speed_m_per_s=SPEED, duration_s=0.5)
        _close(td.solve(ours, **kw).rms, td.solve(by_hand, **kw).rms)
        span = gw.Span.from_scales(
            span_length_m=25.0, y_star_m=0.005, f_star_hz=9.4,
            vehicle_weight_n=9.81 * ours.total_mass,
        )  # fmt: skip
        guideway = gw.Guideway(beam=gw.ContinuousBeam(span=span, n_modes=2), n_beams=2)
        coupled = CoupledSolver(store_history=False)
        a = coupled.solve(ours, guideway, speed_m_per_s=SPEED, irregularity=STEP)
        b = coupled.solve(by_hand, guideway, speed_m_per_s=SPEED, irregularity=STEP)
        _close(a.rms, b.rms, rtol=1e-10)
        np.testing.assert_allclose(a.max_deflection_m, b.max_deflection_m, rtol=1e-10)


def test_a_batch_of_magnet_designs_equals_the_cars_one_by_one():
    template = _car("EMS", EMS)
    gaps = np.array([0.008, 0.01, 0.012])
    batch = gw.CarBatch.from_designs(template, **{**EMS, "nominal_gap_m": gaps})
    for i, g in enumerate(gaps):
        car = batch.car(i)
        expected = _car("EMS", {**EMS, "nominal_gap_m": float(g)})
        assert car.mounts[1].suspension.extra["nominal_gap_m"] == g  # kept, not shared
        _same_matrices(car, expected)
    eds = gw.CarBatch.from_designs(
        _car("EDS", EDS), **{**EDS, "lift_constant_n_m": np.array([9000.0, 15000.0])}
    )
    _same_matrices(eds.car(1), _car("EDS", {**EDS, "lift_constant_n_m": 15000.0}))
    solver = RandomResponseSolver()
    rms = solver.solve(eds, speed_m_per_s=SPEED, roughness=gw.NMI92_ROUGHNESS).rms
    one = solver.solve(eds.car(0), speed_m_per_s=SPEED, roughness=gw.NMI92_ROUGHNESS).rms
    np.testing.assert_allclose(rms.acceleration.isel(design=0), one.acceleration, rtol=1e-12)


def test_a_share_keeps_each_magnets_own_values_and_divides_the_totals():
    phys = gw.SuspensionDesign.from_parameters("EMS", EMS).to_physical(M_S)
    half = phys.share(2)
    assert half.extra["force_constant_n_m2_per_a2"] == pytest.approx(K_MAGNET, rel=1e-15)
    for name in ("resistance_ohm", "nominal_gap_m", "voltage_limit_v", "current_bandwidth_hz"):
        assert half.extra[name] == phys.extra[name]
    assert half.magnetic_stiffness == pytest.approx(phys.magnetic_stiffness / 2, rel=1e-15)
    back = half.to_design(M_S / 2)
    for name, value in gw.SuspensionDesign.from_parameters("EMS", EMS).parameters().items():
        want = value / 2 if name == "force_constant_n_m2_per_a2" else value
        assert back.parameters()[name] == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize(
    ("model", "change", "field", "message"),
    [
        ("EMS", {"nominal_gap_m": 0.0}, "nominal_gap_m", "must be > 0"),
        ("EMS", {"nominal_gap_m": -0.01}, "nominal_gap_m", "must be > 0"),
        ("EMS", {"voltage_limit_v": 20.0}, "voltage_limit_v", "cannot hold the weight"),
        ("EMS", {"current_bandwidth_hz": 2.0}, "current_bandwidth_hz", r"unstable.*eigenvalues"),
        ("EMS", {"force_constant_n_m2_per_a2": 0.0}, "force_constant_n_m2_per_a2", "> 0"),
        (
            "EMS", {"saturation_current_per_gap_a_per_m": 1000.0},
            "saturation_current_per_gap_a_per_m", r"cannot carry .* N",
        ),
        ("EDS", {"design_speed_m_per_s": 2.0}, "design_speed_m_per_s", r"negatively damped"),
        ("EDS", {"touchdown_clearance_m": 0.05}, "design_speed_m_per_s", "does not lift off"),
        ("EDS", {"lift_constant_n_m": -1.0}, "lift_constant_n_m", "must be > 0"),
        ("EDS", {"f_u_hz": 3.5}, "f_u_hz", "must be unset for Model EDS"),
    ],
)  # fmt: skip
def test_bad_magnet_input_names_the_field(model, change, field, message):
    values = {**(EMS if model == "EMS" else EDS), **change}
    with pytest.raises(gw.GuidewayValueError, match=message) as info:
        _car(model, values)
    assert info.value.field == field


def test_the_voltage_refusal_gives_each_magnets_steady_voltage_as_the_minimum():
    needed = _ems_magnet_by_hand().steady_voltage_v  # R i_0 of one magnet, half the weight
    with pytest.raises(gw.GuidewayValueError, match="voltage_limit_v >= ") as info:
        _car("EMS", {**EMS, "voltage_limit_v": 0.9 * needed})
    assert f"voltage_limit_v >= {needed:.6g} V" in str(info.value)
    _car("EMS", {**EMS, "voltage_limit_v": 1.001 * needed})  # just enough: accepted


GAINS = dict(gap_gain_a_per_m=4500.0, gap_rate_gain_a_s_per_m=60.0, velocity_gain_a_s_per_m=60.0)
EMS_BY_GAINS = {
    **{k: v for k, v in EMS.items() if k not in ("f_u_hz", "zeta_u", "zeta_a")},
    **GAINS,
}


def _ems_gains_by_hand(gap_m: float = 0.01) -> EmsSuspension:
    """One of the two magnets with the given gains (no tuning)."""
    m_s = M_S / 2
    k_s = (2 * math.pi * 1.0) ** 2 * m_s
    return EmsSuspension(
        magnet=EmsMagnet(force_constant_n_m2_per_a2=K_MAGNET, resistance_ohm=1.0),
        controller=EmsGapController(**GAINS, voltage_limit_v=400.0),
        nominal_gap_m=gap_m, sprung_mass_kg=m_s, magnet_mass_kg=0.25 / 0.75 * m_s,
        secondary_stiffness_n_per_m=k_s, secondary_damping_n_s_per_m=0.5 * math.sqrt(k_s * m_s),
    )  # fmt: skip


def test_ems_given_by_its_gains_stamps_the_linearisation_at_its_gap():
    for gap in (0.008, 0.01, 0.012):
        ours = _car("EMS", {**EMS_BY_GAINS, "nominal_gap_m": gap})
        one = _ems_gains_by_hand(gap)
        _same_matrices(ours, _by_hand(one.equivalent_suspension()))
        # K_u = F_i k_p + F_g with F_i = 2 F_0 / i_0, F_g = -2 F_0 / g_0 (unsaturated)
        f0, i0 = one.weight_n, one.steady_current_a
        k_u = 2 * f0 / i0 * GAINS["gap_gain_a_per_m"] - 2 * f0 / gap
        assert ours.mounts[0].suspension.magnetic_stiffness == pytest.approx(k_u, rel=1e-12)
    stiff = [
        _car("EMS", {**EMS_BY_GAINS, "nominal_gap_m": g}).mounts[0].suspension.magnetic_stiffness
        for g in (0.008, 0.012)
    ]
    assert stiff[0] != pytest.approx(stiff[1], rel=1e-3)  # the magnet now sets the response
    design = gw.SuspensionDesign.from_parameters("EMS", EMS_BY_GAINS)
    assert design.f_u_hz is None
    back = design.to_physical(M_S).to_design(M_S).parameters()
    assert back.keys() == design.parameters().keys()
    assert back["f_u_hz"] is None
    for name, value in design.parameters().items():
        if value is not None:
            assert back[name] == pytest.approx(value, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize(
    ("change", "field", "message"),
    [
        ({"gap_gain_a_per_m": 1500.0}, "gap_gain_a_per_m", r"must exceed .* A/m; closed-loop eigen"),
        ({"f_u_hz": 3.5}, "f_u_hz", "must be unset when the gains are given"),
        ({"zeta_u": 0.2}, "zeta_u", "must be 0 when the gains are given"),
    ],
)  # fmt: skip
def test_bad_ems_gains_are_refused_naming_the_field(change, field, message):
    with pytest.raises(gw.GuidewayValueError, match=message) as info:
        _car("EMS", {**EMS_BY_GAINS, **change})
    assert info.value.field == field


def test_ems_needs_its_targets_or_its_gains():
    no_target = {k: v for k, v in EMS.items() if k != "f_u_hz"}
    with pytest.raises(gw.GuidewayValueError, match="unless gap_gain_a_per_m") as info:
        _car("EMS", no_target)
    assert info.value.field == "f_u_hz"
    with pytest.raises(gw.GuidewayValueError, match="is used with gap_gain_a_per_m") as info:
        _car("EMS", {**EMS, "gap_rate_gain_a_s_per_m": 10.0})
    assert info.value.field == "gap_rate_gain_a_s_per_m"
