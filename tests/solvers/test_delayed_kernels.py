"""The compiled adaptive band integrals of delayed, pad-filtered inputs equal the array
version of the same quadrature (same panels) and an independent ``quad``, and refuse what
the array version refuses."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

import guideway as gw
from guideway.errors import SolverError
from guideway.models.equations import assemble
from guideway.models.linear_system import vehicle_poles
from guideway.models.spectra import get_spectrum
from guideway.solvers import delayed_kernels
from guideway.solvers.delayed_kernels import (
    TOO_MANY_PANELS,
    compiled_model,
    delayed_band_integrals,
)
from guideway.solvers.frequency import frequency_response_array
from guideway.solvers.random import _adaptive_mean_square, _select_designs, band_mean_square

BANDS = np.array([[0.1, 80.0], [1.0, 4.0]])
MODELS = [gw.SuspensionModel.I, gw.SuspensionModel.II, gw.SuspensionModel.III,
          gw.SuspensionModel.IV]  # fmt: skip


def _design(model, rng):
    module = model is not gw.SuspensionModel.I
    return gw.SuspensionDesign(
        model=model,
        f_s_hz=rng.uniform(0.5, 2.0),
        zeta_s=rng.uniform(0.05, 1.2),
        f_u_hz=rng.uniform(2.0, 12.0) if module else None,
        zeta_u=rng.uniform(0.05, 1.0) if model in MODELS[2:] else 0.0,
        zeta_a=rng.uniform(0.0, 1.0) if model in (MODELS[0], MODELS[3]) else 0.0,
        mass_ratio=rng.uniform(0.05, 0.4) if module else None,
    )


def _cars(model, n, rng, positions=(10.0, -10.0), pad=3.75):
    return [
        gw.Car.with_equal_shares(
            design=_design(model, rng), sprung_mass=4e4, positions_m=list(positions),
            pitch_inertia=1.4e6, pad_length_m=pad,
        )
        for _ in range(n)
    ]  # fmt: skip


@pytest.mark.parametrize("evaluator", ["modal", "solve"])
@pytest.mark.parametrize("model", MODELS)
def test_compiled_adaptive_equals_the_array_quadrature(model, evaluator, monkeypatch):
    """25 random designs per model (two suspensions 20 m apart, 3.75 m pads; and three
    unequally spaced point contacts), two bands, 60 and 140 m/s: every mean square equals
    the array version design by design, to 1e-12 relative with the complex solve per
    frequency (the array version's arithmetic; observed about 1e-15) and to 1e-10 (the
    quadrature's tolerance; observed below 1e-11) with the modal form."""
    if evaluator == "solve":  # every design to the complex solve
        monkeypatch.setattr(delayed_kernels, "MAX_EIGENVECTOR_CONDITION", 0.0)
    rtol = 1e-12 if evaluator == "solve" else 1e-10
    rng = np.random.default_rng(3)
    for cars, speed in (
        (_cars(model, 25, rng), 60.0),
        (_cars(model, 25, rng, positions=(12.0, 1.0, -9.0), pad=None), 140.0),
    ):
        lin = assemble(cars, points_m=(5.0,))
        got, used = band_mean_square(
            lin, speed_m_per_s=speed, roughness=gw.NMI92_ROUGHNESS, bands_hz=BANDS
        )
        assert set(used) == {"adaptive"}
        want = np.array([
            _adaptive_mean_square(lin, d, gw.NMI92_ROUGHNESS, speed, BANDS, 1e-10)
            for d in range(len(cars))
        ])  # fmt: skip
        np.testing.assert_allclose(got, want, rtol=rtol, atol=1e-300)


def test_compiled_adaptive_equals_an_independent_quad():
    """Two Model IV pitch cars with pads: the RMS acceleration and gaps equal
    ``scipy.integrate.quad`` of ``|H|^2 S_g`` (the numpy frequency response) to 1e-8."""
    rng = np.random.default_rng(5)
    cars = _cars(gw.SuspensionModel.IV, 2, rng)
    lin = assemble(cars)
    speed = 110.0
    got, _ = band_mean_square(lin, speed_m_per_s=speed, roughness=gw.NMI92_ROUGHNESS,
                              bands_hz=[[0.1, 80.0]])  # fmt: skip
    poles = vehicle_poles(lin)
    for d in range(2):
        brk = np.sort(np.abs(poles[d].imag)) / (2 * np.pi)
        brk = brk[(brk > 0.1) & (brk < 80.0)]
        for o in (0, 5):  # acceleration at the c.g., gap under the front suspension

            def integrand(f, d=d, o=o):
                h = frequency_response_array(lin, [f], speed, designs=slice(d, d + 1))[0, 0, o]
                return abs(h) ** 2 * float(gw.NMI92_ROUGHNESS.temporal_psd(f, speed))

            want, _ = quad(integrand, 0.1, 80.0, points=brk, limit=500, epsrel=1e-11)
            np.testing.assert_allclose(got[d, 0, o], want, rtol=1e-8)


def test_other_spectra_and_single_inputs_keep_their_paths():
    """A spectrum that is not a power law still integrates (array version); the exact
    closed form still serves cars whose suspensions see one input."""
    rng = np.random.default_rng(8)
    cars = _cars(gw.SuspensionModel.II, 3, rng)
    lin = assemble(cars)
    fra = get_spectrum("FRA6")
    got, used = band_mean_square(lin, speed_m_per_s=80.0, roughness=fra, bands_hz=[[0.5, 20.0]])
    want = _adaptive_mean_square(lin, 1, fra, 80.0, np.array([[0.5, 20.0]]), 1e-10)
    np.testing.assert_allclose(got[1], want, rtol=1e-14)
    heave = assemble([gw.Car.heave_model(design=_design(gw.SuspensionModel.IV, rng),
                                         sprung_mass=2e4)])  # fmt: skip
    _, used = band_mean_square(heave, speed_m_per_s=80.0, roughness=gw.NMI92_ROUGHNESS,
                               bands_hz=[[0.1, 80.0]])  # fmt: skip
    assert list(used) == ["exact"]


def test_refusals():
    rng = np.random.default_rng(9)
    lin = assemble(_cars(gw.SuspensionModel.IV, 2, rng))
    arrays = compiled_model(lin, range(len(lin.outputs)), 100.0, 1e-6, 2.0)
    _, status = delayed_band_integrals(arrays, len(lin.outputs), BANDS[:1], rtol=1e-14,
                                       max_panels=10)  # fmt: skip
    assert list(status) == [TOO_MANY_PANELS] * 2
    undamped = gw.SuspensionDesign(model=gw.SuspensionModel.II, f_s_hz=1.0, f_u_hz=2.0,
                                   zeta_s=0.0, mass_ratio=0.25)  # fmt: skip
    car = gw.Car.with_equal_shares(design=undamped, sprung_mass=4e4, positions_m=[10.0, -10.0],
                                   pitch_inertia=1.4e6, pad_length_m=3.75)  # fmt: skip
    with pytest.raises(SolverError, match="undamped or unstable"):
        gw.RandomResponseSolver().solve(car, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS)


def _scratch_cases(evaluator):
    """The cases of :func:`test_the_scratch_size_changes_no_number`: ``(name, got, want)``
    arrays that must be equal to the bit."""
    rng = np.random.default_rng(11)
    lin = assemble(_cars(gw.SuspensionModel.IV, 6, rng))
    p = len(lin.outputs)
    arrays = compiled_model(lin, range(p), 100.0, 1e-6, 2.0)
    batch, status = delayed_band_integrals(arrays, p, BANDS, rtol=1e-11)
    assert list(status) == [0] * 6
    cases = []
    for d in range(6):
        alone = compiled_model(_select_designs(lin, np.array([d])), range(p), 100.0, 1e-6, 2.0)
        single, _ = delayed_band_integrals(alone, p, BANDS, rtol=1e-11)
        cases.append((f"design {d} alone vs in the batch", single[0], batch[d]))
    # a scratch of one panel: grown by the first design, reused or grown by the next ones
    # (their initial panels number 60-80); and given back after every design
    for first, kept in ((1, 4096), (1, 1)):
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(delayed_kernels, "SCRATCH_PANELS", first)
            patch.setattr(delayed_kernels, "SCRATCH_PANELS_KEPT", kept)
            small, _ = delayed_band_integrals(arrays, p, BANDS, rtol=1e-11)
        cases.append((f"batch, scratch of {first} panel kept to {kept}", small, batch))
    n, m, s = arrays[0].shape[2], arrays[3].shape[1], arrays[5].shape[1]
    tolerance = np.array([1e-11, 0.0, 2e5])
    results = []
    for capacity in (1, 4096):  # one initial panel: outgrown again and again, or never
        a, b, band = np.empty(capacity), np.empty(capacity), np.zeros(capacity, dtype=np.intp)
        a[0], b[0] = 0.1, 80.0
        done = np.zeros((1, p))
        code, grown = delayed_kernels._adaptive_design(
            0, arrays, p, (a, b, band, 1), np.array([79.9]), tolerance, done,
            delayed_kernels._buffers(n, m, s, p, capacity),
        )  # fmt: skip
        assert code == 0
        assert (grown[2].shape[0] > 1) if capacity == 1 else (grown[2].shape[0] == capacity)
        assert np.all(done > 0.0)
        results.append(done)
    cases.append(("one panel, scratch of 1 vs 4,096 panels", results[0], results[1]))
    return cases


@pytest.mark.parametrize("evaluator", ["modal", "solve"])
def test_the_scratch_size_changes_no_number(evaluator, monkeypatch):
    """The kernel reuses one scratch across a batch, growing it when a design's panels
    outgrow it and giving back one grown too large: a batch equals its designs run one by
    one, and a scratch of one panel (grown by the first design, reused or grown by the
    next; or given back after each) the default one, to the bit; one design's integrals from
    a single initial panel are the same from scratch of one panel (outgrown again and again
    by the bisection) and of 4,096 (never outgrown)."""
    if evaluator == "solve":
        monkeypatch.setattr(delayed_kernels, "MAX_EIGENVECTOR_CONDITION", 0.0)
    for name, got, want in _scratch_cases(evaluator):
        np.testing.assert_array_equal(got, want, err_msg=name)


def test_the_scratch_stays_in_bounds(tmp_path):
    """The cases above with numba's bounds checks on (a fresh compilation in a subprocess):
    an index past a scratch array's end raises there instead of writing past it."""
    script = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import test_delayed_kernels as t\n"
        "for evaluator in ('modal', 'solve'):\n"
        "    if evaluator == 'solve':\n"
        "        t.delayed_kernels.MAX_EIGENVECTOR_CONDITION = 0.0\n"
        "    for name, got, want in t._scratch_cases(evaluator):\n"
        "        assert (got == want).all(), name\n"
        "print('in bounds')\n"
    )
    env = {**os.environ, "NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=env, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "in bounds" in proc.stdout
