"""The character motion graph (SPEC section 3) and its walking rule (SPEC section 4).

The figure lives in :mod:`creature_puppet.graph.plot` (imported on its own: it needs matplotlib).
"""

from .motion_graph import (
    GRAPH_FORMAT_VERSION,
    KIND_BLEND,
    KIND_NAMES,
    KIND_ORIGINAL,
    KIND_SPLICE,
    GraphOptions,
    MotionGraph,
    build_motion_graph,
    build_motion_graph_from_cycles,
    edge_steps,
    graph_to_json,
    is_strongly_connected,
    next_vertex,
    seamless_cycle,
    start_vertex,
    unit_bounds,
)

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
