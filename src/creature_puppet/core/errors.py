"""The one exception type that bad input raises, so the command line can report it in one line."""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Malformed or unsupported input: names the file (and line or field) and what is wrong.

    ``str(err)`` reads ``FILE:LINE: message`` (or ``FILE: message``), as compilers print.
    """

    def __init__(self, message: str, path: str | Path | None = None, line: int | None = None, field: str | None = None):
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.field = field
        where = ""
        if self.path is not None:
            where = self.path + (f":{line}" if line is not None else "")
        if field is not None:
            where = f"{where}: {field}" if where else field
        super().__init__(f"{where}: {message}" if where else message)
