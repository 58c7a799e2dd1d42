"""guideway: vertical dynamics of maglev vehicles on flexible, imperfect elevated guideways.

The public API is re-exported here; the layers are ``models`` (physics) <- ``solvers``
<- ``metrics`` <- ``studies`` <- ``io`` / ``plots`` / ``cli`` (see docs/conventions.md).
"""

from guideway.errors import (
    GuidewayValueError,
    MissingDependencyError,
    ResourceLimitError,
    ScenarioError,
    SolverError,
)
from guideway.metrics.ride import (
    comfort_assessment,
    iso2631_reduced_comfort_boundary,
    third_octave_bands,
    third_octave_rms,
)
from guideway.models.beams import ContinuousBeam, Guideway, RayleighDamping, Span
from guideway.models.design_batch import CarBatch
from guideway.models.linear_system import StateSpace
from guideway.models.measured import MeasuredProfile
from guideway.models.parameter_sets import (
    NMI92_ROUGHNESS,
    NMI92_SPEED_M_PER_S,
    NMI92_STANDARD_GRAVITY,
    PH_TABLE_1,
)
from guideway.models.profiles import GuidewayProfile, RandomRoughness
from guideway.models.span_profiles import (
    CamberProfile,
    CompositeProfile,
    HarmonicProfile,
    RampProfile,
    StepProfile,
    superpose,
)
from guideway.models.suspension import Suspension, SuspensionDesign, SuspensionModel
from guideway.models.vehicle import Car, SuspensionMount, Train, uniform_positions
from guideway.solvers.coupled import CoupledResponse, CoupledSolver
from guideway.solvers.frequency import FrequencyResponseSolver
from guideway.solvers.modal import heave_pitch_phase, modal_analysis
from guideway.solvers.moving_load import MovingLoad, MovingLoadResponse, MovingLoadSolver
from guideway.solvers.periodic import PeriodicResponse, PeriodicSteadyStateSolver
from guideway.solvers.random import RandomResponse, RandomResponseSolver
from guideway.solvers.results import SolverResult, in_g, select_location
from guideway.solvers.time_domain import TimeDomainSolver, TimeResponse
from guideway.studies.tolerance import tolerable_amplitude

__version__ = "0.1.0"

__all__ = [
    "NMI92_ROUGHNESS",
    "NMI92_SPEED_M_PER_S",
    "NMI92_STANDARD_GRAVITY",
    "PH_TABLE_1",
    "CamberProfile",
    "Car",
    "CarBatch",
    "CompositeProfile",
    "ContinuousBeam",
    "CoupledResponse",
    "CoupledSolver",
    "FrequencyResponseSolver",
    "Guideway",
    "GuidewayProfile",
    "GuidewayValueError",
    "HarmonicProfile",
    "MeasuredProfile",
    "MissingDependencyError",
    "MovingLoad",
    "MovingLoadResponse",
    "MovingLoadSolver",
    "PeriodicResponse",
    "PeriodicSteadyStateSolver",
    "RampProfile",
    "RandomResponse",
    "RandomResponseSolver",
    "RandomRoughness",
    "RayleighDamping",
    "ResourceLimitError",
    "ScenarioError",
    "SolverError",
    "SolverResult",
    "Span",
    "StateSpace",
    "StepProfile",
    "Suspension",
    "SuspensionDesign",
    "SuspensionModel",
    "SuspensionMount",
    "TimeDomainSolver",
    "TimeResponse",
    "Train",
    "__version__",
    "comfort_assessment",
    "heave_pitch_phase",
    "in_g",
    "iso2631_reduced_comfort_boundary",
    "modal_analysis",
    "select_location",
    "superpose",
    "third_octave_bands",
    "third_octave_rms",
    "tolerable_amplitude",
    "uniform_positions",
]
