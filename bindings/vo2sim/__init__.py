"""vo2sim: predict the metabolic energy, and so the oxygen uptake, of a movement by simulating
the muscles that make it.

The energetic muscle (Tsianos, Rustin & Loeb 2012 on Virtual Muscle 4) is implemented in C++
(module ``vo2sim._core``); :class:`vo2sim.Muscle` runs its virtual experiments from Python,
:class:`vo2sim.Leg` gives the leg's geometry and dynamics, and :class:`vo2sim.KneeTask`
simulates the study's muscle-driven knee extension, one excitation set or batches on all cores.
"""
from ._core import (  # noqa: F401
    DataFileError,
    Excitation,
    FiberTypeDatabase,
    IntegrationError,
    IntegratorSettings,
    InvalidParameterError,
    LengthTrajectory,
    MuscleExperiment,
    MuscleOptions,
    MuscleParameters,
    KneeExtensionSystem,
    KneeModel,
    LegKinematics,
    SimmSpline,
    Tsianos2012Energetics,
    Tsianos2012Muscle,
    Vo2simError,
    __version__,
)
from .leg import Leg, target_trajectory  # noqa: F401
from .muscle import FIBER_TYPES, Muscle, MuscleTrajectory  # noqa: F401
from .task import BatchResult, KneeTask, MuscleTaskResult, TaskResult  # noqa: F401

__all__ = [
    "BatchResult", "DataFileError", "Excitation", "KneeTask", "MuscleTaskResult", "TaskResult", "FIBER_TYPES", "FiberTypeDatabase", "IntegrationError",
    "IntegratorSettings", "InvalidParameterError", "KneeExtensionSystem", "KneeModel", "Leg", "LegKinematics",
    "LengthTrajectory", "Muscle",
    "MuscleExperiment", "MuscleOptions", "MuscleParameters", "MuscleTrajectory", "SimmSpline", "Tsianos2012Energetics",
    "Tsianos2012Muscle", "Vo2simError", "__version__", "target_trajectory",
]
