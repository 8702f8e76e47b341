"""Gait analysis of a character's motion: which joints are its feet, when each foot is in
stance (contact), the body speed a cycle implies, and Hildebrand's measures (duty factor and
the phase offset of each foot's touchdown relative to a reference foot).

Positions are world joint positions (n_frames, n_joints, 3) in the character's own units; the
character faces +Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.character import Character
from ..core.skeleton import Skeleton, joint_chains


def contact_joints(skeleton: Skeleton, positions: np.ndarray, *, height_fraction: float = 0.12,
                   motion_fraction: float = 0.02) -> np.ndarray:
    """The feet: in every joint chain that reaches the ground, its lowest moving joint (by mean
    height).

    A chain reaches the ground when one of its joints that moves (its position spans more than
    ``motion_fraction`` of the body's size relative to the root) comes within ``height_fraction``
    of the body's height above the lowest point of all.

    Returns
    -------
    ndarray of int — joint indices, ordered by chain.
    """
    p = np.asarray(positions, dtype=float)
    h = p[..., 1]
    size = max(float(np.ptp(p.reshape(-1, 3), axis=0).max()), 1e-9)
    rel = p - p[:, :1]
    moves = np.ptp(rel, axis=0).max(axis=1) > motion_fraction * size
    lowest = h[:, moves].min() if moves.any() else h.min()
    height = max(float(np.ptp(h)), 1e-9)
    feet = []
    for chain in joint_chains(skeleton.parents):
        c = np.asarray(chain)
        c = c[moves[c]]
        if c.size == 0:
            continue
        near = c[h[:, c].min(axis=0) <= lowest + height_fraction * height]
        if near.size:
            feet.append(int(near[np.argmin(h[:, near].mean(axis=0))]))
    return np.array(feet, dtype=np.int64)


def body_size(character: Character) -> float:
    """The character's height: vertical extent of its rest-pose joints (its own units)."""
    p = character.skeleton.rest_global_positions()
    return max(float(np.ptp(p[:, 1])), 1e-9)


def _skinned(character: Character) -> np.ndarray:
    out = np.zeros(character.skeleton.n_joints, dtype=bool)
    for m in character.meshes:
        out[np.unique(m.joints[m.weights > 0])] = True
    return out


def select_feet(character: Character, positions: np.ndarray, *, rest_height_fraction: float = 0.15) -> np.ndarray:
    """The feet: :func:`contact_joints` of a designed locomotion cycle, keeping the
    joints that carry skin (when the character has a mesh: IK pole targets and helper bones are
    dropped) and stand within ``rest_height_fraction`` of the body height above the ground in the
    rest pose (RobotExpressive's swinging finger tips reach near the ground in its walk).

    Parameters
    ----------
    positions : ndarray of shape (n_frames, n_joints, 3) — the cycle's world joint positions.

    Returns
    -------
    ndarray of shape (n_feet,), int64 — joint indices, in ``contact_joints`` order (the first is
    the reference foot of the phase offsets).
    """
    feet = contact_joints(character.skeleton, positions)
    keep = np.ones(feet.size, dtype=bool)
    if character.meshes:
        keep &= _skinned(character)[feet]
    rest = character.skeleton.rest_global_positions()[:, 1]
    keep &= rest[feet] - rest.min() <= rest_height_fraction * body_size(character)
    return feet[keep] if keep.any() else feet


def _velocity(x: np.ndarray, fps: float, cyclic: bool) -> np.ndarray:
    if x.shape[0] < 2:
        return np.zeros_like(x)
    if cyclic:
        return (np.roll(x, -1, axis=0) - np.roll(x, 1, axis=0)) * (0.5 * fps)
    return np.gradient(x, axis=0) * fps


def _debounce(col: np.ndarray, min_frames: int, cyclic: bool) -> np.ndarray:
    """Flip runs shorter than ``min_frames`` (a stream's first and last runs are kept)."""
    col = np.asarray(col, dtype=bool).copy()
    n = col.size
    if n == 0 or col.all() or not col.any() or min_frames <= 1:
        return col
    for _ in range(n):
        shift = int(np.flatnonzero(col != np.roll(col, 1))[0]) if cyclic else 0
        c = np.roll(col, -shift)
        edges = np.flatnonzero(c[1:] != c[:-1]) + 1
        starts = np.concatenate([[0], edges])
        stops = np.concatenate([edges, [n]])
        short = [(a, b) for a, b in zip(starts, stops, strict=True)
                 if b - a < min_frames and (cyclic or (a > 0 and b < n))]
        if not short:
            break
        a, b = min(short, key=lambda r: r[1] - r[0])  # the shortest first, then look again
        c[a:b] = ~c[a]
        col = np.roll(c, shift)
        if col.all() or not col.any():
            break
    return col


def stance_flags(
    positions: np.ndarray,
    fps: float,
    *,
    size: float,
    cyclic: bool = False,
    plateau: float = 0.03,
    near: float = 0.35,
    backward: float = 0.5,
    forward: float = 0.25,
    min_frames: int = 2,
) -> np.ndarray:
    """Planted (True) or swinging, per frame and foot (the rules: see :mod:`creature_puppet.evaluation.footfall`).

    Parameters
    ----------
    positions : ndarray of shape (n_frames, n_feet, 3) — the feet in the character's own frame
        (forward kinematics of its DOFs, without the world travel and facing).
    fps : frames per second.
    size : the character's size (:func:`body_size`), for the floors of the scales.
    cyclic : the frames are one cycle (velocities and short runs wrap around).
    plateau, near : height thresholds, fractions of the foot's own height range.
    backward : a near-ground foot is planted when it moves backward at this fraction of its stance speed.
    forward : a plateau foot is planted unless it moves forward faster than this fraction of its swing peak.
    min_frames : shortest stance or swing run kept.

    Returns
    -------
    ndarray of shape (n_frames, n_feet), bool
    """
    p = np.asarray(positions, dtype=float)
    if p.ndim != 3 or p.shape[2] != 3:
        raise ValueError(f"positions: expected shape (n_frames, n_feet, 3), got {p.shape}")
    n, n_feet, _ = p.shape
    if n == 0 or n_feet == 0:
        return np.zeros((n, n_feet), dtype=bool)
    h = p[..., 1]
    lo = np.percentile(h, 2, axis=0)
    span = np.maximum(np.percentile(h, 98, axis=0) - lo, 0.03 * size)
    hn = (h - lo) / span
    v = _velocity(p[..., 2], fps, cyclic)
    peak = np.maximum(np.percentile(v, 95, axis=0), 0.5 * size)
    low = hn <= near
    back = low & (v < 0)
    stance_speed = np.array([np.median(-v[back[:, f], f]) if back[:, f].any() else 0.0 for f in range(n_feet)])
    stance_speed = np.maximum(stance_speed, 0.05 * size)
    planted = ((hn <= plateau) & (v <= forward * peak)) | (low & (v <= -backward * stance_speed))
    return np.stack([_debounce(planted[:, f], min_frames, cyclic) for f in range(n_feet)], axis=1)


def foot_contacts(positions: np.ndarray, feet: np.ndarray, fps: float, *, height_tol: float = 0.08,
                  speed_tol: float = 0.5, root: np.ndarray | None = None) -> np.ndarray:
    """Stance (True) or swing per frame and foot, shape (n_frames, n_feet).

    A foot is in stance when it is within ``height_tol`` of its own height range above its
    lowest point and its horizontal speed relative to the body moving at the cycle's speed is
    below ``speed_tol`` of its peak speed. ``root`` (n_frames, 3) is a body point whose
    horizontal motion is removed first (optional).
    """
    p = np.asarray(positions, dtype=float)[:, feet]
    h = p[..., 1]
    lo = h.min(axis=0)
    span = np.maximum(np.ptp(h, axis=0), 1e-9)
    low = h <= lo + height_tol * span
    horiz = p[..., [0, 2]]
    if root is not None:
        horiz = horiz - np.asarray(root, dtype=float)[:, None, [0, 2]]
    v = np.gradient(horiz, axis=0) * fps
    # in the body frame a planted foot moves backward at the body speed: remove that drift
    drift = np.nanmedian(np.where(low[..., None], v, np.nan).reshape(-1, 2), axis=0) if low.any() else np.zeros(2)
    drift = np.nan_to_num(drift)
    rel = np.linalg.norm(v - drift, axis=-1)
    peak = np.maximum(np.percentile(rel, 95, axis=0), 1e-9)
    return low & (rel <= speed_tol * peak)


def body_speed(positions: np.ndarray, feet: np.ndarray, fps: float, *, root: int = 0,
               size: float | None = None) -> float:
    """Forward (+Z) body speed that a cycle implies, units/s: the root's own forward speed plus
    the mean speed at which the planted feet (:func:`stance_flags`) move backward relative to it
    (zero for a cycle whose feet stay put while the root travels).

    Parameters
    ----------
    positions : ndarray of shape (n_frames, n_joints, 3) — one cycle's world joint positions.
    size : the body's height (default: the vertical extent of ``positions``).
    """
    p = np.asarray(positions, dtype=float)
    feet = np.asarray(feet, dtype=np.int64)
    size = float(np.ptp(p[..., 1])) if size is None else float(size)
    v_root = float(np.mean(np.gradient(p[:, root, 2]) * fps)) if p.shape[0] > 1 else 0.0
    rel = p[:, feet] - p[:, root : root + 1] * np.array([1.0, 0.0, 1.0])
    planted = stance_flags(rel, fps, size=max(size, 1e-9), cyclic=True)
    if not planted.any():
        return v_root
    v = (np.roll(rel[..., 2], -1, axis=0) - np.roll(rel[..., 2], 1, axis=0)) * (0.5 * fps)
    # the mean over the stance without its touchdown and lift-off frames (slower than the
    # stance); a cycle whose feet rest for half of it (Velociraptor_Walk holds still after 1.17
    # of its 2.42 s) so travels at its average speed, not at 0 as a median would give
    inner = planted & np.roll(planted, 1, axis=0) & np.roll(planted, -1, axis=0)
    use = inner if inner.any() else planted
    return v_root + float(np.mean(-v[use]))


@dataclass(frozen=True)
class GaitPattern:
    """Hildebrand's measures of a cyclic motion.

    Attributes
    ----------
    duty_factor : ndarray of shape (n_feet,) — fraction of the cycle each foot is in stance.
    phase_offset : ndarray of shape (n_feet,) — touchdown of each foot after the reference
        foot's, as a fraction of the cycle in [0, 1); the reference foot's is 0.
    period_frames : float
    """

    duty_factor: np.ndarray
    phase_offset: np.ndarray
    period_frames: float


def gait_pattern(contacts: np.ndarray, period_frames: float | None = None, reference: int = 0) -> GaitPattern:
    """Duty factors and phase offsets from stance flags (n_frames, n_feet) of a cyclic motion.

    ``period_frames`` defaults to the whole clip (one cycle). Touchdowns are the swing -> stance
    changes (cyclically); each foot's phase is the circular mean of its touchdowns modulo the
    period, relative to the reference foot's.
    """
    c = np.asarray(contacts, dtype=bool)
    n, n_feet = c.shape
    period = float(n if period_frames is None else period_frames)
    duty = c.mean(axis=0)
    phases = np.zeros(n_feet)
    for f in range(n_feet):
        col = c[:, f]
        down = np.flatnonzero(col & ~np.roll(col, 1))
        if down.size == 0:
            phases[f] = np.nan
            continue
        ang = 2 * np.pi * (down % period) / period
        phases[f] = (np.arctan2(np.sin(ang).mean(), np.cos(ang).mean()) / (2 * np.pi)) % 1.0
    offset = (phases - phases[reference]) % 1.0
    return GaitPattern(duty_factor=duty, phase_offset=offset, period_frames=period)


def support_joints(skeleton: Skeleton, feet: np.ndarray) -> np.ndarray:
    """The joints every foot hangs from (the common ancestors of all feet: root, pelvis), whose
    DOFs a gait must keep so the planted feet stay planted; shape (n,), int."""
    feet = [int(f) for f in np.asarray(feet).ravel()]
    if not feet:
        return np.zeros(0, dtype=np.int64)
    common = set(skeleton.ancestors(feet[0]))
    for f in feet[1:]:
        common &= set(skeleton.ancestors(f))
    return np.array(sorted(common), dtype=np.int64)


def phase_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Circular distance between phase offsets (fractions of a cycle), in [0, 0.5]."""
    d = np.abs((np.asarray(a) - np.asarray(b)) % 1.0)
    return np.minimum(d, 1.0 - d)
