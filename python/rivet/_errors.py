"""rivet's exceptions. Each is a `rivet.Error` and also the built-in exception it is a kind of,
so that `except ValueError` and `except FileNotFoundError` work as they do elsewhere."""


class Error(Exception):
    """Every error rivet raises."""


class InvalidInputError(Error, ValueError):
    """A wrong argument: a shape, a value, a name (the message says which and what was expected)."""


class FormatError(Error, ValueError):
    """A file that was read but is not what it should be (the message names the file and field)."""


class FileError(Error, OSError):
    """A file that cannot be read or written."""


class NotFoundError(FileError, FileNotFoundError):
    """A file that does not exist."""


class ModelError(Error, ValueError):
    """The model cannot give a value at this configuration (e.g. a singular mass matrix)."""


class PlanningError(Error, RuntimeError):
    """A stage that cannot be done (e.g. the task's collision model cannot be built)."""
