"""The puppetry phase: the live runtime that turns performer frames into creature poses.

:mod:`.stages` holds the stages of one tick (performer input, pose source, recogniser, graph
player, compositor, root motion), :mod:`.puppeteer` the :class:`Puppeteer` that composes them
and the recorded-performance helpers. May import ``core``, ``features``, ``mapping``,
``classify`` and ``graph``; never ``io``, ``outputs`` or ``evaluation``.
"""

from ..core.conventions import NON_CYCLIC
from .puppeteer import Performance, Puppeteer, PuppetState, apply_root_motion, drive, run_performance
from .stages import (
    Compositor,
    ConstantPose,
    GraphPlayer,
    PerformerInput,
    PoseSource,
    PoseStage,
    Recogniser,
    RootMotion,
    UnitRecogniser,
)

__all__ = [
    "NON_CYCLIC",
    "Compositor",
    "ConstantPose",
    "GraphPlayer",
    "Performance",
    "PerformerInput",
    "PoseSource",
    "PoseStage",
    "PuppetState",
    "Puppeteer",
    "Recogniser",
    "RootMotion",
    "UnitRecogniser",
    "apply_root_motion",
    "drive",
    "run_performance",
]
