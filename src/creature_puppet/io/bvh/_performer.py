"""Reduction of a BVH file to the performer's 15 joints: :class:`PerformerPlan`,
:func:`plan_performer`, :func:`bvh_to_performer`."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ...core.conventions import PERFORMER_JOINTS
from ...core.errors import InputError
from ...core.motion import PerformerMotion
from ...core.skeleton import forward_kinematics
from ...core.validate import check_body
from ..boundary import reader_boundary
from ..jointmap import JointMap, detect_joint_map, get_joint_map
from ._file import BvhFile
from ._parse import read_bvh
from ._units import BvhConversion


@dataclass(frozen=True, eq=False)
class PerformerPlan:
    """How a BVH file reduces to the 15 performer joints (what :func:`bvh_to_performer` does).

    Attributes
    ----------
    joint_map : JointMap — the map used.
    joints : dict of str -> str — performer joint -> BVH joint name, in PERFORMER_JOINTS order.
    indices : ndarray of shape (15,), int64 — BVH joint index of each performer joint.
    conversion : BvhConversion — units and up axis.
    description : str — human-readable account of the choices (several lines).
    """

    joint_map: JointMap
    joints: dict[str, str]
    indices: np.ndarray
    conversion: BvhConversion
    description: str

    def report(self) -> dict:
        """The choices as a JSON-ready dict: ``joint_map`` (name), ``joints`` (performer joint ->
        BVH joint), ``units``, ``scale`` (metres per file unit), ``up`` (the file's up axis) and
        ``description``."""
        return {
            "joint_map": self.joint_map.name,
            "joints": dict(self.joints),
            "units": self.conversion.unit,
            "scale": self.conversion.scale,
            "up": self.conversion.up,
            "description": self.description,
        }

    def apply(self, bvh: BvhFile) -> PerformerMotion:
        """The 15-joint world positions of ``bvh`` (metres, Y up, grounded)."""
        lr, lt = bvh.local_transforms()
        pos = forward_kinematics(bvh.parents, lr, lt)[1][:, self.indices]
        pos = self.conversion.apply_to_points(pos)
        if pos.shape[0] == 0:
            raise InputError("the file has no motion rows", bvh.path)
        with reader_boundary(bvh.path, "BVH file"):
            check_body(pos, bvh.path)
            return PerformerMotion(positions=pos, fps=bvh.fps, name=bvh.name).grounded()


def _as_bvh(source: BvhFile | str | os.PathLike) -> BvhFile:
    return source if isinstance(source, BvhFile) else read_bvh(source)


def plan_performer(
    source: BvhFile | str | os.PathLike,
    *,
    joint_map: JointMap | Mapping | str | os.PathLike | None = None,
    scale: float | None = None,
    up: str | None = None,
) -> PerformerPlan:
    """Choose the joint map, units and up axis that reduce a BVH file to the performer.

    Parameters
    ----------
    source : BvhFile or path
    joint_map : JointMap, mapping, built-in name or .toml/.json path, optional
        Default: :func:`~creature_puppet.io.jointmap.detect_joint_map` on the first frame.
    scale, up : see :meth:`BvhFile.conversion`.
    """
    bvh = _as_bvh(source)
    with reader_boundary(bvh.path, "BVH file"):
        return _plan_performer(bvh, joint_map, scale, up)


def _plan_performer(bvh: BvhFile, joint_map, scale: float | None, up: str | None) -> PerformerPlan:
    try:
        if joint_map is None:
            ref = bvh.global_positions(slice(0, 1))[0] if bvh.n_frames else bvh.rest_positions()
            jm, jm_text = detect_joint_map(bvh.names, bvh.parents, ref)
        else:
            jm = get_joint_map(joint_map)
            jm_text = f"joint map {jm.name!r}" + (f" from {jm.source}" if jm.source else "")
        joints = jm.resolve(bvh.names)
    except InputError as err:
        if err.path is not None:
            raise
        raise InputError(err.message, bvh.path) from None
    conv = bvh.conversion(scale=scale, up=up, joint_map=jm)
    idx = np.array([bvh.names.index(joints[k]) for k in PERFORMER_JOINTS], dtype=np.int64)
    text = f"{bvh.path}: {bvh.n_joints} joints, {bvh.n_frames} frames at {bvh.fps:.5g} fps\n{jm_text}\n{conv.description}"
    if joint_map is not None:
        text += "\n" + ", ".join(f"{k}={joints[k]}" for k in PERFORMER_JOINTS)
    return PerformerPlan(joint_map=jm, joints=joints, indices=idx, conversion=conv, description=text)


def bvh_to_performer(
    source: BvhFile | str | os.PathLike,
    *,
    joint_map: JointMap | Mapping | str | os.PathLike | None = None,
    scale: float | None = None,
    up: str | None = None,
) -> PerformerMotion:
    """A BVH file as the performer's 15 joints.

    Parameters
    ----------
    source : BvhFile or path
    joint_map, scale, up : see :func:`plan_performer` (whose :class:`PerformerPlan` also says,
        with :meth:`PerformerPlan.report`, what was chosen: the command line's ``info`` uses it).

    Returns
    -------
    PerformerMotion
        positions of shape (n_frames, 15, 3): world positions in metres, Y up, grounded
        (:meth:`PerformerMotion.grounded`); fps and name from the file.
    """
    bvh = _as_bvh(source)
    return plan_performer(bvh, joint_map=joint_map, scale=scale, up=up).apply(bvh)
