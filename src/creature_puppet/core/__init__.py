"""Core data model: conventions, quaternions, skeletons and FK, motions, characters, and the
loaded design data of a spec (numpy only); :mod:`~creature_puppet.core.validate` holds the caps
on input and the checks and flag types that enforce them."""

from . import quat
from .character import Character, SkinnedMesh
from .conventions import (
    DEFAULT_FPS,
    END_EFFECTORS,
    LIMB_SEGMENTS,
    N_PERFORMER_JOINTS,
    PERFORMER_INDEX,
    PERFORMER_JOINTS,
    PERFORMER_PARENTS,
    REFERENCE_HEIGHT_M,
)
from .design import DesignData
from .errors import InputError
from .motion import (
    CharacterMotion,
    DofTable,
    PerformerMotion,
    SkeletalAnimation,
    dofs_from_local,
    local_from_dofs,
)
from .skeleton import Skeleton, forward_kinematics, global_matrices

__all__ = [
    "DEFAULT_FPS",
    "END_EFFECTORS",
    "LIMB_SEGMENTS",
    "N_PERFORMER_JOINTS",
    "PERFORMER_INDEX",
    "PERFORMER_JOINTS",
    "PERFORMER_PARENTS",
    "REFERENCE_HEIGHT_M",
    "Character",
    "CharacterMotion",
    "DesignData",
    "DofTable",
    "InputError",
    "PerformerMotion",
    "SkeletalAnimation",
    "Skeleton",
    "SkinnedMesh",
    "dofs_from_local",
    "forward_kinematics",
    "global_matrices",
    "local_from_dofs",
    "quat",
]
