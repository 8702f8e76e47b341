"""The puppetry phase (pipeline stage 3): the live runtime that turns performer frames into
creature poses, tick by tick.

What lives here
    :mod:`.stages` (the stages of one tick: performer input, pose source, recogniser, graph
    player, compositor, root motion), :mod:`.puppeteer` (:class:`Puppeteer`, which composes
    them, :class:`PuppetState`, :func:`run_performance`, :func:`drive`), :mod:`.summary` (a
    performance as one line of text).

What it may import
    numpy, threadpoolctl and the stages below it: :mod:`creature_puppet.core`, ``features``,
    ``mapping``, ``classify``, ``graph`` (and ``config``). It takes a loaded model; not io,
    outputs, evaluation, cli or any plotting package.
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
