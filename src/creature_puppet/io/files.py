"""Writing files so that an error never leaves a half-written output, and plain JSON values."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


@contextmanager
def atomic_write(path: str | Path, mode: str = "w") -> Iterator:
    """Open a temporary file beside ``path``; on success it is flushed, given the permissions a
    plain ``open()`` would give, and moved over ``path``; on error it is removed."""
    import tempfile  # here: every reader imports this module, only writers need tempfile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8", "newline": ""})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes the file private (0600)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_write(path, "wb") as f:
        f.write(data)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_write(path, "w") as f:
        f.write(text)


def write_json_atomic(path: str | Path, value: Any, *, indent: int | None = 1) -> None:
    """Write ``value`` as strict JSON (via :func:`plain_json`: NaN and infinities become null),
    atomically; the text is made before the file is opened, so a value that cannot be written
    leaves nothing behind."""
    import json  # here, not at the top: the readers that import this module need no json

    text = json.dumps(plain_json(value), indent=indent, allow_nan=False)
    write_text_atomic(path, text)


def plain_json(value: Any) -> Any:
    """``value`` made of plain JSON values, ready for ``json.dumps(..., allow_nan=False)``.

    Dicts keep their order with keys as ``str``; tuples, lists and numpy arrays become lists;
    numpy scalars become Python numbers or bools; NaN and infinities become None (strict JSON
    has neither: a fold without units of a class, a measure that does not apply). Anything
    else is returned as it is.
    """
    if isinstance(value, dict):
        return {str(k): plain_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain_json(value.tolist())
    if isinstance(value, np.generic):
        return plain_json(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
