"""Core data model: conventions, quaternions, floor-plane geometry (heading, rotation about +Y),
the performer calibration, skeletons and FK, motions and their resampling, characters (numpy only;
imports nothing else of the package)."""

from . import geometry, quat
from .calibration import PerformerCalibration
from .character import Character, SkinnedMesh
from .conventions import (
    DEFAULT_FPS,
    END_EFFECTORS,
    LIMB_SEGMENTS,
    N_PERFORMER_JOINTS,
    NON_CYCLIC,
    PERFORMER_INDEX,
    PERFORMER_JOINTS,
    PERFORMER_PARENTS,
    REFERENCE_HEIGHT_M,
)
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
    "NON_CYCLIC",
    "PERFORMER_INDEX",
    "PERFORMER_JOINTS",
    "PERFORMER_PARENTS",
    "REFERENCE_HEIGHT_M",
    "Character",
    "CharacterMotion",
    "DofTable",
    "InputError",
    "PerformerCalibration",
    "PerformerMotion",
    "SkeletalAnimation",
    "Skeleton",
    "SkinnedMesh",
    "dofs_from_local",
    "forward_kinematics",
    "geometry",
    "global_matrices",
    "local_from_dofs",
    "quat",
]
