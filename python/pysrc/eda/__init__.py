"""eda: modular robot control with Elementary Dynamic Actions, from Python.

The library of the eda project (Nah, Lachner, Tessari, Hogan, "On the Modularity of Elementary
Dynamic Actions") on numpy arrays: rigid-body models and their dynamics (one state or a batch),
kinematic primitives, Dynamic Movement Primitives learned by imitation, impedance controllers,
and task files run in eda's simulator. Units: rad, m, kg, N, N·m, s.

Errors of the library are raised as ``eda.EdaError`` (a ``ValueError``) with its own message
(for task files: the file, the line and the key).
"""

from ._eda import (  # noqa: F401
    Controller,
    Dmp,
    EdaError,
    Model,
    RhythmicDmp,
    Run,
    Sim,
    SimState,
    Task,
    __version__,
    oscillation,
    submovement,
)

__all__ = [
    "Controller",
    "Dmp",
    "EdaError",
    "Model",
    "RhythmicDmp",
    "Run",
    "Sim",
    "SimState",
    "Task",
    "oscillation",
    "submovement",
]
