"""creature-puppet: online motion puppetry for non-human characters.

A performer's live body motion drives a non-human 3-D character in real time while the
character keeps its own way of moving (Seol et al. 2013 and the 2014 thesis "Online Motion
Puppetry for Non-human Characters"). Arrays are numpy, metres and radians, Y up,
quaternions wxyz; see :mod:`creature_puppet.core.conventions`.
"""

from .core import (
    Character,
    CharacterMotion,
    DofTable,
    InputError,
    PerformerMotion,
    SkeletalAnimation,
    Skeleton,
    SkinnedMesh,
)

__version__ = "0.1.0"

__all__ = [
    "Character",
    "CharacterMotion",
    "DofTable",
    "InputError",
    "PerformerMotion",
    "SkeletalAnimation",
    "Skeleton",
    "SkinnedMesh",
    "__version__",
]
