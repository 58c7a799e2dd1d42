"""guideway: vertical dynamics of maglev vehicles on flexible, imperfect elevated guideways.

The public API is re-exported here; the layers are ``models`` (physics) <- ``solvers``
<- ``metrics`` <- ``studies`` <- ``io`` / ``plots`` / ``cli`` (see docs/conventions.md).
"""

from guideway.errors import GuidewayValueError, ScenarioError, SolverError
from guideway.models.parameter_sets import (
    NMI92_ROUGHNESS,
    NMI92_SPEED_M_PER_S,
    NMI92_STANDARD_GRAVITY,
    PH_TABLE_1,
)
from guideway.models.profiles import RandomRoughness
from guideway.models.suspension import Suspension, SuspensionDesign, SuspensionModel
from guideway.models.vehicle import Car, SuspensionMount, Train, uniform_positions
from guideway.solvers.frequency import FrequencyResponseSolver
from guideway.solvers.modal import heave_pitch_phase, modal_analysis
from guideway.solvers.random import RandomResponse, RandomResponseSolver
from guideway.solvers.results import select_location

__version__ = "0.1.0"

__all__ = [
    "NMI92_ROUGHNESS",
    "NMI92_SPEED_M_PER_S",
    "NMI92_STANDARD_GRAVITY",
    "PH_TABLE_1",
    "Car",
    "FrequencyResponseSolver",
    "GuidewayValueError",
    "RandomResponse",
    "RandomResponseSolver",
    "RandomRoughness",
    "ScenarioError",
    "SolverError",
    "Suspension",
    "SuspensionDesign",
    "SuspensionModel",
    "SuspensionMount",
    "Train",
    "__version__",
    "heave_pitch_phase",
    "modal_analysis",
    "select_location",
    "uniform_positions",
]
