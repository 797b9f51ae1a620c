from ._errors import Error as Error, FileError as FileError, FormatError as FormatError, InvalidInputError as InvalidInputError
from ._errors import ModelError as ModelError, NotFoundError as NotFoundError, PlanningError as PlanningError
from ._rivet import Cell as Cell, Library as Library, Plan as Plan, Robot as Robot, Trajectory as Trajectory, VibrationModel as VibrationModel, __version__ as __version__

from os import PathLike
from typing import Any, Optional, Tuple, Union

def optimize_shard(task: Union[str, "PathLike[str]", None], shard: Tuple[int, int], **options: Any) -> Library:
    """Shard (i, n) of the optimisation of a task file (None: the embedded default), for one worker of a cluster engine."""
