"""The project's exceptions: one base class, user mistakes named precisely."""

from __future__ import annotations

__all__ = ["HyperIkError", "InputError", "Unsupported"]


class HyperIkError(Exception):
    """Base class of every error drake_hyperik raises on purpose."""


class InputError(HyperIkError, ValueError):
    """A user mistake: a bad value in a file, a field or an argument.

    The message names the file (when known), the field and the bad value, so
    the command line can print it alone, without a traceback.
    """

    def __init__(self, field: str | None, value, problem: str, *, file: str | None = None):
        self.field = field
        self.value = value
        self.problem = problem
        self.file = file
        super().__init__(self._message())

    def _message(self) -> str:
        where = f"{self.file}: " if self.file else ""
        if self.field is None:  # the file itself (missing, unreadable, not YAML)
            return f"{where}{self.problem}"
        return f"{where}field '{self.field}': {self.value!r} {self.problem}"

    def in_file(self, file: str | None, prefix: str = "") -> "InputError":
        """The same error, located in ``file`` with ``prefix`` before the field."""
        field = f"{prefix}.{self.field}" if prefix and self.field else (self.field or prefix or None)
        return type(self)(field, self.value, self.problem, file=file)


class Unsupported(InputError):
    """What a method cannot do: an option or a combination no chosen method can honour.

    Refused, never dropped (a result that ignores an asked constraint is not a
    success).  Distinct from bad input, though the command line treats it alike
    (one line, exit code 2): its message says "not supported: ...".
    """

    def __init__(self, field: str | None, value, problem: str, *, file: str | None = None):
        if not problem.startswith("not supported: "):
            problem = "not supported: " + problem
        super().__init__(field, value, problem, file=file)
