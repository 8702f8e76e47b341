"""What the design stages read: a puppet spec with the character and the clips it names loaded.

Pure data (arrays and the core dataclasses); loading it from files is
:func:`creature_puppet.io.assets.load_design_data`, and with the embedded ``demo:`` assets
:func:`creature_puppet.assets.load_design_data`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .core.character import Character
from .core.key_poses import KeyPoseData
from .core.motion import CharacterMotion, DofTable, PerformerMotion

if TYPE_CHECKING:
    from .config import CyclicPair, PuppetSpec

__all__ = ["DesignData"]


@dataclass(frozen=True, eq=False)
class DesignData:
    """A spec with everything it names loaded, at the spec's internal rate.

    Attributes
    ----------
    spec : PuppetSpec
    character : Character
    table : DofTable — DOFs with ranges (from the range animations, plus the margin).
    range_dofs : ndarray of shape (n_frames, n_dofs) — the character's range-of-motion data
        (the range animations and the cyclic ones).
    cyclic : tuple of (CyclicPair, CharacterMotion, PerformerMotion)
    performer_range : tuple of PerformerMotion — the performer's range-of-motion clips.
    non_cyclic : tuple of PerformerMotion — clips of the background class.
    key_poses : tuple of KeyPoseData — the key-pose correspondences, the rest pair first.
    """

    spec: PuppetSpec
    character: Character
    table: DofTable
    range_dofs: np.ndarray
    cyclic: tuple[tuple[CyclicPair, CharacterMotion, PerformerMotion], ...]
    performer_range: tuple[PerformerMotion, ...]
    non_cyclic: tuple[PerformerMotion, ...]
    key_poses: tuple[KeyPoseData, ...] = ()
