"""Reading a puppet spec file: the TOML text read through the reader boundary (size cap,
strict UTF-8) and checked into a :class:`~creature_puppet.config.PuppetSpec` by
:func:`~creature_puppet.config.parse_spec` (which names the key of every bad value)."""

from __future__ import annotations

import tomllib
from pathlib import Path

from ..config import PuppetSpec, parse_spec
from ..core.errors import InputError
from ..core.validate import MAX_TEXT_BYTES
from .boundary import read_text

__all__ = ["load_spec"]


def load_spec(path: str | Path) -> PuppetSpec:
    """Read and validate a puppet spec TOML file."""
    path = Path(path)
    if not path.is_file():
        raise InputError("no such file", path)
    text = read_text(path, cap=min(MAX_TEXT_BYTES, 16 * 2**20), what="spec")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:  # the message says the line and column
        raise InputError(f"not valid TOML: {e}", path) from None
    except RecursionError:
        raise InputError("not valid TOML: nested too deeply", path) from None
    return parse_spec(doc, path)
