"""Shared fixtures and helpers for the test suite."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from guideway.models.parameter_sets import NMI92_GEOMETRIES
from guideway.models.suspension import SuspensionDesign, SuspensionModel

REPO = Path(__file__).resolve().parents[1]
SHARED_REFERENCE = REPO.parent / "shared" / "reference"


def model_iv(**kw: float) -> SuspensionDesign:
    base = dict(f_s_hz=1.0, f_u_hz=5.0, zeta_s=0.25, zeta_u=0.25, zeta_a=0.25, mass_ratio=0.25)
    base.update(kw)
    return SuspensionDesign(model=SuspensionModel.IV, **base)


@pytest.fixture
def two_suspension_model_ii():
    design = SuspensionDesign(
        model=SuspensionModel.II, f_s_hz=0.75, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25
    )
    return NMI92_GEOMETRIES[2].car(design)


def interruptible_child() -> None:
    """``preexec_fn`` for a CLI subprocess that a test interrupts with SIGINT.

    A shell starting a job in the background without job control (``cmd &`` in a script,
    as some CI runners do) sets SIGINT to "ignored", children inherit that, and Python then
    installs no KeyboardInterrupt handler: Ctrl-C would never reach the child. The tests
    check what the CLI does on an interrupt, not how they were launched, so the child starts
    with the default disposition.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
