"""Core data model (pipeline stage 0): conventions, quaternions, floor-plane geometry, the
performer calibration, skeletons and forward kinematics, motions and their resampling, the DOF
table, characters.

What lives here
    :mod:`.conventions` (units, axes, the 15 performer joints, ``NON_CYCLIC``), :mod:`.quat`
    (wxyz, batched), :mod:`.geometry` (heading, rotation about +Y, the facing frame),
    :mod:`.calibration` (:class:`PerformerCalibration`: the performer's height, scale and floor
    origin, computed one way), :mod:`.skeleton`, :mod:`.motion` (performer and character
    motions, DOF tables, resampling), :mod:`.character`, :mod:`.steps` (the designed-step
    rule), :mod:`.key_poses` (key-pose correspondences as DOF rows), :mod:`.stats` (median and
    percentile without numpy.ma, for the start-up path), :mod:`.validate` (the caps on input,
    the checks and flag types that enforce them),
    :mod:`.errors` (:class:`InputError`). Struct of arrays, batch axes first.

What it may import
    numpy and the standard library only; no other package of ``creature_puppet`` (every other
    stage imports core).
"""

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
