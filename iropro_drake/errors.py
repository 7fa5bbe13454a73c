"""Errors that reach a user: each carries the one line that says what to fix."""


class UserInputError(Exception):
    """Bad input from a user (a file, a field, a value).

    The CLI prints ``str(error)`` as one line and exits with ``exit_code``; the web API
    turns it into an HTTP 4xx. The message names the file and/or field at fault.
    """

    exit_code = 2

    def __init__(self, message: str, *, exit_code: int | None = None):
        super().__init__(message)
        if exit_code is not None:
            self.exit_code = exit_code


def invalid(error, source: str, whole: str = "document") -> UserInputError:
    """The first problem of a pydantic ``ValidationError`` as one line naming ``source``
    and the field (``whole`` when it is about the whole thing)."""
    first = error.errors()[0]
    field = ".".join(str(p) for p in first["loc"]) or whole
    return UserInputError(f"{source}: {field}: {first['msg']}")
