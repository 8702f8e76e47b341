"""Core data model (pipeline stage 0): conventions, quaternions, skeletons and forward kinematics,
motions, the DOF table, characters.

What lives here
    :mod:`.conventions` (units, axes, the 15 performer joints), :mod:`.quat` (wxyz, batched),
    :mod:`.skeleton`, :mod:`.motion` (performer and character motions, DOF tables),
    :mod:`.character`, :mod:`.steps` (the designed-step rule), :mod:`.errors` (:class:`InputError`). Struct of arrays, batch axes first.

What it may import
    numpy and the standard library only; no other package of ``creature_puppet`` (every other
    stage imports core).
"""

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
