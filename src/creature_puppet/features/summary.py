"""The pose-feature layout as text: columns per feature family (``creature-puppet features``)."""

from __future__ import annotations

from .pose import PoseFeatureSpec

__all__ = ["feature_families", "format_feature_families"]


def feature_families(spec: PoseFeatureSpec) -> dict[str, int]:
    """Columns per feature family, in column order: the name before ``(`` (e.g. a relation between
    two markers), otherwise the part after the marker (``head.pos.x`` -> ``pos``)."""
    families: dict[str, int] = {}
    for name in spec.names:
        fam = name.split("(")[0] if "(" in name else name.split(".")[1]
        families[fam] = families.get(fam, 0) + 1
    return families


def format_feature_families(spec: PoseFeatureSpec, n_features: int) -> str:
    """``n_features = 15 markers x marker_width`` and one indented line per family with its count."""
    lines = [f"{n_features} features = 15 markers x {spec.marker_width}"]
    lines += [f"  {fam:<14} {n:5d}" for fam, n in feature_families(spec).items()]
    return "\n".join(lines)
