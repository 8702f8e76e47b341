"""Motion-unit features of the motion classifier (SPEC section 2, thesis 5.1).

A motion unit is ``L = unit_frames`` consecutive frames at the internal rate. Its feature vector
concatenates, for the 14 markers other than the torso (the torso's own torso-relative position
is identically zero):

==========  ========================  ================================================
block       shape                     meaning
==========  ========================  ================================================
``pos``     (L, 14, 3)                torso-relative position, metres
``vel``     (L - 1, 14, 3)            its velocity x ``TIME_SCALE_S`` (forward
                                      differences inside the unit), metres
``acc``     (L - 2, 14, 3)            its acceleration x ``TIME_SCALE_S ** 2``, metres
==========  ========================  ================================================

flattened frame-major (frame, marker, axis): 1,134 columns at L = 10.

* **Torso-relative.** Velocity and acceleration are those of the torso-relative positions, so
  walking in place and walking across the room give the same features.
* **Heading-normalised, one heading per unit.** Every frame of a unit is rotated about +Y by
  minus the unit's mean facing (the facing of the summed hip and shoulder side vectors over the
  unit, see :func:`creature_puppet.core.motion.heading_from_positions`), into a frame whose x
  axis is the performer's left and z forward. A walk toward the camera and one away from it give
  the same features, while turning inside the unit stays visible.
* **Height-normalised.** Positions are scaled by
  :func:`creature_puppet.features.pose.reference_scale` of the performer's standing height.
* **Only the unit's own frames** are read (derivatives are differences inside the unit), so the
  runtime can call :func:`window_features` on a ring buffer of the last ``L`` frames.

Inputs at another rate than the internal one are resampled to it first.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..core.conventions import DEFAULT_FPS, N_PERFORMER_JOINTS, PERFORMER_INDEX, PERFORMER_JOINTS
from ..core.motion import resample_linear
from ..features.pose import TIME_SCALE_S, reference_scale

#: The root marker; positions are taken relative to it.
ROOT_MARKER = "torso"
#: The markers whose torso-relative motion forms the unit features (all but the torso).
UNIT_MARKERS: tuple[str, ...] = tuple(m for m in PERFORMER_JOINTS if m != ROOT_MARKER)
_MARKER_IDX = np.array([PERFORMER_INDEX[m] for m in UNIT_MARKERS])
_ROOT = PERFORMER_INDEX[ROOT_MARKER]
_SIDE = (PERFORMER_INDEX["l_hip"], PERFORMER_INDEX["r_hip"], PERFORMER_INDEX["l_shoulder"], PERFORMER_INDEX["r_shoulder"])


@dataclass(frozen=True)
class UnitFeatureSpec:
    """The declared layout of a motion unit's feature vector.

    Attributes
    ----------
    unit_frames : int — L, frames in a unit (at least 3, for an acceleration).
    """

    unit_frames: int = 10

    def __post_init__(self) -> None:
        if not (isinstance(self.unit_frames, (int, np.integer)) and self.unit_frames >= 3):
            raise ValueError(f"unit_frames: expected an integer >= 3, got {self.unit_frames!r}")

    @property
    def n_markers(self) -> int:
        """Markers per frame (14: every marker but the torso)."""
        return len(UNIT_MARKERS)

    @cached_property
    def blocks(self) -> list[tuple[str, int]]:
        """(name, width) of the ``pos``, ``vel`` and ``acc`` blocks, in column order."""
        w = 3 * self.n_markers
        L = self.unit_frames
        return [("pos", L * w), ("vel", (L - 1) * w), ("acc", (L - 2) * w)]

    @property
    def block_widths(self) -> tuple[int, ...]:
        """Widths of the blocks, in column order."""
        return tuple(w for _, w in self.blocks)

    @property
    def n_features(self) -> int:
        """Total number of columns (1,134 at L = 10)."""
        return sum(self.block_widths)

    @cached_property
    def names(self) -> tuple[str, ...]:
        """A stable name per column, e.g. ``pos[3].l_hand.y``, ``vel[0].r_foot.z``."""
        out = []
        for block, _ in self.blocks:
            n = {"pos": self.unit_frames, "vel": self.unit_frames - 1, "acc": self.unit_frames - 2}[block]
            out += [f"{block}[{t}].{m}.{a}" for t in range(n) for m in UNIT_MARKERS for a in "xyz"]
        assert len(out) == self.n_features
        return tuple(out)


def _check_positions(positions: np.ndarray, name: str = "positions") -> np.ndarray:
    p = np.asarray(positions, dtype=float)
    if p.ndim < 3 or p.shape[-2:] != (N_PERFORMER_JOINTS, 3):
        raise ValueError(f"{name}: expected shape (..., n_frames, {N_PERFORMER_JOINTS}, 3), got {p.shape}")
    return p


def _unit_block_features(windows: np.ndarray, fps: float, scale: float) -> np.ndarray:
    """Features of windows (n_units, L, 15, 3) -> (n_units, n_features); the core of both
    :func:`unit_features` and :func:`window_features`."""
    n, L = windows.shape[:2]
    rel = (windows[:, :, _MARKER_IDX] - windows[:, :, _ROOT : _ROOT + 1]) * scale  # (n, L, 14, 3)
    # one heading per unit: facing of the summed side vectors (right minus left of hips and shoulders)
    i_lh, i_rh, i_ls, i_rs = _SIDE
    side = (windows[:, :, i_rh] - windows[:, :, i_lh] + windows[:, :, i_rs] - windows[:, :, i_ls]).sum(axis=1)
    fx, fz = side[:, 2], -side[:, 0]  # forward = up x side
    norm = np.hypot(fx, fz)
    ok = norm > 1e-12
    c = np.where(ok, fz / np.where(ok, norm, 1.0), 1.0)[:, None, None]  # cos(heading)
    s = np.where(ok, fx / np.where(ok, norm, 1.0), 0.0)[:, None, None]  # sin(heading)
    # rotate about +Y by minus the heading: the facing direction goes to +Z
    x, z = rel[..., 0], rel[..., 2]
    local = np.empty_like(rel)
    local[..., 0] = c * x - s * z
    local[..., 1] = rel[..., 1]
    local[..., 2] = s * x + c * z
    vel = np.diff(local, axis=1) * (fps * TIME_SCALE_S)
    acc = np.diff(vel, axis=1) * (fps * TIME_SCALE_S)
    return np.concatenate([local.reshape(n, -1), vel.reshape(n, -1), acc.reshape(n, -1)], axis=1)


def _resampled(positions: np.ndarray, fps: float, internal_fps: float | None) -> tuple[np.ndarray, float]:
    if internal_fps is None or abs(fps - internal_fps) < 1e-9:
        return positions, fps
    return resample_linear(positions, fps, internal_fps), float(internal_fps)


def unit_features(
    positions: np.ndarray,
    fps: float,
    *,
    unit_frames: int = 10,
    height_m: float,
    stride: int = 1,
    internal_fps: float | None = DEFAULT_FPS,
) -> np.ndarray:
    """Features of every ``unit_frames``-frame window of a clip.

    Parameters
    ----------
    positions : ndarray of shape (n_frames, 15, 3) — world positions, metres, Y up.
    fps : frame rate of ``positions``, Hz.
    unit_frames : L, frames per unit at the internal rate.
    height_m : the performer's standing height (head joint over the foot joints, e.g.
        :meth:`creature_puppet.core.motion.PerformerMotion.standing_height`).
    stride : frames between the starts of consecutive units (1: every window; ``unit_frames``:
        non-overlapping units, as the runtime classifies them).
    internal_fps : positions at another rate are first resampled to it (None: use them as given).

    Returns
    -------
    ndarray of shape (n_units, n_features), float64 — unit ``k`` covers the (resampled) frames
    ``k * stride : k * stride + unit_frames``; ``n_units = (n_frames - L) // stride + 1``, or 0
    when the clip is shorter than a unit. Columns are named by ``UnitFeatureSpec(L).names``.
    """
    spec = UnitFeatureSpec(unit_frames)
    p = _check_positions(positions)
    if p.ndim != 3:
        raise ValueError(f"positions: expected shape (n_frames, {N_PERFORMER_JOINTS}, 3), got {p.shape}")
    if not (isinstance(stride, (int, np.integer)) and stride >= 1):
        raise ValueError(f"stride: expected a positive integer, got {stride!r}")
    if not fps > 0:
        raise ValueError(f"fps: must be positive, got {fps}")
    p, fps = _resampled(p, float(fps), internal_fps)
    L = spec.unit_frames
    if p.shape[0] < L:
        return np.zeros((0, spec.n_features))
    windows = sliding_window_view(p, L, axis=0)[::stride]  # (n_units, 15, 3, L)
    windows = np.moveaxis(windows, -1, 1)  # (n_units, L, 15, 3)
    out = _unit_block_features(windows, fps, reference_scale(height_m))
    assert out.shape[1] == spec.n_features
    return out


def unit_starts(n_frames: int, *, unit_frames: int = 10, stride: int = 1) -> np.ndarray:
    """First frame of each unit :func:`unit_features` returns for a clip of ``n_frames``
    (internal-rate) frames, shape (n_units,), int."""
    if n_frames < unit_frames:
        return np.zeros(0, dtype=np.int64)
    return np.arange(0, n_frames - unit_frames + 1, stride, dtype=np.int64)


def window_features(window: np.ndarray, fps: float, *, height_m: float, oldest: int = 0) -> np.ndarray:
    """Features of one unit: the runtime's per-unit call on a ring buffer of the last L frames.

    Parameters
    ----------
    window : ndarray of shape (L, 15, 3) — the unit's frames at the internal rate, metres.
    fps : the internal frame rate, Hz.
    height_m : the performer's standing height (calibration).
    oldest : index in ``window`` of the oldest frame, for a ring buffer written in place
        (frames ``oldest, oldest + 1, ..., L - 1, 0, ..., oldest - 1`` in time order).

    Returns
    -------
    ndarray of shape (n_features,) — equal to the matching row of :func:`unit_features`.
    """
    w = np.asarray(window, dtype=float)
    if w.ndim != 3 or w.shape[1:] != (N_PERFORMER_JOINTS, 3) or w.shape[0] < 3:
        raise ValueError(f"window: expected shape (unit_frames >= 3, {N_PERFORMER_JOINTS}, 3), got {w.shape}")
    if oldest:
        w = np.roll(w, -int(oldest), axis=0)
    return _unit_block_features(w[None], float(fps), reference_scale(height_m))[0]
