"""The three methods of the comparison, all on the same runtime (:class:`Puppeteer`, unchanged):

``pose_only`` (Seol et al. 2013, Table 7.1 column (a))
    Every DOF from the pose mapping on every tick: the classifier and the motion graph are
    switched off. Root motion: a pose-by-pose method has no gait to take a speed from, so the
    creature travels as the performer does — the performer's planar torso displacement from the
    first tick, scaled by (creature rest height / performer upright height), facing the
    performer's heading as in the runtime. (A performer walking in place leaves the creature in
    place; one crossing the room moves it a proportional distance.)
``designed_only`` (Rhodin et al. 2014, column (b))
    Classify, then replay the designed cycles through the graph; no pose mapping. While a cyclic
    motion is recognised *every* active DOF comes from the graph (the whole designed animation);
    on ``non_cyclic`` every DOF goes, with the runtime's cross-fade, to a fixed neutral pose: the
    designed frame closest to the mean designed pose, so the baseline never leaves its designed
    set. Root motion: the runtime's (travel only in a cyclic motion, at its designed speed).
``hybrid`` (the thesis)
    The runtime as it is: the DOFs each cyclic motion drives from the graph, the others from the
    pose mapping, everything from the pose mapping on ``non_cyclic``.

All three keep the runtime's clamping to the DOF ranges and its per-tick step limit
(``max_step_factor``); pass ``max_step_factor=1e9`` to see a method without the limiter.
"""

from __future__ import annotations

import numpy as np

from ..core.conventions import PERFORMER_INDEX, PERFORMER_ROOT
from ..core.motion import PerformerMotion
from ..runtime.puppeteer import Performance, Puppeteer, drive
from .footfall import body_size

__all__ = ["METHODS", "designed_frames", "make_puppeteer", "neutral_pose", "run_method"]

#: The methods, in the order of Table 7.1's columns.
METHODS: tuple[str, ...] = ("pose_only", "designed_only", "hybrid")


def designed_frames(model) -> tuple[np.ndarray, np.ndarray]:
    """Every designed frame the model holds: the seamless cycles of the graph's original vertices.

    Returns
    -------
    frames : ndarray of shape (n_frames, n_dofs)
    motion : ndarray of shape (n_frames,), int — the cyclic motion of each frame.
    """
    g = model.graph
    if g is None:
        raise ValueError(f"model {model.name!r} has no motion graph")
    rows, motion = [], []
    for v in np.flatnonzero(g.kind == 0):
        rows.append(g.frames_of(v))
        motion.append(np.full(g.vertex_length(v), g.motion[v]))
    return np.concatenate(rows), np.concatenate(motion)


def motion_cycle(model, motion_index: int) -> np.ndarray:
    """One designed cycle of a motion in time order, shape (T, n_dofs): its original vertices
    sorted by their place in the cycle."""
    g = model.graph
    units = np.flatnonzero((g.kind == 0) & (g.motion == motion_index))
    units = units[np.argsort(g.from_range[units, 0])]
    return np.concatenate([g.frames_of(v) for v in units])


def neutral_pose(model) -> np.ndarray:
    """The designed frame closest (range-normalised) to the mean of every designed frame, (n_dofs,)."""
    frames, _ = designed_frames(model)
    span = np.maximum(model.table.upper - model.table.lower, 1e-12)
    z = frames / span
    return frames[int(np.argmin(((z - z.mean(axis=0)) ** 2).sum(axis=1)))].copy()


class _PoseOnly(Puppeteer):
    """The pose mapping for every DOF: no classifier, no graph (so no recognised motion either)."""

    def __init__(self, model, **kwargs):
        super().__init__(model, **kwargs)
        self.classifier = None
        self.graph = None
        self.reset()


class _DesignedOnly(Puppeteer):
    """The graph for every active DOF while a cyclic motion is recognised, a neutral pose otherwise."""

    def __init__(self, model, *, neutral: np.ndarray, **kwargs):
        super().__init__(model, **kwargs)
        self._neutral = np.asarray(neutral, dtype=float).copy()
        self._graph_masks = np.broadcast_to(self.table.active, self._graph_masks.shape).copy()
        if self._dense_map is not None:  # y_map = 0 x + neutral
            self._dense_map = np.zeros_like(self._dense_map)
            self._map_b = self._neutral.copy()

    def _svr_predict(self, x: np.ndarray) -> np.ndarray:
        return self._neutral


def make_puppeteer(model, method: str, **kwargs) -> Puppeteer:
    """A fresh :class:`Puppeteer` running ``method`` (one of :data:`METHODS`); ``kwargs`` go to
    the Puppeteer (``performer_height_m``, ``fade_s``, ``max_step_factor``, ...)."""
    if method == "hybrid":
        return Puppeteer(model, **kwargs)
    if method == "pose_only":
        return _PoseOnly(model, **kwargs)
    if method == "designed_only":
        return _DesignedOnly(model, neutral=neutral_pose(model), **kwargs)
    raise ValueError(f"method: expected one of {METHODS}, got {method!r}")


def _drive(pup: Puppeteer, motion: PerformerMotion) -> Performance:
    """Stream ``motion`` through ``pup`` and collect every tick (:func:`creature_puppet.runtime.puppeteer.drive`)."""
    return drive(pup, motion)


def performer_travel(model, perf: Performance, performer_height_m: float) -> np.ndarray:
    """The pose-only root travel: the performer's planar torso displacement from the first tick,
    scaled by (creature rest height / performer upright height), shape (n_ticks, 3)."""
    torso = perf.performer[:, PERFORMER_INDEX[PERFORMER_ROOT]]
    d = torso - torso[:1]
    d[:, 1] = 0.0
    return d * (body_size(model.character) / max(float(performer_height_m), 1e-9))


def run_method(model, motion: PerformerMotion, method: str, **kwargs) -> Performance:
    """Run ``motion`` through ``method``; ``performer_height_m`` defaults to the clip's upright
    height (as :func:`run_performance`); other ``kwargs`` go to the Puppeteer."""
    h = kwargs.pop("performer_height_m", None) or motion.upright_height()
    pup = make_puppeteer(model, method, performer_height_m=h, **kwargs)
    perf = _drive(pup, motion)
    if method == "pose_only":
        perf = Performance(fps=perf.fps, dofs=perf.dofs, root_position=performer_travel(model, perf, h),
                           root_yaw=perf.root_yaw, labels=perf.labels, vertices=perf.vertices,
                           from_graph=perf.from_graph, step_s=perf.step_s, performer=perf.performer)
    return perf
