"""The study step of the flexible study's train runs (``train_time_step``) against the
coupled solver's contract step (its accuracy contract for response histories)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guideway.errors import GuidewayValueError
from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.measured import MeasuredProfile
from guideway.models.parameter_sets import NMI92_FLEX_SPAN_M, nmi92_flex_car, nmi92_flex_design
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledSolver
from guideway.studies.flexible import (
    SPEED,
    G,
    _TrainJob,
    run_train,
    span_for,
    train_time_step,
)

#: the stated accuracy of the study step's reported values (relative to the contract step;
#: docs/validation.md: measured <= 2e-4 over every Section 5.3 case and the Table 5.3 range)
STUDY_STEP_TOLERANCE = 5e-4
REPORTED = ("max_midspan_deflection_over_ystar", "acc_rms_g_center", "acc_rms_g_front",
            "acc_rms_g_rear", "gap_rms_m")  # fmt: skip
SPAN_S = NMI92_FLEX_SPAN_M / SPEED


def _reported(run):
    return np.array([getattr(run, name) for name in REPORTED])


def _train_and_guideway(model, span_type, cars=1, y_star_m=0.0025):
    n_spans, n_modes = (1, 6) if span_type == "single" else (2, 12)
    beam = ContinuousBeam(span=span_for(y_star_m), n_spans=n_spans, n_modes=n_modes)
    car = nmi92_flex_car(nmi92_flex_design(model, 3.5))
    train = Train.of_identical_cars(car, cars, NMI92_FLEX_SPAN_M)
    return train, Guideway(beam=beam, n_beams=4)


@pytest.mark.parametrize("span_type", ["single", "double"])
def test_study_step_reports_the_contract_steps_values(span_type):
    """Model IV (the damper between suspension and guideway: the contract step is 15x
    finer), the stiffest span of the range, the same period (settling spans fixed): every
    reported value within the stated tolerance of the contract step's (measured 5e-6
    single, 4e-5 two-span); a much coarser step (1/20 of a span crossing) is not (4e-3 to
    1.4e-2), so the comparison can fail."""
    case = ("IV", 3.5, span_type, 1, 0.0025)
    contract = _reported(run_train(*case, settling_spans=4, time_step="contract"))
    study = _reported(run_train(*case, settling_spans=4, time_step="study"))
    coarse = _reported(run_train(*case, settling_spans=4, time_step=SPAN_S / 20))
    np.testing.assert_allclose(study, contract, rtol=STUDY_STEP_TOLERANCE, atol=0)
    assert np.max(np.abs(coarse / contract - 1)) > STUDY_STEP_TOLERANCE
    assert np.all(np.abs(study / contract - 1) < np.abs(coarse / contract - 1))


@pytest.mark.parametrize("span_type", ["single", "double"])
def test_train_time_step_is_the_solver_rule_without_the_damper_clause(span_type):
    """A whole number of steps per span, each within 1/40 of the vehicle's fastest pole's
    period, 1/100 of the second beam mode's and 1/200 of the crossing (the solver's
    default without its 1/60-of-the-highest-mode clause): Model II's step is the solver's
    default one, Model IV's 5x-15x coarser."""
    from guideway.models.equations import assemble
    from guideway.models.linear_system import vehicle_poles

    solver = CoupledSolver(standard_gravity=G, store_history=False)
    for model in ("II", "IV"):
        train, guideway = _train_and_guideway(model, span_type)
        dt = train_time_step(train, guideway, speed_m_per_s=SPEED)
        n = SPAN_S / dt
        assert n == pytest.approx(round(n), abs=1e-9)
        f_vehicle = np.abs(vehicle_poles(assemble(train), finite_run=True)).max() / (2 * math.pi)
        f_beam2 = guideway.beam.modes().omega[1] / (2 * math.pi)
        bound = min(1 / (40 * f_vehicle), 1 / (100 * f_beam2), SPAN_S / 200)
        assert dt <= bound * (1 + 1e-12)
        assert round(n) == math.ceil(SPAN_S / bound)  # the fewest such steps
        contract = SPAN_S / math.ceil(
            SPAN_S / solver.time_step(train, guideway, speed_m_per_s=SPEED)
        )
        if model == "II":
            assert dt == contract
        else:
            assert 5 < dt / contract < 16


def test_time_step_choices_and_refusals():
    """``"auto"``: the study step on the smooth chain, the contract step with an
    irregularity profile; a given step is made a whole number per span (never longer);
    anything else is refused naming ``time_step``."""

    def step(time_step, irregularity=None):
        job = _TrainJob.of(("IV", 3.5, "single", 1, 0.0025), irregularity, 5e-3, 4, 80, time_step)
        return job.case.time_step_s

    train, guideway = _train_and_guideway("IV", "single")
    study = train_time_step(train, guideway, speed_m_per_s=SPEED)
    profile = MeasuredProfile(np.array([-200.0, 0.0, 500.0]), np.zeros(3))
    assert step("auto") == step("study") == study
    assert step("auto", profile) == step("contract") < study / 5
    assert step(SPAN_S / 20.5) == SPAN_S / 21
    for bad in ("fine", -1e-3, 0.0):
        with pytest.raises(GuidewayValueError, match="time_step"):
            step(bad)


def test_the_study_functions_pass_the_time_step_on():
    """``section_5_3`` and ``train_speed_sweep`` run at the given ``time_step``: the same
    values as ``run_train`` at it, and the default (the study step) differs from the
    contract step's in the last digits only."""
    from guideway.studies.flexible import section_5_3, train_speed_sweep

    case = ("IV", 3.5, "single", 1, 0.025, 4.2)
    contract = run_train(*case, time_step="contract")
    study = run_train(*case)
    table = section_5_3(cases=[case], workers=1, time_step="contract")
    sweep = train_speed_sweep(*case[:5], [SPEED], workers=1, time_step="contract")
    beam_mass_f_star = run_train(*case[:5], time_step="contract")  # the sweep's f*
    for name in REPORTED:
        assert table[name].iloc[0] == getattr(contract, name)
        assert sweep[name].iloc[0] == getattr(beam_mass_f_star, name)
        assert getattr(study, name) != getattr(contract, name)
        assert getattr(study, name) == pytest.approx(getattr(contract, name), rel=5e-3)
