"""The puppetry phase (SPEC section 4): a performer stream in, the creature's pose out.

:class:`Puppeteer` keeps a ring buffer of performer frames at the internal rate (resampling by
timestamp, so a 120 Hz or jittery source works), classifies every completed motion unit, walks
the motion graph toward the recognised cyclic motion (and holds still in it on ``non_cyclic``),
maps every frame through the pose mapping, composites the two per DOF with cross-fades when a DOF
changes source, clamps to the DOF ranges, and moves the creature's root along the performer's
heading at the speed of the gait it is in. Per tick it does a fixed amount of vectorised numpy
work on preallocated buffers: no Python loop over joints or DOFs, no file IO.
"""

from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter

import numpy as np
from threadpoolctl import ThreadpoolController

from ..classify.units import window_features
from ..core import quat
from ..core.conventions import N_PERFORMER_JOINTS
from ..core.motion import heading_from_positions, local_from_dofs, upright_height
from ..features.online import FeatureEvaluator
from ..features.pose import reference_scale
from ..graph import next_vertex, start_vertex

NON_CYCLIC = "non_cyclic"
_BLAS = ThreadpoolController()


@dataclass
class PuppetState:
    """What the runtime produced on its latest internal tick (arrays are live views: copy them
    to keep them past the next tick).

    Attributes
    ----------
    tick : int — internal frame index (0 at the first frame).
    time_s : float — the tick's time on the input clock.
    dofs : ndarray of shape (n_dofs,) — the character pose.
    root_position : ndarray of shape (3,) — the creature's travel on the floor (character units).
    root_yaw : float — its facing about +Y, radians (0 = +Z).
    label : str — the class of the latest completed unit (``non_cyclic`` before the first).
    vertex : int — the current motion-graph vertex (-1 without a graph).
    from_graph : ndarray of shape (n_dofs,), float — weight of the graph source per DOF (0..1).
    step_s : float — wall time the tick took, seconds.
    """

    tick: int
    time_s: float
    dofs: np.ndarray
    root_position: np.ndarray
    root_yaw: float
    label: str
    vertex: int
    from_graph: np.ndarray
    step_s: float = 0.0


class Puppeteer:
    """Live puppetry with a trained model.

    Parameters
    ----------
    model : PuppetModel
    performer_height_m : the performer's upright head-joint height over the feet; default:
        estimated from the leg length of the first frames (which does not depend on the pose).
    fade_s : cross-fade time when a DOF changes source (graph <-> pose mapping), seconds.
    speed_halflife_s : how quickly the creature's travel speed follows its gait, seconds.
    max_step_factor : every DOF's change per tick is limited to this many times its largest
        change per frame in the designed cycles (floored at a quarter of the fastest DOF's, in
        range units), so a sensor glitch or a jump in the input (a T-pose first frame) cannot
        pop the creature; the designed motion itself is never limited.
    """

    def __init__(self, model, *, performer_height_m: float | None = None, fade_s: float = 0.2,
                 speed_halflife_s: float = 0.25, heading_halflife_s: float = 0.15, max_step_factor: float = 1.25):
        self.model = model
        p = model.parameters
        self.fps = float(p.fps)
        self.dt = 1.0 / self.fps
        self.L = int(p.unit_frames)
        self.table = model.table
        n_dofs = self.table.n_dofs
        mapping = model.mapping
        self._dense_map = None
        if hasattr(mapping, "A"):
            cols = mapping.used_features
            self._evaluator = FeatureEvaluator(cols)
            self._dense_map = np.asarray(mapping.A[:, cols].todense())
            self._map_b = mapping.b
        else:  # SVR: evaluate on the columns it reads
            cols = np.unique(np.concatenate([m.columns for m in mapping.dofs.values()])) if mapping.dofs else np.zeros(0, int)
            self._evaluator = FeatureEvaluator(cols)
            self._svr_cols = cols
        self._lower = self.table.lower.copy()
        self._upper = self.table.upper.copy()
        self.classifier = getattr(model, "classifier", None)
        self.graph = getattr(model, "graph", None)
        self.motion_names = tuple(model.cyclic)
        self.speeds = np.array([float(model.design.get("gait_speeds", {}).get(m, 0.0)) for m in self.motion_names])
        self._graph_masks, designed_step = self._motion_masks()
        self._max_step = max_step_factor * designed_step
        self._prev_out = np.zeros(n_dofs)
        self._fade_rate = 1.0 / max(fade_s * self.fps, 1.0)
        self._speed_k = 1.0 - 0.5 ** (self.dt / max(speed_halflife_s, 1e-6))
        self._heading_k = 1.0 - 0.5 ** (self.dt / max(heading_halflife_s, 1e-6))
        self.performer_height_m = performer_height_m
        #: called with each tick's PuppetState (e.g. to record every tick of a slow source)
        self.on_tick = None
        # buffers
        self._ring = np.zeros((max(self.L, 3), N_PERFORMER_JOINTS, 3))
        self._unit = np.zeros((self.L, N_PERFORMER_JOINTS, 3))
        self._y_map = np.zeros(n_dofs)
        self._y_graph = np.zeros(n_dofs)
        self._weight = np.zeros(n_dofs)
        self._out = np.zeros(n_dofs)
        self._root = np.zeros(3)
        self._target = np.zeros(n_dofs)
        self.reset()

    # ------------------------------------------------------------------ setup
    def _motion_masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, n_dofs) bool: the DOFs each cyclic motion drives (variation over its cycle above
        2 % of the DOF's range) plus every active DOF of the support joints all feet hang from
        (root, pelvis: held still by a cycle, they must not follow the performer or the planted
        feet would slide); and (n_dofs,) the largest per-frame change of each DOF in the designed
        cycles at the internal rate, floored at a quarter of the fastest (range units)."""
        from ..core.motion import dofs_from_local

        M = len(self.motion_names)
        masks = np.zeros((M, self.table.n_dofs), dtype=bool)
        span = np.maximum(self.table.upper - self.table.lower, 1e-12)
        step = np.zeros(self.table.n_dofs)
        for m, name in enumerate(self.motion_names):
            anim = self.model.character.animation(self.model.cyclic[name])
            if abs(anim.fps - self.fps) > 1e-9:
                anim = anim.resample(self.fps)
            d = dofs_from_local(self.model.character.skeleton, self.table, anim.local_rotations, anim.local_translations)
            masks[m] = self.table.active & (np.ptp(d, axis=0) > 0.02 * span)
            if d.shape[0] > 1:
                step = np.maximum(step, np.abs(np.diff(d, axis=0)).max(axis=0) / span)
        names = self.model.character.skeleton.names
        support = [names.index(n) for n in self.model.design.get("support_joints", []) if n in names]
        if support:
            masks[:, self.table.active & np.isin(self.table.joints, support)] = True
        floor = 0.25 * float(step[self.table.active].max(initial=0.0))
        return masks, np.maximum(step, floor) * span

    def reset(self) -> None:
        """Forget the stream: the next frame starts a new performance."""
        self.tick = -1
        self._t_prev = None
        self._f_prev = None
        self._t_next = 0.0
        self._origin = None
        self._scale = None
        self._label = NON_CYCLIC
        self._label_index = -1
        self._proba = None
        self._weight[:] = 0.0
        self._root[:] = 0.0
        self._yaw = None
        self._speed = 0.0
        if self.graph is not None:
            self._vertex = int(start_vertex(self.graph, 0))
        else:
            self._vertex = -1
        self._vframe = 0
        self._state = None

    # ------------------------------------------------------------------ stream
    def step(self, frame: np.ndarray, t: float) -> PuppetState | None:
        """Feed one performer frame (15, 3) taken at time ``t`` seconds (any rate, increasing).

        Every internal tick whose time has been reached is processed (frames are interpolated
        to the tick times); returns the state of the latest tick, or None while none is due.
        """
        frame = np.asarray(frame, dtype=float)
        if frame.shape != (N_PERFORMER_JOINTS, 3):
            raise ValueError(f"frame: expected shape ({N_PERFORMER_JOINTS}, 3), got {frame.shape}")
        if self._t_prev is None:
            self._t_next = t
            self._t_prev, self._f_prev = t, frame.copy()
            self._tick(frame, t)
            self._t_next = t + self.dt
            return self._state
        if t <= self._t_prev:
            raise ValueError(f"frame times must increase: got {t} after {self._t_prev}")
        while self._t_next <= t + 1e-9:
            w = (self._t_next - self._t_prev) / (t - self._t_prev)
            self._tick(self._f_prev + (frame - self._f_prev) * w, self._t_next)
            self._t_next += self.dt
        self._t_prev = t
        self._f_prev[:] = frame
        return self._state

    # ------------------------------------------------------------------ one tick
    def _tick(self, frame: np.ndarray, t: float) -> None:
        # one BLAS thread: waking a parked thread pool costs milliseconds per call (p99 6.9 ms
        # -> 0.5 ms on the demo), far more than these small products gain from threads
        with _BLAS.limit(limits=1, user_api="blas"):
            self._tick_body(frame, t)

    def _tick_body(self, frame: np.ndarray, t: float) -> None:
        t_start = perf_counter()
        self.tick += 1
        if self._scale is None:
            h = self.performer_height_m or upright_height(frame[None])
            self.performer_height_m = h
            self._scale = reference_scale(h)
        p = frame * self._scale
        ring = self._ring
        ring[:-1] = ring[1:]
        ring[-1] = p
        if self.tick == 0:
            ring[:] = p
            root = p[2]
            self._origin = np.array([root[0], 0.0, root[2]])
        # pose mapping on the last three frames
        x = self._evaluator.frame(ring[-3:], self.fps, origin=self._origin)
        if self._dense_map is not None:
            np.dot(self._dense_map, x, out=self._y_map)
            self._y_map += self._map_b
        else:
            self._y_map[:] = self._svr_predict(x)
        np.clip(self._y_map, self._lower, self._upper, out=self._y_map)
        # classification of each completed unit
        if self.classifier is not None and (self.tick + 1) % self.L == 0:
            self._classify(ring[-self.L:])
        # graph walk and compositing
        target = self._target
        target[:] = 0.0
        if self.graph is not None and self._label_index >= 0:
            self._advance_graph()
            target[self._graph_masks[self._label_index]] = 1.0
            self._y_graph[:] = self._graph_frame()
        step = np.clip(target - self._weight, -self._fade_rate, self._fade_rate)
        self._weight += step
        np.multiply(self._weight, self._y_graph - self._y_map, out=self._out)
        self._out += self._y_map
        np.clip(self._out, self._lower, self._upper, out=self._out)
        if self.tick > 0:  # limit each DOF's change per tick (see max_step_factor)
            self._out -= self._prev_out
            np.clip(self._out, -self._max_step, self._max_step, out=self._out)
            self._out += self._prev_out
        self._prev_out[:] = self._out
        self._move_root(frame)
        self._state = PuppetState(self.tick, t, self._out, self._root, float(self._yaw), self._label, self._vertex,
                                  self._weight, perf_counter() - t_start)
        if self.on_tick is not None:
            self.on_tick(self._state)

    def _svr_predict(self, x: np.ndarray) -> np.ndarray:
        full = np.zeros(self.model.mapping.n_features)
        full[self._svr_cols] = x
        return self.model.mapping.predict(full[None])[0]

    def _classify(self, window: np.ndarray) -> None:
        feats = window_features(window / self._scale, self.fps, height_m=self.performer_height_m,
                                spec=self.classifier.features_)
        label, proba = self.classifier.predict_unit(feats)
        self._label = label
        self._proba = proba
        self._label_index = self.motion_names.index(label) if label in self.motion_names else -1

    def _advance_graph(self) -> None:
        g = self.graph
        self._vframe += 1
        if self._vframe >= g.vertex_length(self._vertex):
            self._vertex = int(next_vertex(g, self._vertex, self._label_index))
            self._vframe = 0

    def _graph_frame(self) -> np.ndarray:
        return self.graph.vertex_frame(self._vertex, self._vframe)

    def _move_root(self, frame: np.ndarray) -> None:
        heading = float(heading_from_positions(frame[None])[0])
        if self._yaw is None:
            self._yaw = heading
        else:
            d = (heading - self._yaw + np.pi) % (2 * np.pi) - np.pi
            self._yaw += self._heading_k * d
        target = self.speeds[self._label_index] if self._label_index >= 0 else 0.0
        self._speed += self._speed_k * (target - self._speed)
        self._root[0] += np.sin(self._yaw) * self._speed * self.dt
        self._root[2] += np.cos(self._yaw) * self._speed * self.dt

    # ------------------------------------------------------------------ helpers
    def local_pose(self, state: PuppetState | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Local rotations (n_joints, 4) and translations (n_joints, 3) of a state, with the
        root travel and facing applied to the skeleton's root joints."""
        s = state or self._state
        sk = self.model.character.skeleton
        lr, lt = local_from_dofs(sk, self.table, s.dofs)
        return apply_root_motion(sk.parents, lr, lt, s.root_position, s.root_yaw)


def apply_root_motion(parents: np.ndarray, local_rotations: np.ndarray, local_translations: np.ndarray,
                      root_position: np.ndarray, root_yaw: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Pre-multiply the root joints' local transforms by the world travel (translation on the
    floor) and facing (rotation about +Y); arrays (..., n_joints, 4/3), position (..., 3),
    yaw (...)."""
    lr = np.array(local_rotations, dtype=float, copy=True)
    lt = np.array(local_translations, dtype=float, copy=True)
    roots = np.flatnonzero(np.asarray(parents) < 0)
    q = quat.from_yaw(np.asarray(root_yaw, dtype=float))[..., None, :]
    lr[..., roots, :] = quat.mul(q, lr[..., roots, :])
    lt[..., roots, :] = quat.rotate(q, lt[..., roots, :]) + np.asarray(root_position, dtype=float)[..., None, :]
    return lr, lt


@dataclass(frozen=True)
class Performance:
    """A whole recorded performance run through a :class:`Puppeteer`, one row per internal tick.

    Attributes
    ----------
    fps : float — the internal rate.
    dofs : ndarray of shape (n_ticks, n_dofs)
    root_position : ndarray of shape (n_ticks, 3)
    root_yaw : ndarray of shape (n_ticks,)
    labels : tuple of str — class of the latest completed unit at each tick.
    vertices : ndarray of shape (n_ticks,), int — motion-graph vertex (-1 without a graph).
    from_graph : ndarray of shape (n_ticks, n_dofs), float32 — graph-source weight per DOF.
    step_s : ndarray of shape (n_ticks,) — wall time of each tick (everything but drawing).
    performer : ndarray of shape (n_ticks, 15, 3) — the performer at the tick times.
    """

    fps: float
    dofs: np.ndarray
    root_position: np.ndarray
    root_yaw: np.ndarray
    labels: tuple[str, ...]
    vertices: np.ndarray
    from_graph: np.ndarray
    step_s: np.ndarray
    performer: np.ndarray

    @property
    def n_ticks(self) -> int:
        """Number of internal ticks."""
        return self.dofs.shape[0]


def drive(puppeteer: Puppeteer, motion) -> Performance:
    """Stream a recorded performer motion through ``puppeteer`` frame by frame, at the motion's
    own rate and timestamps, and collect every internal tick (any Puppeteer, subclasses too)."""
    rows: list[tuple] = []

    def record(st: PuppetState) -> None:
        rows.append((st.dofs.copy(), st.root_position.copy(), st.root_yaw, st.label, st.vertex,
                     st.from_graph.astype(np.float32), st.step_s, puppeteer._ring[-1] / puppeteer._scale))

    puppeteer.on_tick = record
    for k in range(motion.n_frames):
        puppeteer.step(motion.positions[k], k / motion.fps)
    dofs, pos, yaw, labels, verts, wts, dts, perf = zip(*rows, strict=True)
    return Performance(fps=puppeteer.fps, dofs=np.array(dofs), root_position=np.array(pos), root_yaw=np.array(yaw),
                       labels=tuple(labels), vertices=np.array(verts), from_graph=np.array(wts),
                       step_s=np.array(dts), performer=np.array(perf))


def run_performance(model, motion, *, performer_height_m: float | None = None, **kwargs) -> Performance:
    """Stream a recorded performer motion through a fresh :class:`Puppeteer` (see :func:`drive`).

    ``performer_height_m`` defaults to the clip's own upright height (a recorded clip is its own
    calibration recording).
    """
    return drive(Puppeteer(model, performer_height_m=performer_height_m or motion.upright_height(), **kwargs), motion)
