"""The character motion graph (SPEC section 3, thesis 5.2): motion units of the creature's
cyclic animations, linked in time order, around each cycle, and across motions through
synthetic vertices; plus the puppetry phase's walking rule (SPEC section 4).

Cycles
    Each cyclic animation (at the internal rate) becomes one seamless cycle of ``T`` frames.
    A closed loop whose last frame repeats the first loses that frame. Otherwise the loop
    wraps from its last sample back to its first after a gap of ``g`` frames: at least the
    part of the source key range left after the last sample (``source_duration * fps -
    (n - 1)``, the whole wrap of a closed loop whose length is not a multiple of the frame
    time), and for an open loop (last key != first key) the gap that moves at the speed of the
    animation around the wrap (``|y_0 - y_last| / speed``, in range-normalised DOF units). The
    period ``P = n - 1 + g`` is resampled to ``T = round(P)`` frames at ``t_k = k P / T`` by a
    periodic cubic spline through the samples and the wrap, so the cycle has no seam. A DOF
    whose own jump across the wrap is larger than its speed there explains (an authoring seam,
    e.g. a tail tip snapping back in the Quaternius gallops) has the excess spread over the
    frames on both sides of the wrap first.
    ``T`` is split into ``round(T / L)`` units of near-equal length (they differ by at most one
    frame and tile the cycle exactly: 21 frames at L = 10 -> 11 + 10).

Distances
    ``d_ij = sum_k (p_ik - p_jk)^2 + (v_ik - v_jk)^2`` over the moving DOFs, each DOF divided
    by its range (``upper - lower`` of the DOF table) so radians and root translation in file
    units are comparable. The velocity ``v`` is the central difference per frame times
    ``velocity_weight_frames`` (default L / 2, the nominal blend length: a velocity mismatch
    held over a blend of L/2 frames becomes a position error of that size), so both terms are
    displacements in range units. SPEC leaves this weighting open.

Transitions (``u`` in motion A, ``v`` in motion B, closest frames ``i`` in u, ``j`` in v)
    The runtime moves only at the end of a vertex (SPEC section 4) and plays each vertex
    whole, so "leave u after frame i" and "enter v at frame j" are realised by a synthetic
    vertex that *begins* with ``u[0..i]`` and *ends* with ``v[j..]``: it takes the in-edges of
    u and the out-edges of v, and every boundary of it continues a designed cycle exactly.
    The two SPEC cases differ in what joins ``u[i]`` to ``v[j]``:

    * ``i < j`` (**blend**, ``L + i - j < L``): ``n`` inserted frames that cross-fade A's
      continuation after ``u[i]`` into B's lead-in before ``v[j]`` (smoothstep weights, both
      trajectories moving, as Kovar et al. 2002 blend). ``n`` grows with the distance: the
      frames the motion needs to travel ``sqrt(d)`` at ``blend_speed`` times its typical
      per-frame speed (the median step norm of the cycles, same units), ``ceil(sqrt(d) /
      (blend_speed * typical_step))`` (about L / 2 on the Fox), lengthened until no DOF steps
      faster than the step test allows. Length ``i + 1 + n + L_v - j``.
    * ``i >= j`` (**splice**): ``u[0..i]`` followed by ``v[j..]`` (``L + 1 + i - j`` frames),
      its seam smoothed by the same cross-fade over a window of ``W`` frames around the seam,
      ``W`` chosen the same way; nothing is inserted, so the switch is not delayed further.

    DOF vectors are cross-faded component by component (rotation vectors relative to rest, root
    translation): the poses joined are the closest ones, so the difference from slerp is small.
    Wiring: ``x -> y`` whenever ``y`` begins with the unit that follows (in its own cycle) the
    unit ``x`` ends with; so a synthetic vertex's predecessors are exactly u's and its
    successors exactly v's.

    For each ordered pair of motions and each source unit u the closest v is taken; a
    transition is *good* when its frames pass the step test (no per-frame step above
    ``max_step_ratio`` times the designed maximum of that DOF, floored) and its distance is at
    most ``keep_ratio`` times the pair's best. The best feasible transition of every pair is
    always kept. Then vertices outside the largest strongly connected component are pruned
    (Kovar et al. 2002), so every motion can reach every other and come back.

Probabilities
    Original vertices: 100 for their motion, 0 for the others. A synthetic vertex holds the
    mean of its neighbours' (predecessors and successors); where neighbours are synthetic too
    the means are solved jointly (a small linear system), so the rule holds for every vertex.

Data model
    Struct of arrays (``database.h`` style): every vertex's frames in one concatenated
    ``frames`` array with ``range_starts``/``range_stops``, successor lists as one index
    array with ``successor_starts``/``successor_stops``. Saved with :meth:`MotionGraph.to_arrays`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..config import Parameters
from ..core.steps import STEP_FLOOR_FRACTION, floored_step_limits
from ..features.cycles import sampled_end_gap, seamless_cycle, smoothstep

if TYPE_CHECKING:
    from ..core.design import DesignData

__all__ = [
    "GRAPH_FORMAT_VERSION",
    "KIND_BLEND",
    "KIND_NAMES",
    "KIND_ORIGINAL",
    "KIND_SPLICE",
    "GraphOptions",
    "MotionGraph",
    "build_motion_graph",
    "build_motion_graph_from_cycles",
    "edge_steps",
    "graph_to_json",
    "is_strongly_connected",
    "next_vertex",
    "seamless_cycle",
    "start_vertex",
    "unit_bounds",
]

#: Vertex kinds (``MotionGraph.kind``).
KIND_ORIGINAL = 0
#: Synthetic vertex of SPEC's case ``i < j``: inserted blend frames between u[i] and v[j].
KIND_BLEND = 1
#: Synthetic vertex of SPEC's case ``i >= j``: u[0..i] spliced to v[j..], seam smoothed.
KIND_SPLICE = 2
KIND_NAMES = ("original", "blend", "splice")
#: Version of the array layout written by :meth:`MotionGraph.to_arrays`.
GRAPH_FORMAT_VERSION = 1

_ARRAY_FIELDS = (
    "frames",
    "range_starts",
    "range_stops",
    "successors",
    "successor_starts",
    "successor_stops",
    "probabilities",
    "kind",
    "motion",
    "from_motion",
    "from_range",
    "to_range",
    "entry_vertex",
    "exit_vertex",
    "blend_frames",
    "distance",
    "cycle_frames",
    "motion_span",
)


@dataclass(frozen=True)
class GraphOptions:
    """Options of the graph design; defaults as documented in the module docstring."""

    velocity_weight_frames: float | None = None
    """weight of the velocity term of d_ij, in frames (None: L / 2)"""
    keep_ratio: float = 2.0
    """a source unit's transition is kept when its d is at most this times the best d of its motion pair"""
    max_step_ratio: float = 1.25
    """step test: no per-frame DOF step of a synthetic vertex above this times the designed maximum"""
    step_floor: float = STEP_FLOOR_FRACTION
    """the designed maximum of a DOF is floored at this fraction of the largest designed step of any DOF"""
    blend_speed: float = 2.0
    """nominal blend (or seam window) length: the frames the transition's distance takes at this
    multiple of the designed motion's typical speed, ``ceil(sqrt(d) / (blend_speed * typical_step))``"""
    min_blend_frames: int = 2
    """fewest frames a blend (case i < j) inserts"""
    max_blend_frames: int | None = None
    """most frames a blend inserts (None: 2 L)"""
    min_seam_frames: int = 2
    """narrowest cross-fade window at a splice's seam (case i >= j)"""
    closed_tol: float = 0.05
    """a loop is closed (last frame = first) when the gap is below this fraction of a frame's step"""

    def __post_init__(self) -> None:
        for name in ("keep_ratio", "max_step_ratio", "blend_speed"):
            if not getattr(self, name) > 0:
                raise ValueError(f"GraphOptions.{name}: must be positive, got {getattr(self, name)}")
        for name in ("velocity_weight_frames", "step_floor", "closed_tol"):
            v = getattr(self, name)
            if v is not None and not v >= 0:
                raise ValueError(f"GraphOptions.{name}: must be non-negative, got {v}")
        for name in ("min_blend_frames", "min_seam_frames"):
            if getattr(self, name) < 1:
                raise ValueError(f"GraphOptions.{name}: must be at least 1, got {getattr(self, name)}")
        if self.max_blend_frames is not None and self.max_blend_frames < self.min_blend_frames:
            raise ValueError(f"GraphOptions.max_blend_frames: must be at least min_blend_frames ({self.min_blend_frames})")


@dataclass(frozen=True, eq=False)
class MotionGraph:
    """A motion graph over motion units, as arrays.

    Attributes
    ----------
    motion_names : tuple of str, length n_motions — the cyclic motions, in spec order.
    dof_names : tuple of str, length n_dofs — the DOF table's names (columns of ``frames``).
    fps : float — frame rate of ``frames``.
    unit_frames : int — L.
    frames : ndarray of shape (n_total_frames, n_dofs), float — every vertex's DOF frames, concatenated.
    range_starts, range_stops : ndarray of shape (n_vertices,), int64 — vertex v plays
        ``frames[range_starts[v]:range_stops[v]]``.
    successors : ndarray of shape (n_edges,), int64 — successor lists, concatenated.
    successor_starts, successor_stops : ndarray of shape (n_vertices,), int64 — v's successors
        are ``successors[successor_starts[v]:successor_stops[v]]`` (the time-order successor first).
    probabilities : ndarray of shape (n_vertices, n_motions), float — 0..100 per motion.
    kind : ndarray of shape (n_vertices,), int8 — KIND_ORIGINAL, KIND_BLEND or KIND_SPLICE.
    motion : ndarray of shape (n_vertices,), int64 — the motion a vertex plays (synthetic: the one it ends in).
    from_motion : ndarray of shape (n_vertices,), int64 — the motion it begins in (= ``motion`` for originals).
    from_range : ndarray of shape (n_vertices, 2), int64 — [start, stop) frames of ``from_motion``'s
        cycle that the vertex begins with (originals: the unit itself).
    to_range : ndarray of shape (n_vertices, 2), int64 — [start, stop) frames of ``motion``'s cycle
        that it ends with (originals: the unit itself).
    entry_vertex : ndarray of shape (n_vertices,), int64 — the original vertex whose in-edges it takes (u).
    exit_vertex : ndarray of shape (n_vertices,), int64 — the original vertex whose out-edges it takes (v).
    blend_frames : ndarray of shape (n_vertices,), int64 — frames inserted (blend) or the seam's
        cross-fade window (splice); 0 for originals.
    distance : ndarray of shape (n_vertices,), float — d_ij of the transition; 0 for originals.
    cycle_frames : ndarray of shape (n_motions,), int64 — frames of each motion's seamless cycle.
    motion_span : ndarray of shape (n_motions, n_dofs), float — peak-to-peak of each DOF over each cycle.
    """

    motion_names: tuple[str, ...]
    dof_names: tuple[str, ...]
    fps: float
    unit_frames: int
    frames: np.ndarray
    range_starts: np.ndarray
    range_stops: np.ndarray
    successors: np.ndarray
    successor_starts: np.ndarray
    successor_stops: np.ndarray
    probabilities: np.ndarray
    kind: np.ndarray
    motion: np.ndarray
    from_motion: np.ndarray
    from_range: np.ndarray
    to_range: np.ndarray
    entry_vertex: np.ndarray
    exit_vertex: np.ndarray
    blend_frames: np.ndarray
    distance: np.ndarray
    cycle_frames: np.ndarray
    motion_span: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "motion_names", tuple(self.motion_names))
        object.__setattr__(self, "dof_names", tuple(self.dof_names))
        object.__setattr__(self, "fps", float(self.fps))
        object.__setattr__(self, "unit_frames", int(self.unit_frames))
        n_m, n_d = len(self.motion_names), len(self.dof_names)
        frames = np.asarray(self.frames, dtype=float)
        if frames.ndim != 2 or frames.shape[1] != n_d:
            raise ValueError(f"frames: expected shape (n_total_frames, {n_d}), got {frames.shape}")
        object.__setattr__(self, "frames", frames)
        n_v = np.asarray(self.range_starts).shape[0]
        specs = {
            "range_starts": ((n_v,), np.int64),
            "range_stops": ((n_v,), np.int64),
            "successor_starts": ((n_v,), np.int64),
            "successor_stops": ((n_v,), np.int64),
            "probabilities": ((n_v, n_m), float),
            "kind": ((n_v,), np.int8),
            "motion": ((n_v,), np.int64),
            "from_motion": ((n_v,), np.int64),
            "from_range": ((n_v, 2), np.int64),
            "to_range": ((n_v, 2), np.int64),
            "entry_vertex": ((n_v,), np.int64),
            "exit_vertex": ((n_v,), np.int64),
            "blend_frames": ((n_v,), np.int64),
            "distance": ((n_v,), float),
            "cycle_frames": ((n_m,), np.int64),
            "motion_span": ((n_m, n_d), float),
        }
        for name, (shape, dtype) in specs.items():
            arr = np.asarray(getattr(self, name), dtype=dtype)
            if arr.shape != shape:
                raise ValueError(f"MotionGraph.{name}: expected shape {shape}, got {arr.shape}")
            object.__setattr__(self, name, arr)
        succ = np.asarray(self.successors, dtype=np.int64)
        if succ.ndim != 1:
            raise ValueError(f"MotionGraph.successors: expected shape (n_edges,), got {succ.shape}")
        object.__setattr__(self, "successors", succ)
        if n_v == 0:
            raise ValueError("MotionGraph: needs at least one vertex")
        if np.any(self.range_starts < 0) or np.any(self.range_stops > frames.shape[0]) or np.any(
            self.range_stops <= self.range_starts
        ):
            raise ValueError(f"MotionGraph: vertex frame ranges must be non-empty and within the {frames.shape[0]} frames")
        if np.any(self.successor_starts < 0) or np.any(self.successor_stops > succ.shape[0]) or np.any(
            self.successor_stops < self.successor_starts
        ):
            raise ValueError(f"MotionGraph: successor ranges must lie within the {succ.shape[0]} successors")
        if succ.size and (succ.min() < 0 or succ.max() >= n_v):
            raise ValueError(f"MotionGraph.successors: indices must be in [0, {n_v})")
        for name in ("motion", "from_motion"):
            a = getattr(self, name)
            if np.any((a < 0) | (a >= n_m)):
                raise ValueError(f"MotionGraph.{name}: motion indices must be in [0, {n_m})")
        if np.any((self.kind < KIND_ORIGINAL) | (self.kind > KIND_SPLICE)):
            raise ValueError("MotionGraph.kind: must be KIND_ORIGINAL, KIND_BLEND or KIND_SPLICE")

    # --- sizes -------------------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        """Number of vertices."""
        return self.range_starts.shape[0]

    @property
    def n_edges(self) -> int:
        """Number of edges."""
        return self.successors.shape[0]

    @property
    def n_motions(self) -> int:
        """Number of cyclic motions M."""
        return len(self.motion_names)

    @property
    def n_dofs(self) -> int:
        """Number of DOFs per frame."""
        return len(self.dof_names)

    @property
    def vertex_lengths(self) -> np.ndarray:
        """Frames of each vertex, ndarray of shape (n_vertices,), int64."""
        return self.range_stops - self.range_starts

    @property
    def is_synthetic(self) -> np.ndarray:
        """ndarray of shape (n_vertices,), bool."""
        return self.kind != KIND_ORIGINAL

    # --- access ------------------------------------------------------------------------
    def frames_of(self, vertex: int) -> np.ndarray:
        """DOF frames of one vertex, a view of shape (n_frames_of_vertex, n_dofs)."""
        return self.frames[self.range_starts[vertex] : self.range_stops[vertex]]

    def vertex_length(self, vertex: int) -> int:
        """Frames of one vertex."""
        return int(self.range_stops[vertex] - self.range_starts[vertex])

    def vertex_frame(self, vertex: int, k: int) -> np.ndarray:
        """Frame ``k`` of one vertex, a view of shape (n_dofs,)."""
        if not 0 <= k < self.vertex_length(vertex):
            raise IndexError(f"frame {k} of vertex {vertex} (it has {self.vertex_length(vertex)})")
        return self.frames[self.range_starts[vertex] + k]

    def successors_of(self, vertex: int) -> np.ndarray:
        """Successors of one vertex, a view of shape (n_successors,), int64."""
        return self.successors[self.successor_starts[vertex] : self.successor_stops[vertex]]

    def edges(self) -> np.ndarray:
        """Every edge as (source, target), ndarray of shape (n_edges, 2), int64."""
        counts = self.successor_stops - self.successor_starts
        src = np.repeat(np.arange(self.n_vertices, dtype=np.int64), counts)
        dst = np.concatenate([self.successors_of(v) for v in range(self.n_vertices)] + [np.zeros(0, np.int64)])
        return np.stack([src, dst], axis=1)

    # --- model file --------------------------------------------------------------------
    def to_arrays(self, prefix: str = "graph/") -> tuple[dict, dict[str, np.ndarray]]:
        """Metadata (JSON-able) and named arrays for the model file."""
        meta = {
            "kind": "motion_graph",
            "version": GRAPH_FORMAT_VERSION,
            "motion_names": list(self.motion_names),
            "dof_names": list(self.dof_names),
            "fps": self.fps,
            "unit_frames": self.unit_frames,
            "n_vertices": self.n_vertices,
            "n_edges": self.n_edges,
        }
        arrays = {prefix + name: np.asarray(getattr(self, name)) for name in _ARRAY_FIELDS}
        return meta, arrays

    @classmethod
    def from_arrays(cls, meta: dict, arrays: dict[str, np.ndarray], prefix: str = "graph/") -> MotionGraph:
        """Inverse of :meth:`to_arrays`; ValueError naming what is missing or malformed."""
        if meta.get("kind") != "motion_graph":
            raise ValueError(f"graph metadata: kind must be 'motion_graph', got {meta.get('kind')!r}")
        if meta.get("version") != GRAPH_FORMAT_VERSION:
            raise ValueError(f"graph metadata: version {meta.get('version')!r}, this reader reads {GRAPH_FORMAT_VERSION}")
        missing = [prefix + n for n in _ARRAY_FIELDS if prefix + n not in arrays]
        if missing:
            raise ValueError(f"graph arrays missing: {', '.join(missing)}")
        for key in ("motion_names", "dof_names", "fps", "unit_frames"):
            if key not in meta:
                raise ValueError(f"graph metadata lacks {key!r}")
        graph = cls(
            motion_names=tuple(meta["motion_names"]),
            dof_names=tuple(meta["dof_names"]),
            fps=float(meta["fps"]),
            unit_frames=int(meta["unit_frames"]),
            **{name: np.asarray(arrays[prefix + name]) for name in _ARRAY_FIELDS},
        )
        for key in ("n_vertices", "n_edges"):
            if key in meta and int(meta[key]) != getattr(graph, key):
                raise ValueError(f"graph metadata: {key} = {meta[key]}, the arrays hold {getattr(graph, key)}")
        return graph


# --- the walking rule (SPEC section 4) ----------------------------------------------------


def next_vertex(graph: MotionGraph, current: int, motion_index: int) -> int:
    """The vertex to play after ``current`` when the classifier says cyclic motion ``motion_index``.

    The successor with the highest probability for that motion; on a tie (within 1e-9) an
    original vertex of that motion is preferred (stay in the motion), then a vertex that ends
    in it, then the lowest index. Non-cyclic results do not move in the graph: the caller
    does not call this then.

    Parameters
    ----------
    graph : MotionGraph
    current : int — the vertex that just ended, in [0, n_vertices).
    motion_index : int — the classified cyclic motion, in [0, n_motions).

    Returns
    -------
    int — a successor of ``current``.
    """
    current = int(current)
    c = int(motion_index)
    if not 0 <= current < graph.n_vertices:
        raise ValueError(f"current: vertex {current} not in [0, {graph.n_vertices})")
    if not 0 <= c < graph.n_motions:
        raise ValueError(f"motion_index: {c} not in [0, {graph.n_motions})")
    succ = graph.successors_of(current)
    if succ.size == 0:
        raise ValueError(f"vertex {current} has no successor (the graph is not strongly connected)")
    p = graph.probabilities[succ, c]
    tied = succ[p >= p.max() - 1e-9]
    if tied.size > 1:
        stay = tied[(graph.kind[tied] == KIND_ORIGINAL) & (graph.motion[tied] == c)]
        if stay.size == 0:
            stay = tied[graph.motion[tied] == c]
        if stay.size:
            tied = stay
    return int(tied.min())


def start_vertex(graph: MotionGraph, motion_index: int) -> int:
    """The first unit of a motion's cycle: where the runtime enters the graph for that motion."""
    c = int(motion_index)
    if not 0 <= c < graph.n_motions:
        raise ValueError(f"motion_index: {c} not in [0, {graph.n_motions})")
    units = np.flatnonzero((graph.kind == KIND_ORIGINAL) & (graph.motion == c))
    return int(units[np.argmin(graph.from_range[units, 0])])


# --- cycles and units -----------------------------------------------------------------------


def unit_bounds(n_frames: int, unit_frames: int) -> np.ndarray:
    """Start frames of the motion units tiling a cycle of ``n_frames``: ``round(n_frames / L)``
    units (at least one) whose lengths differ by at most one frame, longer ones first.

    Returns
    -------
    ndarray of shape (n_units + 1,), int64 — unit k is frames ``[b[k], b[k + 1])``; b[-1] = n_frames.
    """
    if n_frames < 1 or unit_frames < 1:
        raise ValueError(f"need n_frames >= 1 and unit_frames >= 1, got {n_frames}, {unit_frames}")
    n_units = max(1, int(round(n_frames / unit_frames)))
    base, extra = divmod(n_frames, n_units)
    lengths = np.full(n_units, base, dtype=np.int64)
    lengths[:extra] += 1
    return np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)


# --- transitions ----------------------------------------------------------------------------


def _transition_frames(
    ca: np.ndarray, a0: int, i: int, cb: np.ndarray, b0: int, b1: int, j: int, n_insert: int, region: tuple[int, int]
) -> np.ndarray:
    """Frames of a synthetic vertex: A's cycle from unit start ``a0`` up to ``u[i]``, ``n_insert``
    frames, then B's cycle from ``v[j]`` to the unit end ``b1``; over ``region`` = [lo, hi)
    A's continuation cross-fades into B's lead-in (both trajectories keep moving)."""
    c = i + 1 + n_insert  # index of v[j] in the vertex
    n = c + (b1 - b0 - j)
    p = np.arange(n)
    fa = ca[(a0 + p) % ca.shape[0]]
    fb = cb[(b0 + j + p - c) % cb.shape[0]]
    lo, hi = region
    w = np.where(p >= hi, 1.0, 0.0)
    inside = (p >= lo) & (p < hi)
    w[inside] = smoothstep((p[inside] - lo + 1) / (hi - lo + 1))
    return (1.0 - w)[:, None] * fa + w[:, None] * fb


@dataclass(frozen=True)
class _Transition:
    u: int
    v: int
    i: int
    j: int
    distance: float
    kind: int
    n_frames: int
    blend_frames: int
    step_ratio: float
    frames: np.ndarray


def _realise(
    ca: np.ndarray, ua: tuple[int, int], cb: np.ndarray, vb: tuple[int, int], i: int, j: int,
    scale: np.ndarray, limit: np.ndarray, opts: GraphOptions, max_blend: int, nominal: int,
) -> tuple[int, int, float, np.ndarray]:
    """The synthetic vertex of one transition: the blend (or seam window) of ``nominal`` frames,
    lengthened until it passes the step test; returns (kind, blend_frames, step ratio, frames);
    when no length passes, the one with the lowest ratio (above the allowed one)."""
    a0, _ = ua
    b0, b1 = vb
    allowed = opts.max_step_ratio

    def ratio(fr: np.ndarray) -> float:
        # steps inside the vertex and across its two boundaries (into it from u's predecessor
        # frame, out of it into the frame after v)
        ext = np.concatenate([ca[(a0 - 1) % ca.shape[0]][None], fr, cb[b1 % cb.shape[0]][None]])
        return float(np.max(np.abs(np.diff(ext, axis=0)) / scale / limit))

    best: tuple[float, int, np.ndarray] | None = None
    if i < j:
        kind = KIND_BLEND
        for n in range(min(max(opts.min_blend_frames, nominal), max_blend), max_blend + 1):
            fr = _transition_frames(ca, a0, i, cb, b0, b1, j, n, (i + 1, i + 1 + n))
            r = ratio(fr)
            if best is None or r < best[0]:
                best = (r, n, fr)
            if r <= allowed:
                return kind, n, r, fr
    else:
        kind = KIND_SPLICE
        n_total = i + 1 + (b1 - b0 - j)
        c = i + 1
        for w in range(min(max(opts.min_seam_frames, nominal), n_total - 2), n_total - 1):
            lo = int(np.clip(c - w // 2, 1, n_total - 1 - w))
            fr = _transition_frames(ca, a0, i, cb, b0, b1, j, 0, (lo, lo + w))
            r = ratio(fr)
            if best is None or r < best[0]:
                best = (r, w, fr)
            if r <= allowed:
                return kind, w, r, fr
    assert best is not None
    return kind, best[1], best[0], best[2]


def _features(cycle: np.ndarray, moving: np.ndarray, scale: np.ndarray, vel_weight: float) -> np.ndarray:
    z = cycle[:, moving] / scale[moving]
    v = 0.5 * (np.roll(z, -1, axis=0) - np.roll(z, 1, axis=0)) * vel_weight
    return np.concatenate([z, v], axis=1)


def _sqdist(fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    d = np.sum(fa * fa, 1)[:, None] + np.sum(fb * fb, 1)[None, :] - 2.0 * fa @ fb.T
    return np.maximum(d, 0.0)


def _pair_transitions(
    ca: np.ndarray, ua_ids: list[int], cb: np.ndarray, vb_ids: list[int], units: list[tuple[int, int, int]],
    dmat: np.ndarray, *, scale: np.ndarray, limit: np.ndarray, sigma: float, max_blend: int, opts: GraphOptions,
) -> tuple[list[_Transition], dict]:
    """The good transitions from motion A's units to motion B's: for each unit u the closest
    unit v (by d over the closest frame pair) whose synthetic vertex passes the step test; then
    those within ``keep_ratio`` of the best distance (the best always stays)."""
    cands: list[_Transition] = []
    n_rejected_steps = 0
    for u in ua_ids:
        _, a0, a1 = units[u]
        ranked = []
        for v in vb_ids:
            _, b0, b1 = units[v]
            sub = dmat[a0:a1, b0:b1]
            i, j = np.unravel_index(int(np.argmin(sub)), sub.shape)
            ranked.append((float(sub[i, j]), v, int(i), int(j)))
        ranked.sort(key=lambda r: (r[0], r[1]))
        chosen: _Transition | None = None
        fallback: _Transition | None = None
        for d, v, i, j in ranked:
            _, b0, b1 = units[v]
            nominal = int(np.ceil(np.sqrt(d) / (opts.blend_speed * sigma)))
            kind, nb, r, fr = _realise(ca, (a0, a1), cb, (b0, b1), i, j, scale, limit, opts, max_blend, nominal)
            t = _Transition(u, v, i, j, d, kind, fr.shape[0], nb, r, fr)
            if r <= opts.max_step_ratio:
                chosen = t
                break
            n_rejected_steps += 1
            if fallback is None or r < fallback.step_ratio:
                fallback = t
        best_for_u = chosen if chosen is not None else fallback
        assert best_for_u is not None
        cands.append(best_for_u)
    feasible = [t for t in cands if t.step_ratio <= opts.max_step_ratio]
    pool = feasible or [min(cands, key=lambda t: t.step_ratio)]  # none passes: the least bad one
    d_best = min(t.distance for t in pool)
    kept = [t for t in pool if t.distance <= opts.keep_ratio * d_best + 1e-12]
    return kept, {
        "unit_pairs": len(ua_ids) * len(vb_ids),
        "candidates": len(cands),
        "passed_step_test": len(feasible),
        "rejected_step_test": n_rejected_steps,
        "rejected_distance": len(pool) - len(kept),
        "kept": len(kept),
        "best_distance": d_best,
        "distances": [t.distance for t in kept],
    }


# --- building -------------------------------------------------------------------------------


def build_motion_graph_from_cycles(
    motion_names: Sequence[str],
    cycles: Sequence[np.ndarray],
    *,
    lower: np.ndarray,
    upper: np.ndarray,
    dof_names: Sequence[str],
    fps: float,
    unit_frames: int,
    reference_steps: np.ndarray | None = None,
    options: GraphOptions | None = None,
) -> tuple[MotionGraph, dict]:
    """Build the graph from seamless cycles (see :func:`seamless_cycle`).

    Parameters
    ----------
    motion_names : sequence of str, length n_motions.
    cycles : sequence of ndarray of shape (T_m, n_dofs) — one period of each motion; frame T_m
        would be frame 0.
    lower, upper : ndarray of shape (n_dofs,) — DOF ranges (distances are in range units).
    dof_names : sequence of str, length n_dofs.
    fps : float.
    unit_frames : int — L.
    reference_steps : ndarray of shape (n_dofs,), optional — the largest per-frame step of each
        DOF in the designed animations (the step test's yardstick); default: from ``cycles``.
    options : GraphOptions, optional.

    Returns
    -------
    graph : MotionGraph
    report : dict — see :func:`build_motion_graph`.
    """
    t_start = time.perf_counter()
    opts = options or GraphOptions()
    names = tuple(motion_names)
    n_m = len(names)
    if n_m == 0 or len(cycles) != n_m:
        raise ValueError(f"need one cycle per motion, got {len(cycles)} cycles for {n_m} motions")
    if len(set(names)) != n_m:
        raise ValueError(f"motion names must differ, got {list(names)}")
    cyc = [np.asarray(c, dtype=float) for c in cycles]
    n_d = len(dof_names)
    for m, c in enumerate(cyc):
        if c.ndim != 2 or c.shape[1] != n_d or c.shape[0] < 2:
            raise ValueError(f"cycle {names[m]!r}: expected shape (T >= 2, {n_d}), got {c.shape}")
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if lower.shape != (n_d,) or upper.shape != (n_d,):
        raise ValueError(f"lower, upper: expected shape ({n_d},), got {lower.shape}, {upper.shape}")
    L = int(unit_frames)
    span = np.stack([np.ptp(c, axis=0) for c in cyc])  # (n_m, n_d)
    # a DOF counts when it moves within or between the cycles (one constant in each cycle but
    # different between them must still be blended); a DOF without a range is scaled by its span
    overall = np.ptp(np.concatenate(cyc), axis=0)
    moving = overall > 1e-9
    scale = upper - lower
    scale = np.where(scale > 1e-9, scale, np.maximum(overall, 1e-9))
    if reference_steps is None:
        reference_steps = np.max(np.stack([np.abs(np.diff(c, axis=0)).max(axis=0) for c in cyc]), axis=0)
    ref = np.asarray(reference_steps, dtype=float) / scale
    if np.any(moving):
        limit = np.maximum(floored_step_limits(ref, moving, fraction=opts.step_floor)[0], 1e-12)
    else:
        limit = np.maximum(ref, 1.0)
    vel_w = float(opts.velocity_weight_frames) if opts.velocity_weight_frames is not None else L / 2.0
    max_blend = int(opts.max_blend_frames) if opts.max_blend_frames is not None else 2 * L
    # the designed motion's typical speed (median per-frame step norm, range units): a blend
    # lasts at least as long as the motion takes to travel the transition's distance
    sigma = float(np.median(np.concatenate([np.linalg.norm(np.diff(c[:, moving] / scale[moving], axis=0), axis=1)
                                            for c in cyc])))
    sigma = max(sigma, 1e-9)

    # original vertices
    bounds = [unit_bounds(c.shape[0], L) for c in cyc]
    units: list[tuple[int, int, int]] = []  # (motion, start, stop)
    first_unit = []
    for m, b in enumerate(bounds):
        first_unit.append(len(units))
        units += [(m, int(b[k]), int(b[k + 1])) for k in range(len(b) - 1)]
    n_orig = len(units)
    next_orig = np.empty(n_orig, dtype=np.int64)
    for m, b in enumerate(bounds):
        k0, k = first_unit[m], len(b) - 1
        next_orig[k0 : k0 + k] = np.roll(np.arange(k0, k0 + k), -1)

    # transitions between every ordered pair of motions
    feats = [_features(c, moving, scale, vel_w) for c in cyc]
    transitions: list[_Transition] = []
    pair_reports = []
    for a in range(n_m):
        for b in range(n_m):
            if a != b:
                kept, pair_report = _pair_transitions(
                    cyc[a], [k for k in range(n_orig) if units[k][0] == a], cyc[b],
                    [k for k in range(n_orig) if units[k][0] == b], units, _sqdist(feats[a], feats[b]),
                    scale=scale, limit=limit, sigma=sigma, max_blend=max_blend, opts=opts,
                )
                transitions += kept
                pair_reports.append({"from": names[a], "to": names[b], **pair_report})

    # vertices: originals, then synthetic; wiring by entry/exit (see module docstring)
    n_v = n_orig + len(transitions)
    entry = np.concatenate([np.arange(n_orig), [t.u for t in transitions]]).astype(np.int64)
    exit_ = np.concatenate([np.arange(n_orig), [t.v for t in transitions]]).astype(np.int64)
    keep = np.ones(n_v, dtype=bool)
    succ_lists = _wire(entry, exit_, next_orig, keep)
    rows = np.repeat(np.arange(n_v), [len(s) for s in succ_lists])
    cols = np.concatenate([np.asarray(s, dtype=np.int64) for s in succ_lists]) if n_v else np.zeros(0, np.int64)
    adj = csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n_v, n_v))
    n_comp, labels = connected_components(adj, directed=True, connection="strong")
    sizes = np.bincount(labels, minlength=n_comp)
    keep = labels == int(np.argmax(sizes))
    motions_kept = {units[int(e)][0] for e in entry[keep]} | {units[int(x)][0] for x in exit_[keep]}
    if len(motions_kept) != n_m:
        lost = [names[m] for m in range(n_m) if m not in motions_kept]
        raise ValueError(f"motion graph: no strongly connected graph holds every motion (unreachable: {lost})")
    n_pruned_orig = int(np.sum(~keep[:n_orig]))
    n_pruned_syn = int(np.sum(~keep[n_orig:]))
    old_ids = np.flatnonzero(keep)
    new_id = np.full(n_v, -1, dtype=np.int64)
    new_id[old_ids] = np.arange(old_ids.size)
    succ_lists = _wire(entry, exit_, next_orig, keep)
    # a kept synthetic vertex implies its u and v are kept (u reaches its cycle, which feeds it)
    assert np.all(new_id[entry[old_ids]] >= 0) and np.all(new_id[exit_[old_ids]] >= 0)

    # arrays
    frames_list, kinds, motion, from_motion, from_range, to_range, blend, dist = [], [], [], [], [], [], [], []
    for old in old_ids:
        if old < n_orig:
            m, s0, s1 = units[old]
            frames_list.append(cyc[m][s0:s1])
            kinds.append(KIND_ORIGINAL)
            motion.append(m)
            from_motion.append(m)
            from_range.append((s0, s1))
            to_range.append((s0, s1))
            blend.append(0)
            dist.append(0.0)
        else:
            t = transitions[old - n_orig]
            ma, a0, _ = units[t.u]
            mb, b0, b1 = units[t.v]
            frames_list.append(t.frames)
            kinds.append(t.kind)
            motion.append(mb)
            from_motion.append(ma)
            from_range.append((a0, a0 + t.i + 1))
            to_range.append((b0 + t.j, b1))
            blend.append(t.blend_frames)
            dist.append(t.distance)
    lengths = np.array([f.shape[0] for f in frames_list], dtype=np.int64)
    stops = np.cumsum(lengths)
    starts = stops - lengths
    succ_new = [new_id[np.asarray(succ_lists[old], dtype=np.int64)] for old in old_ids]
    s_len = np.array([len(s) for s in succ_new], dtype=np.int64)
    s_stops = np.cumsum(s_len)
    kinds_arr = np.array(kinds, dtype=np.int8)
    probs = _probabilities(kinds_arr, np.array(motion), succ_new, n_m)
    graph = MotionGraph(
        motion_names=names,
        dof_names=tuple(dof_names),
        fps=fps,
        unit_frames=L,
        frames=np.concatenate(frames_list, axis=0),
        range_starts=starts,
        range_stops=stops,
        successors=np.concatenate(succ_new) if succ_new else np.zeros(0, np.int64),
        successor_starts=s_stops - s_len,
        successor_stops=s_stops,
        probabilities=probs,
        kind=kinds_arr,
        motion=np.array(motion),
        from_motion=np.array(from_motion),
        from_range=np.array(from_range, dtype=np.int64).reshape(-1, 2),
        to_range=np.array(to_range, dtype=np.int64).reshape(-1, 2),
        entry_vertex=new_id[entry[old_ids]],
        exit_vertex=new_id[exit_[old_ids]],
        blend_frames=np.array(blend),
        distance=np.array(dist),
        cycle_frames=np.array([c.shape[0] for c in cyc]),
        motion_span=span,
    )
    steps = edge_steps(graph)
    inner = [np.abs(np.diff(graph.frames_of(v), axis=0)) for v in range(graph.n_vertices)]
    inner_max = np.max(np.concatenate([s for s in inner if s.size] or [np.zeros((1, n_d))]), axis=0) / scale
    bmax = (steps.max(axis=0) if steps.size else np.zeros(n_d)) / scale
    ref_max = float(ref[moving].max()) if np.any(moving) else 1.0
    syn = []
    for v in np.flatnonzero(graph.is_synthetic):
        t = transitions[int(old_ids[v]) - n_orig]
        syn.append({
            "vertex": int(v),
            "case": KIND_NAMES[t.kind],
            "spec_case": "i < j" if t.kind == KIND_BLEND else "i >= j",
            "n_frames": int(t.n_frames),
            "blend_frames": int(t.blend_frames),
            "from": names[int(graph.from_motion[v])],
            "to": names[int(graph.motion[v])],
            "from_unit": int(new_id[t.u]),
            "to_unit": int(new_id[t.v]),
            "i": t.i,
            "j": t.j,
            "distance": t.distance,
            "step_ratio": t.step_ratio,
            "probabilities": [float(x) for x in graph.probabilities[v]],
        })
    report = {
        "motions": list(names),
        "cycle_frames": [int(c.shape[0]) for c in cyc],
        "units_per_motion": [len(b) - 1 for b in bounds],
        "n_vertices": graph.n_vertices,
        "n_original": int(np.sum(~graph.is_synthetic)),
        "n_synthetic": int(np.sum(graph.is_synthetic)),
        "n_edges": graph.n_edges,
        "synthetic": syn,
        "transitions": pair_reports,
        "pruned": {"original_vertices": n_pruned_orig, "synthetic_vertices": n_pruned_syn,
                   "strong_components": int(n_comp)},
        "max_boundary_step_ratio": float(bmax[moving].max() / ref_max) if np.any(moving) else 0.0,
        "max_step_ratio": float(max(bmax[moving].max(), inner_max[moving].max()) / ref_max) if np.any(moving) else 0.0,
        "max_per_dof_step_ratio": float(np.max(np.maximum(bmax, inner_max)[moving] / limit[moving])) if np.any(moving) else 0.0,
        "velocity_weight_frames": vel_w,
        "typical_step": sigma,
        "build_s": time.perf_counter() - t_start,
    }
    return graph, report


def _wire(entry: np.ndarray, exit_: np.ndarray, next_orig: np.ndarray, keep: np.ndarray) -> list[list[int]]:
    """Successor lists: x -> y iff y (kept) begins where x's exit unit continues, i.e.
    ``entry[y] == next_orig[exit[x]]``; the original vertex first, then synthetic by index."""
    by_entry: dict[int, list[int]] = {}
    for y in range(entry.shape[0]):
        if keep[y]:
            by_entry.setdefault(int(entry[y]), []).append(y)
    out = []
    for x in range(entry.shape[0]):
        if not keep[x]:
            out.append([])
            continue
        out.append(sorted(by_entry.get(int(next_orig[exit_[x]]), []), key=lambda y: (y != entry[y], y)))
    return out


def _probabilities(kind: np.ndarray, motion: np.ndarray, successors: list[np.ndarray], n_motions: int) -> np.ndarray:
    """100 / 0 on original vertices; on synthetic ones the mean over their neighbours
    (predecessors and successors), solved jointly where neighbours are synthetic."""
    n = kind.shape[0]
    probs = np.zeros((n, n_motions))
    orig = kind == KIND_ORIGINAL
    probs[np.flatnonzero(orig), motion[orig]] = 100.0
    syn = np.flatnonzero(~orig)
    if syn.size == 0:
        return probs
    nbrs: list[set[int]] = [set() for _ in range(n)]
    for x in range(n):
        for y in successors[x]:
            y = int(y)
            if y != x:
                nbrs[x].add(y)
                nbrs[y].add(x)
    pos = {int(s): k for k, s in enumerate(syn)}
    a = np.zeros((syn.size, syn.size))
    rhs = np.zeros((syn.size, n_motions))
    for k, s in enumerate(syn):
        nb = nbrs[int(s)]
        if not nb:
            raise ValueError(f"synthetic vertex {int(s)} has no neighbours")
        a[k, k] = len(nb)
        for t in nb:
            if t in pos:
                a[k, pos[t]] -= 1.0
            else:
                rhs[k] += probs[t]
    probs[syn] = np.linalg.solve(a, rhs)
    return probs


def _design_cycles(design: DesignData, params: Parameters) -> tuple[list[str], list[np.ndarray], list[float], np.ndarray]:
    """The distinct cyclic motions of a design (deduplicated by name, spec order) as seamless
    cycles at the internal rate, with the designed per-DOF maximum steps."""
    seen: dict[str, tuple] = {}
    for pair, motion, _perf in design.cyclic:
        if pair.name in seen:
            continue
        seen[pair.name] = (pair, motion)
    table = design.table
    scale = table.upper - table.lower
    names, cycles, periods, steps = [], [], [], []
    for name, (pair, motion) in seen.items():
        dofs = np.asarray(motion.dofs, dtype=float)
        end_gap = 0.0
        try:
            anim = design.character.animation(pair.animation)
            src = anim.source_duration_s
        except (ValueError, AttributeError):
            anim, src = None, None
        fps_motion = float(motion.fps)
        if abs(fps_motion - params.fps) > 1e-9:
            from ..core.motion import resample_linear

            dofs = resample_linear(dofs, fps_motion, params.fps)
            fps_motion = params.fps
        end_gap = sampled_end_gap(src, fps_motion, dofs.shape[0])
        cycle, period = seamless_cycle(dofs, scale=np.where(scale > 1e-9, scale, 0.0), sampled_end_gap=end_gap)
        names.append(name)
        cycles.append(cycle)
        periods.append(period)
        steps.append(np.abs(np.diff(dofs, axis=0)).max(axis=0))
    return names, cycles, periods, np.max(np.stack(steps), axis=0)


def build_motion_graph(
    design: DesignData, params: Parameters | None = None, *, options: GraphOptions | None = None
) -> tuple[MotionGraph, dict]:
    """Design the character motion graph of a loaded spec.

    Parameters
    ----------
    design : DesignData — ``design.cyclic`` (one entry per performer clip; motions are
        deduplicated by ``CyclicPair.name``), ``design.table`` (ranges), ``design.character``
        (the source durations of the animations).
    params : Parameters, optional — ``fps`` and ``unit_frames`` (L); default the spec's.
    options : GraphOptions, optional.

    Returns
    -------
    graph : MotionGraph
    report : dict — ``motions``, ``cycle_frames``, ``period_frames`` (estimated, fractional),
        ``units_per_motion``, ``n_vertices``, ``n_original``, ``n_synthetic``, ``n_edges``,
        ``synthetic`` (per synthetic vertex: ``case`` "blend"/"splice", ``spec_case``,
        ``n_frames``, ``blend_frames``, ``from``/``to`` motion, ``from_unit``/``to_unit``,
        ``i``, ``j``, ``distance``, ``step_ratio``, ``probabilities``), ``transitions`` (per
        ordered motion pair: candidates, step-test and distance rejections, kept, distances),
        ``pruned`` (vertices removed outside the largest strongly connected component),
        ``max_boundary_step_ratio`` (largest range-normalised step across any edge over the
        largest range-normalised step inside the designed animations), ``max_step_ratio``
        (the same including steps inside vertices), ``max_per_dof_step_ratio``, ``build_s``.
    """
    t0 = time.perf_counter()
    params = params or design.spec.parameters
    names, cycles, periods, ref_steps = _design_cycles(design, params)
    table = design.table
    graph, report = build_motion_graph_from_cycles(
        names,
        cycles,
        lower=table.lower,
        upper=table.upper,
        dof_names=table.names,
        fps=params.fps,
        unit_frames=params.unit_frames,
        reference_steps=ref_steps,
        options=options,
    )
    report["period_frames"] = [float(p) for p in periods]
    report["build_s"] = time.perf_counter() - t0
    return graph, report


# --- analysis and export ----------------------------------------------------------------------


def edge_steps(graph: MotionGraph) -> np.ndarray:
    """Per-DOF step across every edge: |first frame of the target - last frame of the source|.

    Returns
    -------
    ndarray of shape (n_edges, n_dofs), in the same order as :meth:`MotionGraph.edges`.
    """
    e = graph.edges()
    if e.shape[0] == 0:
        return np.zeros((0, graph.n_dofs))
    return np.abs(graph.frames[graph.range_starts[e[:, 1]]] - graph.frames[graph.range_stops[e[:, 0]] - 1])


def is_strongly_connected(graph: MotionGraph) -> bool:
    """Whether every vertex can reach every other."""
    e = graph.edges()
    adj = csr_matrix((np.ones(e.shape[0]), (e[:, 0], e[:, 1])), shape=(graph.n_vertices, graph.n_vertices))
    n_comp, _ = connected_components(adj, directed=True, connection="strong")
    return n_comp == 1


def graph_to_json(graph: MotionGraph, *, include_frames: bool = False) -> dict:
    """The graph as plain JSON-able data (vertices with kind, motions, frame counts and ranges,
    probabilities and successors; the edge list), for dumps and inspection.

    ``include_frames`` adds each vertex's DOF frames (lists of n_frames x n_dofs numbers).
    """
    vertices = []
    for v in range(graph.n_vertices):
        item = {
            "id": v,
            "kind": KIND_NAMES[int(graph.kind[v])],
            "motion": graph.motion_names[int(graph.motion[v])],
            "from_motion": graph.motion_names[int(graph.from_motion[v])],
            "n_frames": int(graph.vertex_lengths[v]),
            "from_frames": [int(x) for x in graph.from_range[v]],
            "to_frames": [int(x) for x in graph.to_range[v]],
            "entry_vertex": int(graph.entry_vertex[v]),
            "exit_vertex": int(graph.exit_vertex[v]),
            "blend_frames": int(graph.blend_frames[v]),
            "distance": float(graph.distance[v]),
            "probabilities": {n: float(p) for n, p in zip(graph.motion_names, graph.probabilities[v], strict=True)},
            "successors": [int(s) for s in graph.successors_of(v)],
        }
        if include_frames:
            item["frames"] = graph.frames_of(v).tolist()
        vertices.append(item)
    synthetic = graph.is_synthetic
    return {
        "format": "creature-puppet/motion-graph",
        "version": GRAPH_FORMAT_VERSION,
        "motions": list(graph.motion_names),
        "fps": graph.fps,
        "unit_frames": graph.unit_frames,
        "cycle_frames": [int(x) for x in graph.cycle_frames],
        "n_vertices": graph.n_vertices,
        "n_original": int(np.sum(~synthetic)),
        "n_synthetic": int(np.sum(synthetic)),
        "n_edges": graph.n_edges,
        "vertices": vertices,
        "edges": graph.edges().tolist(),
    }
