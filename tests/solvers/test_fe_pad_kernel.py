"""The compiled pad averages and slopes of finite-element beam modes
(``coupled_batch_kernel._fe_pad``, built from the arrays ``coupled_batch._geometry`` hands
the kernel) equal the numpy ones (``BeamModes.pad_average``, ``pad_slope``): pads within an
element, straddling nodes and the middle support, over and beyond the beam ends, exactly at
nodes, and the point values of ``pad = 0``."""

from __future__ import annotations

import numpy as np
import pytest

from guideway.models.beams import ContinuousBeam, Guideway
from guideway.models.parameter_sets import nmi92_flex_car, nmi92_flex_design
from guideway.models.vehicle import Train
from guideway.solvers.coupled import CoupledCase, CoupledSolver
from guideway.solvers.coupled_batch import _geometry
from guideway.solvers.coupled_batch_kernel import _fe_pad, _pad_ops
from guideway.studies.flexible import span_for


@pytest.mark.parametrize(
    "beam_kwargs", [{"n_spans": 2}, {"n_spans": 3, "pier_stiffness_n_per_m": 4e8}]
)
def test_compiled_fe_pads_equal_the_numpy_pad_averages_and_slopes(beam_kwargs):
    modes = ContinuousBeam(span=span_for(0.01), n_modes=12, **beam_kwargs).modes()
    length = modes.length_m
    nodes = modes._nodes
    x = np.concatenate([
        np.linspace(-3.0, length + 3.0, 997), nodes, nodes + 1e-9, [25.0, 0.0, length],
    ])  # fmt: skip
    scale = np.abs(modes.shape(np.linspace(0.0, length, 4001))).max(axis=1)
    slope_scale = np.abs(modes.slope(np.linspace(0.0, length, 4001))).max(axis=1)
    for pad in (0.0, 0.4, 3.75, 31.0):
        avg, slope = modes.pad_average(x, pad), modes.pad_slope(x, pad)
        phi, dphi = np.empty(modes.n_modes), np.empty(modes.n_modes)
        for i, xi in enumerate(x):
            _fe_pad(xi, pad, length, nodes, modes._dofs, modes._node_integrals, phi, dphi)
            np.testing.assert_array_less(np.abs(phi - avg[:, i]), 1e-13 * scale + 1e-300)
            np.testing.assert_array_less(np.abs(dphi - slope[:, i]), 1e-13 * slope_scale)


def test_the_pad_operators_of_a_run_see_every_beam_under_each_pad():
    """``_pad_ops`` on the arrays ``_geometry`` builds (the node integrals of each case's
    modes): every beam a pad overlaps, with the pad average and slope of its modes there."""
    train = Train.of_identical_cars(nmi92_flex_car(nmi92_flex_design("IV", 3.5)), 2, 25.0)
    guideway = Guideway(beam=ContinuousBeam(span=span_for(0.01), n_spans=2, n_modes=8), n_beams=3)
    system, _ = CoupledSolver()._prepare(CoupledCase(vehicle=train, guideway=guideway,
                                                     speed_m_per_s=125.0))  # fmt: skip
    geo = _geometry([system])
    np.testing.assert_array_equal(geo[9][0], system.modes._node_integrals)
    modes, beam_length = system.modes, guideway.beam.length_m
    pads, x_in = system.model.pad_lengths_m, system.model.input_positions_m
    m_in, slots = x_in.size, geo[12]
    beam = np.empty((m_in, slots), dtype=np.int64)
    phi, dphi = np.empty((m_in, slots, modes.n_modes)), np.empty((m_in, slots, modes.n_modes))
    seen = 0
    for t in np.linspace(0.0, 1.6, 401):
        _pad_ops(t, 0, geo, beam, phi, dphi)
        for k in range(m_in):
            x = system.origin0_m + 125.0 * t + x_in[k] - guideway.start_m
            under = [
                j for j in range(3)
                if x - j * beam_length + pads[k] / 2 > 0 and x - j * beam_length - pads[k] / 2 < beam_length
            ]  # fmt: skip
            assert sorted(b for b in beam[k] if b >= 0) == under
            for j, b in enumerate(beam[k]):
                if b < 0:
                    assert not phi[k, j].any()
                    assert not dphi[k, j].any()
                    continue
                seen += 1
                x_rel = np.array([x - b * beam_length])
                avg, slope = modes.pad_average_and_slope(x_rel, float(pads[k]))
                np.testing.assert_allclose(phi[k, j], avg[:, 0], rtol=0, atol=1e-13)
                np.testing.assert_allclose(dphi[k, j], slope[:, 0], rtol=0, atol=1e-13)
    assert seen > 1000
