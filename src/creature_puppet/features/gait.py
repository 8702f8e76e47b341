"""Gait analysis of a character's motion: which joints are its feet, when each foot is in
stance (contact), the body speed a cycle implies, and Hildebrand's measures (duty factor and
the phase offset of each foot's touchdown relative to a reference foot).

Positions are world joint positions (n_frames, n_joints, 3) in the character's own units; the
character faces +Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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


def body_speed(positions: np.ndarray, feet: np.ndarray, fps: float, *, root: int = 0) -> float:
    """Forward (+Z) body speed that a cycle implies, units/s: the root's own forward speed plus
    the speed at which planted feet move backward relative to it (zero for a cycle whose feet
    stay put while the root travels)."""
    p = np.asarray(positions, dtype=float)
    contacts = foot_contacts(p, feet, fps, root=p[:, root])
    v_root = np.gradient(p[:, root, 2]) * fps
    v_feet = np.gradient(p[:, feet, 2], axis=0) * fps
    rel = v_root[:, None] - v_feet
    if not contacts.any():
        return float(np.mean(v_root))
    return float(np.median(rel[contacts]))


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


def phase_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Circular distance between phase offsets (fractions of a cycle), in [0, 0.5]."""
    d = np.abs((np.asarray(a) - np.asarray(b)) % 1.0)
    return np.minimum(d, 1.0 - d)
