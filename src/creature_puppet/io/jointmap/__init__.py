"""Joint maps: which joint of a source skeleton (BVH, ...) stands for each of the 15 performer
joints (``conventions.PERFORMER_JOINTS``).

A :class:`JointMap` lists, per performer joint, candidate source names in order of preference.
Built-in maps (:data:`BUILTIN_JOINT_MAPS`) cover the shared data (``cmu_ccbase``: the iClone
CC_Base CMU conversion; ``bandai``: the Bandai-Namco research set), the CGSpeed/MotionBuilder CMU
release (``cgspeed``), Mixamo (``mixamo``, any ``prefix:`` namespace stripped) and our own
performer BVH files (``openni``). :func:`detect_joint_map` picks the built-in map whose joints
all exist, or else finds the joints of an unknown humanoid from name patterns and the hierarchy.
User maps are TOML or JSON files ``{head = "Head", neck = "Neck", ...}`` (:func:`load_joint_map`).

This module is pure: names, parent indices and positions in, a map out; no file formats
besides the user map file.

Modules: ``_map`` (:class:`JointMap`, built-in and user maps), ``_detect`` (detection).

What it may import: numpy, the standard library (``tomllib``, ``json`` for user maps) and
:mod:`creature_puppet.core`; no file format of io (the BVH reader imports this package).
"""

from ._detect import DETECTION_ORDER, TORSO_FRACTION, detect_joint_map, find_humanoid_joints
from ._map import BUILTIN_JOINT_MAPS, JointMap, get_joint_map, load_joint_map

__all__ = [
    "BUILTIN_JOINT_MAPS",
    "DETECTION_ORDER",
    "TORSO_FRACTION",
    "JointMap",
    "detect_joint_map",
    "find_humanoid_joints",
    "get_joint_map",
    "load_joint_map",
]
