"""Per-frame evaluation of only the pose-feature columns a mapping reads.

:func:`~creature_puppet.features.pose.pose_features` fills all 2,805 columns for a clip; the
runtime needs a few hundred of them for one frame. :class:`FeatureEvaluator` precomputes, for
the wanted columns, which base value (or pair of base values) each one is made of, so a frame
costs one base-feature pass over the last three frames and a handful of vectorised gathers.
Frames from the third on give exactly the offline columns (the offline matrix replicates the
first velocities and accelerations, which need two earlier frames).
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from .pose import (
    _SCALAR_COLS,
    BASE_WIDTH,
    EXP_CLIP,
    SCALAR_FAMILIES,
    VECTOR_FAMILIES,
    PoseFeatureSpec,
    _vector_slices,
    base_features,
)

_DOT_PAIRS = list(combinations(range(len(VECTOR_FAMILIES)), 2))
_MUL_PAIRS = list(combinations(range(len(SCALAR_FAMILIES)), 2))


class FeatureEvaluator:
    """Evaluate selected pose-feature columns frame by frame.

    Parameters
    ----------
    columns : ndarray of int, shape (n_columns,) — columns of ``spec.names`` to evaluate.
    spec : PoseFeatureSpec — the layout the columns index (must have kernels).
    """

    def __init__(self, columns: np.ndarray, spec: PoseFeatureSpec | None = None):
        spec = spec or PoseFeatureSpec()
        if not spec.kernels:
            raise ValueError("FeatureEvaluator needs a spec with kernels")
        cols = np.asarray(columns, dtype=np.int64)
        if cols.size and (cols.min() < 0 or cols.max() >= spec.n_features):
            raise ValueError(f"columns must lie in 0..{spec.n_features - 1}")
        self.spec = spec
        self.columns = cols
        marker_slot = np.array([spec.markers.index(spec.markers[c // spec.marker_width]) for c in cols], dtype=np.int64)
        from ..core.conventions import PERFORMER_INDEX

        joint = np.array([PERFORMER_INDEX[spec.markers[s]] for s in marker_slot], dtype=np.int64)
        k = cols % spec.marker_width
        vslices = _vector_slices()
        self._kind_sel: dict[str, np.ndarray] = {}
        self._idx: dict[str, tuple[np.ndarray, ...]] = {}

        def flat(j, c):
            return j * BASE_WIDTH + c

        sel = k < BASE_WIDTH
        self._kind_sel["base"] = np.flatnonzero(sel)
        self._idx["base"] = (flat(joint[sel], k[sel]),)
        sel = (k >= BASE_WIDTH) & (k < 2 * BASE_WIDTH)
        self._kind_sel["sq"] = np.flatnonzero(sel)
        self._idx["sq"] = (flat(joint[sel], k[sel] - BASE_WIDTH),)
        sel = (k >= 2 * BASE_WIDTH) & (k < 3 * BASE_WIDTH)
        self._kind_sel["exp"] = np.flatnonzero(sel)
        self._idx["exp"] = (flat(joint[sel], k[sel] - 2 * BASE_WIDTH),)
        d0 = 3 * BASE_WIDTH
        sel = (k >= d0) & (k < d0 + len(_DOT_PAIRS))
        pairs = np.array(_DOT_PAIRS)[k[sel] - d0] if sel.any() else np.zeros((0, 2), int)
        starts = np.array([s.start for s in vslices])
        ia = flat(joint[sel][:, None], starts[pairs[:, 0]][:, None] + np.arange(3)) if sel.any() else np.zeros((0, 3), int)
        ib = flat(joint[sel][:, None], starts[pairs[:, 1]][:, None] + np.arange(3)) if sel.any() else np.zeros((0, 3), int)
        self._kind_sel["dot"] = np.flatnonzero(sel)
        self._idx["dot"] = (ia, ib)
        m0 = d0 + len(_DOT_PAIRS)
        sel = k >= m0
        mp = np.array(_MUL_PAIRS)[k[sel] - m0] if sel.any() else np.zeros((0, 2), int)
        self._kind_sel["mul"] = np.flatnonzero(sel)
        self._idx["mul"] = (flat(joint[sel], _SCALAR_COLS[mp[:, 0]]), flat(joint[sel], _SCALAR_COLS[mp[:, 1]]))
        self._out = np.zeros(cols.size)

    @property
    def n_columns(self) -> int:
        """Number of evaluated columns."""
        return int(self.columns.size)

    def from_base(self, base: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The selected columns from one frame's base features (15, 38) (or flat (570,))."""
        B = np.asarray(base).reshape(-1)
        out = self._out if out is None else out
        out[self._kind_sel["base"]] = B[self._idx["base"][0]]
        out[self._kind_sel["sq"]] = B[self._idx["sq"][0]] ** 2
        out[self._kind_sel["exp"]] = np.exp(np.clip(B[self._idx["exp"][0]], -EXP_CLIP, EXP_CLIP))
        ia, ib = self._idx["dot"]
        out[self._kind_sel["dot"]] = np.sum(B[ia] * B[ib], axis=-1)
        ja, jb = self._idx["mul"]
        out[self._kind_sel["mul"]] = B[ja] * B[jb]
        return out

    def frame(self, last3: np.ndarray, fps: float, *, ground_height: float = 0.0,
              origin: np.ndarray | None = None) -> np.ndarray:
        """The selected columns for the last of three consecutive frames.

        Parameters
        ----------
        last3 : ndarray of shape (3, 15, 3) — height-normalised positions, oldest first.
        origin : the stage origin (see :func:`base_features`).

        Returns
        -------
        ndarray of shape (n_columns,) — a view of an internal buffer, overwritten by the next call.
        """
        base = base_features(last3, fps, ground_height=ground_height, origin=origin)[-1]
        return self.from_base(base)
