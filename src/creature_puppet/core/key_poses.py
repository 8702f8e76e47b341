"""Key-pose correspondences as data: performer frames paired with character poses.

A designer pairs a few performer poses with character poses ("arms up" <-> "robot arms up"),
beyond the thesis, as Rhodin et al. 2014 do; the design stages use them as extra rows of the
pose mapping's fit and of its range terms. :func:`aim_pose` builds a character pose by turning
joints so that their bones point along given directions (the ``aim`` and ``follow`` tables of a
spec's ``[[key_poses]]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import quat
from .motion import DofTable, PerformerMotion, local_from_dofs, unwrap_rotvec
from .skeleton import Skeleton

__all__ = ["KeyPoseData", "aim_pose", "aim_track", "bone_child", "facing_rotation"]


@dataclass(frozen=True, eq=False)
class KeyPoseData:
    """One loaded key pose.

    Attributes
    ----------
    name : str
    performer : PerformerMotion — the whole clip at the internal rate (features need its
        neighbouring frames).
    frames : ndarray of shape (n,), int — the paired frames of ``performer``.
    dofs : ndarray of shape (n, n_dofs) — the character pose paired with each frame.
    weight : float — the pose's weight, shared by its frames.
    implicit : bool — the rest pair the design adds by itself.
    sets : ndarray of shape (n_dofs,), bool, or None — the DOFs the pose sets (None: every DOF);
        the others (the spec's ``free`` joints) are left to the rest of the design.
    """

    name: str
    performer: PerformerMotion
    frames: np.ndarray
    dofs: np.ndarray
    weight: float = 1.0
    implicit: bool = False
    sets: np.ndarray | None = None


def bone_child(skeleton: Skeleton, joint: int) -> int:
    """The child a joint's bone points at: the one with the most descendants (the first on
    ties); -1 for a leaf."""
    kids = [int(c) for c in skeleton.children(joint)]
    if not kids:
        return -1
    n_desc = [sum(1 for k in range(skeleton.n_joints) if c in skeleton.ancestors(k)) for c in kids]
    return kids[int(np.argmax(n_desc))]


def _chain_world(skeleton: Skeleton, lr: np.ndarray, lt: np.ndarray, joint: int) -> tuple[np.ndarray, np.ndarray]:
    """World rotation (n, 4) and position (n, 3) of ``joint`` from local transforms (n, n_joints, 4 / 3),
    composing only its ancestors (the skeleton's rest scales are taken as 1)."""
    chain = skeleton.ancestors(joint)[::-1] + [joint]
    q = lr[:, chain[0]]
    t = lt[:, chain[0]]
    for k in chain[1:]:
        t = t + quat.rotate(q, lt[:, k])
        q = quat.mul(q, lr[:, k])
    return q, t


def facing_rotation(heading: float) -> np.ndarray:
    """Quaternion (4,) turning a facing-frame direction (+Z forward) into the world, for a body
    facing ``heading`` radians about +Y."""
    return quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.asarray(heading, dtype=float))


def aim_pose(skeleton: Skeleton, table: DofTable, base: np.ndarray, aims: dict[int, np.ndarray],
             heading: float = 0.0, children: dict[int, int] | None = None) -> np.ndarray:
    """Poses from ``base`` with each joint in ``aims`` turned (shortest arc) so that its bone
    (joint -> :func:`bone_child`) points along the facing-frame direction given; the facing frame
    is turned by ``heading`` about +Y. Parents are aimed before their children. Joints without
    rotation DOFs in ``table`` or without a child are left as they are.

    Parameters
    ----------
    base : ndarray of shape (n_dofs,) or (n, n_dofs)
    aims : dict of joint index -> ndarray of shape (3,) or (n, 3)
    children : the :func:`bone_child` of each aimed joint, if known

    Returns
    -------
    ndarray of the shape of ``base`` broadcast with the aims: (n_dofs,) or (n, n_dofs).
    """
    base = np.asarray(base, dtype=float)
    n = max([base.shape[0] if base.ndim == 2 else 1] + [np.atleast_2d(v).shape[0] for v in aims.values()])
    dofs = np.array(np.broadcast_to(np.atleast_2d(base), (n, table.n_dofs)))
    rot_of = {int(j) for j, t in zip(table.joints, table.is_translation, strict=True) if not t}
    face = facing_rotation(heading)
    children = children or {j: bone_child(skeleton, j) for j in aims}
    for j in sorted(aims, key=lambda j: len(skeleton.ancestors(j))):
        c = children[j]
        if c < 0 or j not in rot_of:
            continue
        target = quat.rotate(face, np.broadcast_to(np.asarray(aims[j], dtype=float), (n, 3)))
        lr, lt = local_from_dofs(skeleton, table, dofs)
        p = skeleton.parents[j]
        wparent, _ = _chain_world(skeleton, lr, lt, p) if p >= 0 else (quat.identity((n,)), None)
        wj, pj = _chain_world(skeleton, lr, lt, j)
        d = quat.rotate(wj, lt[:, c])  # the bone, joint -> child, in the world
        ok = (np.linalg.norm(d, axis=1) > 1e-12) & (np.linalg.norm(target, axis=1) > 1e-12)
        delta = quat.between(d, target)
        # new world rotation delta * W_j, as a local rotation: W_p^-1 delta W_p L_j
        lr = lr.copy()
        lr[:, j] = quat.normalize(quat.mul(quat.mul(quat.conjugate(wparent), quat.mul(delta, wparent)), lr[:, j]))
        rel = quat.mul(quat.conjugate(skeleton.rest_rotations[j]), lr[:, j])
        rv = quat.to_rotvec(rel)
        sel = np.flatnonzero((table.joints == j) & ~table.is_translation)
        new = rv[:, table.components[sel]]
        dofs[:, sel] = np.where(ok[:, None], new, dofs[:, sel])
    return dofs[0] if base.ndim == 1 and n == 1 and all(np.ndim(v) == 1 for v in aims.values()) else dofs


def aim_track(skeleton: Skeleton, table: DofTable, base: np.ndarray, aims: dict[int, np.ndarray],
              heading: float = 0.0) -> np.ndarray:
    """Poses (n, n_dofs) for a sequence of aims (each (n, 3), the frames of one clip in order):
    the first frame aimed from ``base`` (n_dofs,), every later frame from the one before, as
    :func:`aim_pose` does one pose. The limb is carried along the performer's path, so its
    twist is the one a continuous motion gives (and no frame's shortest arc is the degenerate
    half turn the jump from rest could need); rotation vectors are unwrapped along the frames.
    """
    n = max(np.atleast_2d(v).shape[0] for v in aims.values()) if aims else 1
    out = np.empty((n, table.n_dofs))
    prev = np.asarray(base, dtype=float)
    children = {j: bone_child(skeleton, j) for j in aims}
    seq = {j: np.atleast_2d(np.asarray(v, dtype=float)) for j, v in aims.items()}
    for t in range(n):
        prev = aim_pose(skeleton, table, prev, {j: v[min(t, v.shape[0] - 1)] for j, v in seq.items()}, heading,
                        children)
        out[t] = prev
    rot = np.flatnonzero(~table.is_translation)
    joints = np.unique(table.joints[rot])
    for j in joints:
        sel = rot[table.joints[rot] == j]
        if sel.size == 3:
            out[:, sel[np.argsort(table.components[sel])]] = unwrap_rotvec(out[:, sel[np.argsort(table.components[sel])]])
    return out
