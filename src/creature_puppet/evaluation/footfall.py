"""Footfall analysis for the evaluation: the feet, stance flags and Hildebrand's measures.

One implementation serves the design and the evaluation: it lives in
:mod:`creature_puppet.features.gait` (the stance rules are in its docstring); this module
re-exports the names the evaluation uses.
"""

from __future__ import annotations

from ..features.gait import Footfall, body_size, footfall_pattern, pattern_errors, select_feet, stance_flags

__all__ = [
    "Footfall",
    "body_size",
    "footfall_pattern",
    "pattern_errors",
    "select_feet",
    "stance_flags",
]
