"""Geometry on the floor plane: the performer's heading and rotations about +Y (numpy only).

Angles are radians about +Y, right-handed: a positive yaw turns +Z toward +X, and a heading of
0 faces +Z (``conventions.FORWARD``). Every stage that turns vectors into or out of a facing
frame calls :func:`rotate_y` (or :func:`to_facing`), so the sign convention is written once.
"""

from __future__ import annotations

import numpy as np

from .conventions import PERFORMER_INDEX

_SIDE = (PERFORMER_INDEX["l_hip"], PERFORMER_INDEX["r_hip"], PERFORMER_INDEX["l_shoulder"], PERFORMER_INDEX["r_shoulder"])


def heading_from_positions(positions: np.ndarray) -> np.ndarray:
    """Facing angle (radians about +Y, 0 = facing +Z) of 15-joint poses (..., 15, 3) -> (...).

    The facing direction is ``up x side``, where ``side`` (from the left to the right of the
    body) is the sum of the right-minus-left vectors of the hips and of the shoulders. A pose
    without a horizontal side vector has heading 0.
    """
    p = np.asarray(positions, dtype=float)
    i_lh, i_rh, i_ls, i_rs = _SIDE
    side = (p[..., i_rh, :] - p[..., i_lh, :]) + (p[..., i_rs, :] - p[..., i_ls, :])
    # forward = up x side
    return np.arctan2(side[..., 2], -side[..., 0])


def mean_heading(windows: np.ndarray) -> np.ndarray:
    """One heading per window of 15-joint poses (n, L, 15, 3) -> (n,): the facing of the side
    vectors summed over the window's frames (so the frames where the body is widest weigh most,
    and a turn inside the window averages out)."""
    w = np.asarray(windows, dtype=float)
    # the side vector is linear in the positions: the summed poses give the summed side vectors
    return heading_from_positions(w.sum(axis=-3))


def _leading(angle: np.ndarray, ndim: int) -> np.ndarray:
    """``angle`` (batch,) shaped to broadcast over the leading axes of an ``ndim``-axis array of
    vectors (the batch axes of the angle lead, as the vectors' do)."""
    a = np.asarray(angle, dtype=float)
    if a.ndim > ndim - 1:
        raise ValueError(f"yaw: {a.ndim} axes do not fit vectors with {ndim - 1} batch axes")
    return a.reshape(a.shape + (1,) * (ndim - 1 - a.ndim))


def rotate_y(vectors: np.ndarray, yaw: np.ndarray | float) -> np.ndarray:
    """Rotate vectors about +Y by ``yaw`` radians.

    Parameters
    ----------
    vectors : ndarray of shape (..., 3)
    yaw : float or ndarray of shape (n, ...) — one angle per leading index of ``vectors``
        (e.g. (n_frames,) for vectors (n_frames, n_joints, 3)); it broadcasts over the
        remaining axes.

    Returns
    -------
    ndarray of the shape of ``vectors``: ``x' = cos x + sin z``, ``y' = y``, ``z' = -sin x + cos z``.
    """
    v = np.asarray(vectors, dtype=float)
    a = _leading(yaw, v.ndim)
    c, s = np.cos(a), np.sin(a)
    out = np.empty(np.broadcast_shapes(v.shape, a.shape + (1,)))
    out[..., 0] = c * v[..., 0] + s * v[..., 2]
    out[..., 1] = v[..., 1]
    out[..., 2] = c * v[..., 2] - s * v[..., 0]
    return out


def to_facing(vectors: np.ndarray, heading: np.ndarray | float) -> np.ndarray:
    """World vectors (..., 3) into the facing frame of ``heading`` (see :func:`rotate_y` for the
    shapes): rotated about +Y by minus the heading, so the facing direction becomes +Z and the
    body's left +X."""
    return rotate_y(vectors, -np.asarray(heading, dtype=float))


def from_facing(vectors: np.ndarray, heading: np.ndarray | float) -> np.ndarray:
    """Inverse of :func:`to_facing`: facing-frame vectors (..., 3) back to the world."""
    return rotate_y(vectors, heading)


def heading_direction(heading: np.ndarray | float) -> np.ndarray:
    """Unit floor vectors of headings (...) -> (..., 3): ``(sin h, 0, cos h)``."""
    h = np.asarray(heading, dtype=float)
    return np.stack([np.sin(h), np.zeros_like(h), np.cos(h)], axis=-1)
