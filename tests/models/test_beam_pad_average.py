"""Pad averages of the finite-element beam modes (two-span continuous beams, elastic piers):
the closed-form antiderivative of the Hermite-cubic shapes against an adaptive quadrature of
the shapes, against the exact integral of a mode that is a known cubic, and its point limit."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.integrate

from guideway.models.beams import BeamModes, ContinuousBeam
from guideway.studies.flexible import span_for


@pytest.fixture(scope="module")
def two_span() -> BeamModes:
    return ContinuousBeam(span=span_for(0.01), n_spans=2, n_modes=12).modes()


def _quad_average(modes: BeamModes, m: int, x: float, pad: float) -> float:
    """``(1/pad) int Phi_m`` over the pad by adaptive Gauss-Kronrod (QUADPACK), element by
    element (the pieces where the shape is one cubic); nothing outside the beam."""
    assert modes._nodes is not None
    lo, hi = max(x - 0.5 * pad, 0.0), min(x + 0.5 * pad, modes.length_m)
    edges = np.unique(np.clip(modes._nodes, lo, hi))
    total = 0.0
    for a, b in itertools.pairwise(edges):
        total += scipy.integrate.quad(
            lambda t: float(modes.shape(np.array([t]))[m, 0]), a, b, epsabs=1e-14, epsrel=1e-13
        )[0]
    return total / pad


# pads straddling nodes, within one element, over the middle support (X = 25 m), over and
# beyond both beam ends, one longer than a span, one wholly off the beam
CASES = [
    (7.3, 3.75), (12.5, 3.75), (10.0, 0.3), (25.0, 3.75), (24.6, 1.1), (25.39, 0.5),
    (0.4, 3.75), (-1.5, 3.75), (49.2, 3.75), (51.0, 3.75), (30.0, 31.0), (-3.0, 2.0),
]  # fmt: skip


@pytest.mark.parametrize(("x", "pad"), CASES)
def test_pad_averages_equal_an_adaptive_quadrature_of_the_shapes(two_span, x, pad):
    got = two_span.pad_average(np.array([x]), pad)[:, 0]
    scale = np.abs(two_span.shape(np.linspace(0.0, two_span.length_m, 2001))).max(axis=1)
    want = np.array([_quad_average(two_span, m, x, pad) for m in range(two_span.n_modes)])
    np.testing.assert_array_less(np.abs(got - want), 1e-12 * scale)
    if x + 0.5 * pad < 0.0:
        assert not got.any()


def test_elastic_pier_modes_equal_an_adaptive_quadrature():
    modes = ContinuousBeam(
        span=span_for(0.01), n_spans=3, n_modes=6, pier_stiffness_n_per_m=5e8,
        elements_per_span=10,
    ).modes()  # fmt: skip
    scale = np.abs(modes.shape(np.linspace(0.0, modes.length_m, 3001))).max(axis=1)
    for x, pad in ((25.0, 4.0), (50.3, 2.2), (1.0, 3.0), (74.0, 3.0)):
        got = modes.pad_average(np.array([x]), pad)[:, 0]
        want = [_quad_average(modes, m, x, pad) for m in range(modes.n_modes)]
        np.testing.assert_array_less(np.abs(got - want), 1e-12 * scale)


def test_a_mode_that_is_a_cubic_averages_to_its_exact_integral():
    """Hermite cubics reproduce any cubic exactly, on unequal elements too: modes set to the
    nodal values and slopes of ``p_m`` have ``Phi_m = p_m`` on the beam, whose pad average is
    the polynomial's integral over the part of the pad on the beam."""
    length = 10.0
    nodes = np.array([0.0, 0.7, 2.0, 2.5, 4.1, 6.0, 6.3, 8.8, 10.0])
    polys = [
        np.polynomial.Polynomial([0.0, 1.0, -0.3, 0.02]),
        np.polynomial.Polynomial([0.0, -2.0, 0.5]),
        np.polynomial.Polynomial([1.5]),
    ]
    dofs = np.stack([np.stack([p(nodes), p.deriv()(nodes)], axis=1) for p in polys], axis=2)
    modes = BeamModes(
        length_m=length, omega=np.ones(3), damping_ratio=np.zeros(3), mass_per_length_kg_m=1.0,
        _nodes=nodes, _dofs=dofs,
    )  # fmt: skip
    x = np.array([-0.9, 0.2, 0.7, 2.25, 5.0, 6.15, 9.5, 10.4, 3.3])
    for pad in (0.1, 1.2, 3.0, 12.0):
        lo, hi = np.clip(x - pad / 2, 0, length), np.clip(x + pad / 2, 0, length)
        for m, p in enumerate(polys):
            exact = (p.integ()(hi) - p.integ()(lo)) / pad
            scale = np.abs(p(np.linspace(0, length, 101))).max()
            np.testing.assert_allclose(
                modes.pad_average(x, pad)[m], exact, rtol=0, atol=1e-13 * scale
            )


def test_short_pads_tend_to_the_point_values(two_span):
    """``|average - Phi(X)| <= max|Phi''| L_p^2 / 24`` (Taylor, the shapes being C1 and
    piecewise cubic), at element interiors, nodes, the middle support and the ends."""
    x = np.array([0.0, 3.3, 12.5, 25.0, 25.0 + 25.0 / 64, 37.1, 50.0])
    inside = np.linspace(0.0, two_span.length_m, 20001)
    curvature = np.abs(two_span.curvature(inside)).max(axis=1)[:, None]
    point = two_span.shape(x)
    for pad in (1e-1, 1e-2, 1e-3):
        err = np.abs(two_span.pad_average(x, pad) - point)
        # at the pinned ends half the pad is off the beam: the average is Phi'(0) L_p / 8
        ends = [0, -1]
        bound = np.broadcast_to(curvature * pad**2 / 24 * 1.001 + 1e-12, err.shape)
        np.testing.assert_array_less(np.delete(err, ends, axis=1), np.delete(bound, ends, axis=1))
        slope_bound = np.abs(two_span.slope(x[ends])) * pad / 8 * 1.001 + curvature * pad**2
        np.testing.assert_array_less(err[:, ends], slope_bound)
    assert np.abs(two_span.pad_average(x, 0.0) - point).max() == 0.0
