"""rivet: vibration-aware robot configurations and task planning for robotic riveting.

The robot model (forward kinematics, Jacobian, mass matrix, natural frequencies), the vibration
model (the tip displacement `d` under the hammer and its gradient), and the cell's pipeline
(optimise, plan, replan), with numpy arrays in and out. Batch calls run in parallel with the
interpreter released; long calls end within a second of Ctrl-C with KeyboardInterrupt.
"""

from ._errors import Error, FileError, FormatError, InvalidInputError, ModelError, NotFoundError, PlanningError
from ._rivet import Cell, Library, Plan, Robot, Trajectory, VibrationModel, __version__

__all__ = [
    "Cell",
    "Error",
    "FileError",
    "FormatError",
    "InvalidInputError",
    "Library",
    "ModelError",
    "NotFoundError",
    "Plan",
    "PlanningError",
    "Robot",
    "Trajectory",
    "VibrationModel",
    "__version__",
]
