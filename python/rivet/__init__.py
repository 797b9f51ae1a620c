"""rivet: vibration-aware robot configurations and task planning for robotic riveting.

The robot model (forward kinematics, Jacobian, mass matrix, natural frequencies), the vibration
model (the tip displacement `d` under the hammer and its gradient), and the cell's pipeline
(optimise, plan, replan), with numpy arrays in and out. Batch calls run in parallel with the
interpreter released; long calls end within a second of Ctrl-C with KeyboardInterrupt.
"""

from ._errors import Error, FileError, FormatError, InvalidInputError, ModelError, NotFoundError, PlanningError
from ._rivet import Cell, Library, Plan, Robot, Trajectory, VibrationModel, __version__


def optimize_shard(task, shard, **options):
    """Shard `shard = (i, n)` (0-based) of the optimisation of the task file `task` (None: the
    embedded default): what one worker of a cluster engine runs. `options` are those of
    `Cell.optimize`. `Library.merge` of every shard's library gives the one run's, bit for bit.
    """
    cell = Cell.default() if task is None else Cell.load(task)
    return cell.optimize(shard=tuple(shard), **options)


def _library_from_json(text):
    return Library.from_json(text, name="<pickled library>")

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
    "optimize_shard",
]
