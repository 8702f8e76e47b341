"""Embedded demo assets generated in code (no downloaded files): a procedural four-legged
creature with a skin and known gaits, and a procedural 15-joint performer with labelled motions.

>>> from creature_puppet.demo import demo_character, demo_gaits, demo_performer
>>> creature = demo_character()                 # walk, gallop, range_of_motion at 30 fps
>>> demo_gaits()["walk"].duty_factor
0.7
>>> performer = demo_performer()               # the default script, labels per frame

What lives here
    :mod:`.creature` (the creature, its gaits), :mod:`.performer` (the performer script),
    ``demo.toml`` (the spec ``creature-puppet demo`` trains, :data:`DEMO_SPEC`).

What it may import
    numpy and :mod:`creature_puppet.core` only: the demo is data for the stages above (the
    spec loader, train, the tests and the ``demo`` command); it imports none of them.
"""

from pathlib import Path

#: The puppet spec of the demo creature and performer (``creature-puppet train`` reads it).
DEMO_SPEC = Path(__file__).resolve().parent / "demo.toml"

from .creature import (  # noqa: E402
    CREATURE_NAME,
    FOOT_CONTACT_HEIGHT_M,
    FOOTFALL_LABELS,
    GaitFacts,
    demo_character,
    demo_gaits,
)
from .performer import (  # noqa: E402
    DEFAULT_SCRIPT,
    PERFORMER_LABELS,
    RUN_STEPS_PER_S,
    WALK_STEPS_PER_S,
    ankle_height,
    demo_performer,
    demo_performer_clip,
)

__all__ = [
    "CREATURE_NAME",
    "DEMO_SPEC",
    "DEFAULT_SCRIPT",
    "FOOTFALL_LABELS",
    "FOOT_CONTACT_HEIGHT_M",
    "PERFORMER_LABELS",
    "RUN_STEPS_PER_S",
    "WALK_STEPS_PER_S",
    "GaitFacts",
    "ankle_height",
    "demo_character",
    "demo_gaits",
    "demo_performer",
    "demo_performer_clip",
]
