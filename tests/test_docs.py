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


def test_init_doc_tables_are_what_tag_agreement_gives(data_root):
    """docs/init.md: each creature's leave-one-out table and its summary row, as measured now."""
    from creature_puppet.assets import load_character
    from creature_puppet.io.spec import load_spec
    from creature_puppet.mapping.tag_agreement import format_tag_agreement, tag_agreement

    text = (DOC.parent / "init.md").read_text()
    examples = DOC.parents[1] / "examples"
    for name in ["fox", "wolf", "horse", "velociraptor", "robot"]:
        spec = load_spec(examples / f"{name}.toml")
        rows = tag_agreement(load_character(spec.character, data_root).skeleton, spec.tags)
        assert format_tag_agreement(rows) in text, name
        ok = sum(r.agrees for r in rows)
        assert f"| {name} | {len(rows)} | {ok} ({100 * ok / len(rows):.0f} %) |" in text, name
