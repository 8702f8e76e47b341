"""Per-frame evaluation of only the pose-feature columns a mapping reads.

:func:`~creature_puppet.features.pose.pose_features` fills all 2,805 columns for a clip; the
runtime needs a few hundred of them for one frame. :class:`FeatureEvaluator` precomputes, for
the wanted columns, which base value (or pair of base values) each one is made of, so a frame
costs one base-feature pass over the last three frames and a handful of vectorised gathers.
Frames from the third on give exactly the offline columns (the offline matrix replicates the
first velocities and accelerations, which need two earlier frames).
"""

from __future__ import annotations

import numpy as np

from ..core.conventions import PERFORMER_INDEX
from .pose import (
    BASE_WIDTH,
    DOT_PAIRS,
    EXP_CLIP,
    KERNEL_BLOCKS,
    MUL_PAIRS,
    SCALAR_COLUMNS,
    VECTOR_COLUMNS,
    PoseFeatureSpec,
    base_features,
)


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
        joint = np.array([PERFORMER_INDEX[spec.markers[c // spec.marker_width]] for c in cols], dtype=np.int64)
        k = cols % spec.marker_width
        # each block's first column in a marker's block: base, then KERNEL_BLOCKS in order
        start = dict(zip(["base", *(b for b, _ in KERNEL_BLOCKS)],
                         np.cumsum([0, BASE_WIDTH, *(w for _, w in KERNEL_BLOCKS[:-1])]).tolist(), strict=True))
        self._kind_sel: dict[str, np.ndarray] = {}
        self._idx: dict[str, tuple[np.ndarray, ...]] = {}

        def flat(j, c):
            return j * BASE_WIDTH + c

        for kind in ("base", "sq", "exp"):
            sel = (k >= start[kind]) & (k < start[kind] + BASE_WIDTH)
            self._kind_sel[kind] = np.flatnonzero(sel)
            self._idx[kind] = (flat(joint[sel], k[sel] - start[kind]),)
        sel = (k >= start["dot"]) & (k < start["dot"] + len(DOT_PAIRS))
        pairs = np.array(DOT_PAIRS)[k[sel] - start["dot"]].reshape(-1, 2)
        ia = flat(joint[sel][:, None], VECTOR_COLUMNS[pairs[:, 0]][:, None] + np.arange(3))
        ib = flat(joint[sel][:, None], VECTOR_COLUMNS[pairs[:, 1]][:, None] + np.arange(3))
        self._kind_sel["dot"] = np.flatnonzero(sel)
        self._idx["dot"] = (ia, ib)
        sel = k >= start["mul"]
        mp = np.array(MUL_PAIRS)[k[sel] - start["mul"]].reshape(-1, 2)
        self._kind_sel["mul"] = np.flatnonzero(sel)
        self._idx["mul"] = (flat(joint[sel], SCALAR_COLUMNS[mp[:, 0]]), flat(joint[sel], SCALAR_COLUMNS[mp[:, 1]]))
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
