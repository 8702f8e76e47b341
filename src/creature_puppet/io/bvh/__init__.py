"""BVH (Biovision hierarchy) files: a numpy reader and writer, conversion to metres and Y up,
and reduction to the performer's 15 joints.

How a file is read
------------------
* A joint's rotation is the product of its rotation channels in the order they are listed,
  intrinsic: ``CHANNELS 3 Zrotation Yrotation Xrotation`` gives ``Rz(a) Ry(b) Rx(c)``
  (:func:`creature_puppet.core.quat.from_euler` with order ``"zyx"``). Any order, any subset.
* A **root** joint's position channels are added to its OFFSET (the Biovision rule; the iClone
  CMU files rely on it: ``OFFSET 0 105 0`` plus channel values near 0 put the ankles 6 cm above
  the floor, replacing would put them 1 m below it). Blender's importer replaces instead, so
  :func:`write_bvh` writes root OFFSETs as zero by default, which both rules read alike.
* A **non-root** joint's position channels replace its OFFSET component by component (the
  Bandai files carry 6 channels on every joint, whose position values equal the OFFSET to
  1e-5 cm; Blender does the same); a component without a channel keeps the OFFSET.
* End Sites are kept (:attr:`BvhFile.end_site_parents`, :attr:`BvhFile.end_site_offsets`), so
  read -> :func:`write_bvh` -> read is lossless.
* Malformed files raise :class:`~creature_puppet.core.errors.InputError` naming the file and line.

Units and up axis
-----------------
:meth:`BvhFile.conversion` finds how file coordinates become metres, Y up, unless ``scale=``
(metres per file unit) and ``up=`` (the file's up axis: ``"y"``, ``"z"``, ``"-z"``, ...) are given.
The unit is the one of :data:`UNIT_FACTORS` that gives the humanoid a human size (the bone chain
foot-knee-hip-torso-neck-head, see :data:`HUMAN_CHAIN_M`); the up axis is the world axis along
which the head lies above the feet in forward kinematics. The conversion rotates the whole
skeleton (offsets, every local rotation by conjugation, root translations), so the converted rest
pose is Y up too.

Reduction to the performer
--------------------------
:func:`bvh_to_performer` picks the joints with a joint map (:mod:`creature_puppet.io.jointmap`)
and returns world positions of the 15 joints in metres, Y up, grounded.
:func:`performer_to_bvh` goes the other way: a rotational 15-joint skeleton that reproduces the
positions.

Modules: ``_units`` (:class:`BvhConversion`, unit and up detection), ``_file``
(:class:`BvhFile`), ``_parse`` (:func:`read_bvh`, :func:`parse_bvh`), ``_write``
(:func:`write_bvh`, :func:`bake_scales`), ``_performer`` (:func:`plan_performer`, :func:`bvh_to_performer`),
``_rig`` (:func:`performer_to_bvh`, :func:`write_performer_bvh`).

What it may import: numpy, the standard library, :mod:`creature_puppet.core`,
:mod:`creature_puppet.io.jointmap` and :mod:`creature_puppet.io.files` (atomic writes); nothing
else of io (the performer file formats of :mod:`creature_puppet.io.performer` import this
package, not the other way round).
"""

from ._file import CHANNEL_NAMES, BvhFile
from ._parse import parse_bvh, read_bvh
from ._performer import PerformerPlan, bvh_to_performer, plan_performer
from ._rig import PERFORMER_BVH_ORDER, performer_to_bvh, write_performer_bvh
from ._units import HUMAN_CHAIN_M, UNIT_FACTORS, UP_AXES, BvhConversion
from ._write import bake_scales, write_bvh

__all__ = [
    "CHANNEL_NAMES",
    "HUMAN_CHAIN_M",
    "PERFORMER_BVH_ORDER",
    "UNIT_FACTORS",
    "UP_AXES",
    "BvhConversion",
    "BvhFile",
    "PerformerPlan",
    "bake_scales",
    "bvh_to_performer",
    "parse_bvh",
    "performer_to_bvh",
    "plan_performer",
    "read_bvh",
    "write_bvh",
    "write_performer_bvh",
]
