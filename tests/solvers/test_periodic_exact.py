"""The exact per-piece periodic steady state (guideway.solvers.periodic_exact) against two
independent routes: the converged harmonic sum (frequency responses of every harmonic,
the Dirac part removed in the frequency domain) and a Van Loan block-exponential integration
of the augmented state over short sub-steps."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import guideway as gw
from guideway.errors import GuidewayValueError, SolverError
from guideway.models.equations import assemble
from guideway.models.linear_system import momentum_state_space
from guideway.models.parameter_sets import NMI92_GEOMETRIES
from guideway.models.span_profiles import (
    CamberProfile,
    HarmonicProfile,
    PiecewisePolynomial,
    RampProfile,
    StepProfile,
    polynomial_pieces,
    superpose,
)
from guideway.solvers.periodic import PeriodicSteadyStateSolver
from guideway.solvers.periodic_exact import (
    exact_mean_squares,
    input_pieces,
    momentum_matrices,
)

V = 125.0
DESIGNS = {
    "I": gw.SuspensionDesign(model=gw.SuspensionModel.I, f_s_hz=1.0, zeta_s=0.125, zeta_a=0.3),
    "II": gw.SuspensionDesign(
        model=gw.SuspensionModel.II, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, mass_ratio=0.25
    ),
    "III": gw.SuspensionDesign(
        model=gw.SuspensionModel.III, f_s_hz=0.75, f_u_hz=5.0, zeta_s=0.25, zeta_u=0.2,
        mass_ratio=0.25,
    ),
    "IV": gw.SuspensionDesign(
        model=gw.SuspensionModel.IV, f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25, zeta_u=0.25,
        zeta_a=0.25, mass_ratio=0.25,
    ),
}  # fmt: skip
PROFILES = {
    "step": StepProfile(),
    "ramp": RampProfile(),
    "camber": CamberProfile(),
    "step+camber": superpose(StepProfile(), CamberProfile(camber_m=0.02)),
    "three-span steps": StepProfile(pattern=(0.3, -0.1, 0.7)),
}
#: stated agreement with the harmonic sum converged to rtol 1e-9 (observed <= 1e-9)
HARMONIC_RTOL = 1e-8
PADDED = gw.Car.with_equal_shares(
    design=DESIGNS["IV"], sprung_mass=4e4, positions_m=[10.0, -10.0], pitch_inertia=1.2e6,
    pad_length_m=3.75,
)  # fmt: skip


def _flat(rms) -> np.ndarray:
    return np.concatenate([rms[q].values.ravel() for q in sorted(rms.data_vars)])


@pytest.mark.parametrize("profile", PROFILES, ids=str)
@pytest.mark.parametrize(("model", "n"), [("I", 2), ("IV", 2), ("II", 6), ("III", 6)])
def test_exact_equals_the_converged_harmonic_sum(model, n, profile):
    car = NMI92_GEOMETRIES[n].car(DESIGNS[model])
    p = PROFILES[profile]
    exact = PeriodicSteadyStateSolver(method="exact").solve(car, profile=p, speed_m_per_s=V)
    harmonic = PeriodicSteadyStateSolver(method="harmonic", rtol=1e-9, max_harmonics=2**20).solve(
        car, profile=p, speed_m_per_s=V
    )
    assert exact.method == "exact"
    assert exact.coefficients is None
    assert harmonic.method == "harmonic"
    assert harmonic.n_harmonics >= 1024
    np.testing.assert_allclose(_flat(exact.rms), _flat(harmonic.rms), rtol=HARMONIC_RTOL)


def test_a_batch_equals_its_designs_one_by_one():
    cars = [
        NMI92_GEOMETRIES[2].car(DESIGNS["IV"]),
        NMI92_GEOMETRIES[2].car(
            gw.SuspensionDesign(
                model=gw.SuspensionModel.IV, f_s_hz=0.5, f_u_hz=8.0, zeta_s=0.7, zeta_u=1.0,
                zeta_a=0.5, mass_ratio=0.1,
            )
        ),
    ]  # fmt: skip
    solver = PeriodicSteadyStateSolver()
    both = solver.solve(cars, profile=StepProfile(), speed_m_per_s=V).rms
    for j, car in enumerate(cars):
        one = solver.solve(car, profile=StepProfile(), speed_m_per_s=V).rms
        np.testing.assert_allclose(_flat(both.isel(design=j)), _flat(one), rtol=1e-12)


def _van_loan_mean_squares(model, profile, substeps: int = 16) -> np.ndarray:
    """Mean squares of design 0 by the augmented state ``z = [x; c(s)]``,
    ``z' = [[A, B alpha_k], [0, N]] z``: the period map from the block exponential, the
    integral of ``z z^T`` over short sub-steps from Van Loan's ``[[F, Q], [0, -F^T]]``."""
    system = momentum_state_space(model, 0)
    a, b, c, d, e = (np.asarray(m[0]) for m in (system.a, system.b, system.c, system.d, system.e))
    tau, alpha = input_pieces(polynomial_pieces(profile), V, model.input_positions_m)
    n, deg = a.shape[0], alpha.shape[2] - 1
    nz = n + deg + 1
    f_mats, h_mats = [], []
    for k in range(alpha.shape[0]):
        f = np.zeros((nz, nz))
        f[:n, :n], f[:n, n:] = a, b @ alpha[k]
        f[n + np.arange(1, deg + 1), n + np.arange(deg)] = np.arange(1, deg + 1)  # c' = N c
        rate = np.zeros_like(alpha[k])
        rate[:, :deg] = alpha[k][:, 1:] * np.arange(1, deg + 1)
        f_mats.append(f)
        h_mats.append(np.hstack([c, d @ alpha[k] + e @ rate]))
    phi_t, forced = np.eye(n), np.zeros(n)
    for f, h in zip(f_mats, np.diff(tau), strict=True):
        step = scipy.linalg.expm(f * h)
        phi_t, forced = step[:n, :n] @ phi_t, step[:n, :n] @ forced + step[:n, n]
    x = np.linalg.solve(np.eye(n) - phi_t, forced)
    total = np.zeros(c.shape[0])
    for f, hm, h in zip(f_mats, h_mats, np.diff(tau), strict=True):
        z = np.concatenate([x, [1.0], np.zeros(deg)])  # c(0) = (1, 0, .., 0)
        for _ in range(substeps):  # z(s) = e^{Fs} z(0) stays in the piece's basis
            big = np.zeros((2 * nz, 2 * nz))
            big[:nz, :nz], big[:nz, nz:], big[nz:, nz:] = f, np.outer(z, z), -f.T
            block = scipy.linalg.expm(big * (h / substeps))
            gram = block[:nz, nz:] @ block[:nz, :nz].T  # int e^{Fs} z z^T e^{F^T s} ds
            total += np.einsum("pi,ij,pj->p", hm, gram, hm)
            z = block[:nz, :nz] @ z
        x = z[:n]
    return total / tau[-1]


@pytest.mark.parametrize("profile", ["step", "ramp", "camber"])
@pytest.mark.parametrize("model", ["I", "IV"])
def test_exact_equals_a_van_loan_integration(model, profile):
    car = NMI92_GEOMETRIES[2].car(DESIGNS[model])
    lin = assemble(car)
    ours = exact_mean_squares(lin, polynomial_pieces(PROFILES[profile]), V)[0]
    np.testing.assert_allclose(ours, _van_loan_mean_squares(lin, PROFILES[profile]), rtol=1e-9)


def test_momentum_matrices_are_the_per_design_state_space():
    cars = [NMI92_GEOMETRIES[6].car(d) for d in (DESIGNS["II"], DESIGNS["IV"])]
    ours = momentum_matrices(assemble([cars[1], cars[1]]))
    model = assemble(cars[1])
    system = momentum_state_space(model, 0)
    for got, want in zip(ours, (system.a, system.b, system.c, system.d, system.e), strict=True):
        np.testing.assert_allclose(
            got[1], np.asarray(want)[0], rtol=1e-13, atol=1e-13 * abs(want).max()
        )


@pytest.mark.parametrize(
    "profile",
    [*PROFILES.values(), RampProfile(pattern=(0.2, 0.5, -1.0)),
     superpose(RampProfile(pattern=(1.0, 0.0, 2.0)), StepProfile(span_length_m=30.0))],
    ids=lambda p: type(p).__name__,
)  # fmt: skip
def test_pieces_are_the_profile(profile):
    pieces = polynomial_pieces(profile)
    assert pieces.period_m == pytest.approx(profile.period_m, rel=1e-14)
    x = np.concatenate(
        [np.linspace(-2 * profile.period_m, 3 * profile.period_m, 20_001) + 0.0123,
         pieces.breaks_m, pieces.breaks_m + profile.period_m]
    )  # fmt: skip
    scale = np.max(np.abs(profile.elevation(x)))
    np.testing.assert_allclose(pieces(x), profile.elevation(x), atol=1e-13 * scale)
    k = np.arange(1, 40)
    fourier = _fourier_of_pieces(pieces, k)
    np.testing.assert_allclose(fourier, profile.fourier(k), atol=1e-12 * scale)


def _fourier_of_pieces(pieces: PiecewisePolynomial, k: np.ndarray) -> np.ndarray:
    """``(1/P) int z e^{-j 2 pi k x/P} dx`` by 200-node Gauss-Legendre on each piece (the
    integrand is smooth inside a piece; k < 40)."""
    nodes, weights = np.polynomial.legendre.leggauss(200)
    out = np.zeros(k.shape, dtype=complex)
    for a, b in zip(pieces.breaks_m[:-1], pieces.breaks_m[1:], strict=True):
        x = 0.5 * (a + b) + 0.5 * (b - a) * nodes
        z = pieces(x)
        out += (
            0.5 * (b - a) * (np.exp(-2j * np.pi * np.outer(k, x) / pieces.period_m) @ (weights * z))
        )
    return out / pieces.period_m


def test_method_choice_and_refusals():
    car = NMI92_GEOMETRIES[2].car(DESIGNS["IV"])
    auto = PeriodicSteadyStateSolver()
    assert auto.solve(car, profile=StepProfile(), speed_m_per_s=V).method == "exact"
    assert auto.solve(car, profile=CamberProfile(), speed_m_per_s=V).rms.attrs["method"] == "exact"
    for other in (CamberProfile(shape="sine"), HarmonicProfile(wavelength_m=20.0)):
        assert auto.solve(car, profile=other, speed_m_per_s=V).method == "harmonic"
        with pytest.raises(GuidewayValueError, match=r"method.*piecewise-polynomial"):
            PeriodicSteadyStateSolver(method="exact").solve(car, profile=other, speed_m_per_s=V)
    assert auto.solve(PADDED, profile=StepProfile(), speed_m_per_s=V).method == "exact"
    with pytest.raises(GuidewayValueError, match=r"method.*'auto', 'exact' or 'harmonic'"):
        PeriodicSteadyStateSolver(method="exakt")  # type: ignore[arg-type]


def test_dirac_kept_has_no_rms_where_a_damper_passes_a_step():
    car = NMI92_GEOMETRIES[2].car(DESIGNS["I"])  # relative damper to the guideway
    kept = PeriodicSteadyStateSolver(method="exact", exclude_impulse=False)
    with pytest.raises(SolverError, match=r"acceleration at center.*exclude_impulse=True"):
        kept.solve(car, profile=StepProfile(), speed_m_per_s=V)
    ramp = PeriodicSteadyStateSolver(method="exact").solve(
        car, profile=RampProfile(), speed_m_per_s=V
    )
    raw = kept.solve(car, profile=RampProfile(), speed_m_per_s=V)  # no steps: the same
    np.testing.assert_array_equal(_flat(raw.rms), _flat(ramp.rms))
    # Model II has no damper to the guideway: no Dirac, so nothing to exclude
    car_ii = NMI92_GEOMETRIES[2].car(DESIGNS["II"])
    np.testing.assert_allclose(
        _flat(kept.solve(car_ii, profile=StepProfile(), speed_m_per_s=V).rms),
        _flat(
            PeriodicSteadyStateSolver().solve(car_ii, profile=StepProfile(), speed_m_per_s=V).rms
        ),
        rtol=1e-14,
    )


@pytest.mark.parametrize("profile", ["step", "camber"])
def test_exact_on_a_train_and_critically_damped_cars(profile):
    """Repeated (defective) poles at zeta = 1 and a two-car train (inputs of both cars)."""
    critical = gw.SuspensionDesign(
        model=gw.SuspensionModel.IV, f_s_hz=1.0, f_u_hz=5.0, zeta_s=1.0, zeta_u=1.0,
        zeta_a=0.0, mass_ratio=0.25,
    )  # fmt: skip
    car = NMI92_GEOMETRIES[2].car(critical)
    heave = gw.Car.heave_model(
        design=gw.SuspensionDesign(model=gw.SuspensionModel.I, f_s_hz=1.0, zeta_s=1.0),
        sprung_mass=3e4,
    )
    train = gw.Train(cars=(car, car), car_positions_m=(0.0, -27.0))
    p = PROFILES[profile]
    for vehicle in (heave, train):
        exact = PeriodicSteadyStateSolver(method="exact").solve(
            vehicle, profile=p, speed_m_per_s=97.0
        )
        harmonic = PeriodicSteadyStateSolver(
            method="harmonic", rtol=1e-9, max_harmonics=2**20
        ).solve(vehicle, profile=p, speed_m_per_s=97.0)
        a, b = _flat(exact.rms), _flat(harmonic.rms)
        np.testing.assert_allclose(a, b, rtol=HARMONIC_RTOL, atol=1e-14 * np.abs(b).max())


@pytest.mark.parametrize("profile", ["step", "ramp", "camber", "step+camber"])
def test_exact_with_pads_equals_the_harmonic_sum(profile):
    """A pad sees the box average of the profile (the frequency domain's sinc filter)."""
    p = PROFILES[profile]
    exact = PeriodicSteadyStateSolver(method="exact").solve(PADDED, profile=p, speed_m_per_s=V)
    harmonic = PeriodicSteadyStateSolver(method="harmonic", rtol=1e-9, max_harmonics=2**20).solve(
        PADDED, profile=p, speed_m_per_s=V
    )
    np.testing.assert_allclose(_flat(exact.rms), _flat(harmonic.rms), rtol=HARMONIC_RTOL)


@pytest.mark.parametrize("length", [0.5, 3.75, 60.0])
@pytest.mark.parametrize("profile", ["step", "ramp", "camber", "step+camber"])
def test_box_average_has_the_sinc_filtered_fourier_coefficients(profile, length):
    p = PROFILES[profile]
    average = polynomial_pieces(p).box_average(length)
    assert average.degree == polynomial_pieces(p).degree + 1
    k = np.arange(1, 40)
    scale = np.max(np.abs(p.elevation(np.linspace(0.0, p.period_m, 1001))))
    np.testing.assert_allclose(
        _fourier_of_pieces(average, k),
        p.fourier(k) * np.sinc(k * length / p.period_m),
        atol=1e-12 * scale,
    )
    x = np.linspace(-p.period_m, 2 * p.period_m, 301) + 0.013  # direct quadrature of the window
    nodes, weights = np.polynomial.legendre.leggauss(2000)
    window = x[:, None] + 0.5 * length * nodes[None, :]
    direct = 0.5 * (p.elevation(window) @ weights)
    np.testing.assert_allclose(average(x), direct, atol=2e-3 * scale)
