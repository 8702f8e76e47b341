"""Motion graph stage (SPEC sections 3 and 4): the character motion graph over motion units of
the creature's designed cycles, its design, and the walking rule the runtime follows.

What lives here
    :mod:`~creature_puppet.graph.graph` the graph as data (:class:`MotionGraph`, struct of
    arrays, saved in the model file), the walking rule (:func:`next_vertex`,
    :func:`start_vertex`) and analysis (:func:`edge_steps`, :func:`graph_to_json`);
    :mod:`~creature_puppet.graph.transitions` the transition search between two motions'
    cycles; :mod:`~creature_puppet.graph.build` the design (:class:`GraphOptions`,
    :func:`build_motion_graph`). The figure is drawn in
    :mod:`creature_puppet.outputs.graph_plot`.

What it may import
    numpy, scipy.sparse, and :mod:`creature_puppet.core`, :mod:`creature_puppet.features`,
    :mod:`creature_puppet.config`. Not io, outputs, evaluation, cli, or any plotting package.
"""

from ..features.cycles import seamless_cycle
from .build import GraphOptions, build_motion_graph, build_motion_graph_from_cycles
from .graph import (
    GRAPH_FORMAT_VERSION,
    KIND_BLEND,
    KIND_NAMES,
    KIND_ORIGINAL,
    KIND_SPLICE,
    MotionGraph,
    edge_steps,
    graph_to_json,
    is_strongly_connected,
    next_vertex,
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
