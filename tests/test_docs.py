"""The designer documentation stays true to the code."""

import dataclasses
from pathlib import Path

from creature_puppet.config import MappingWeights, Parameters

DOC = Path(__file__).resolve().parents[1] / "docs" / "spec.md"


def test_every_parameter_is_documented_with_its_default():
    text = DOC.read_text()
    for f in dataclasses.fields(Parameters):
        assert f"| `{f.name}` |" in text, f.name
        if f.name == "weights":
            w = MappingWeights()
            shown = ", ".join(f"{g.name} = {getattr(w, g.name)}" for g in dataclasses.fields(MappingWeights))
            assert f"{{{shown}}}" in text
        else:
            default = f.default
            shown = f'"{default}"' if isinstance(default, str) else str(default)
            assert f"| `{f.name}` | {shown} |" in text or f"| `{f.name}` | `{shown}` |" in text, f.name
