from ._errors import Error as Error, FileError as FileError, FormatError as FormatError, InvalidInputError as InvalidInputError
from ._errors import ModelError as ModelError, NotFoundError as NotFoundError, PlanningError as PlanningError
from ._rivet import Cell as Cell, Library as Library, Plan as Plan, Robot as Robot, Trajectory as Trajectory, VibrationModel as VibrationModel, __version__ as __version__
