"""The motion graph drawn as the thesis's figure 5.3: each cyclic motion's units on a ring in its
colour, synthetic vertices in orange between the motions they join (a square for a splice,
``i >= j``; a diamond for a blend, ``i < j``), every vertex labelled with its frame count, edges
as arrows.

Output only: matplotlib's Agg canvas, no pyplot and no global backend switch. matplotlib is
imported when a figure is drawn, so importing this module does not need it.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..graph import KIND_BLEND, KIND_ORIGINAL, KIND_SPLICE, MotionGraph
from ..io.files import write_bytes_atomic

__all__ = ["graph_layout", "plot_motion_graph"]

#: Motion colours (tab10 without its orange, which marks synthetic vertices as in figure 5.3).
MOTION_COLOURS = ("#1f77b4", "#2ca02c", "#9467bd", "#d62728", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
SYNTHETIC_COLOUR = "#ff7f0e"


def graph_layout(graph: MotionGraph) -> np.ndarray:
    """Positions for drawing, in inches at the figure's scale: each motion's original units on a
    ring, in time order clockwise from the top (rings in a row for two motions, on a circle for
    more); the synthetic vertices joining motions a and b in columns across the midpoint between
    their rings, those from a to b on one side of the line between the rings, those from b to a
    on the other (at most five to a column).

    Returns
    -------
    ndarray of shape (n_vertices, 2), float.
    """
    return _layout(graph)[0]


def _layout(graph: MotionGraph) -> tuple[np.ndarray, list[tuple[np.ndarray, int, int]]]:
    """Vertex positions and, per direction of transition, where its label goes (beyond the
    outermost row) with the from and to motion."""
    n_m = graph.n_motions
    pos = np.zeros((graph.n_vertices, 2))
    labels: list[tuple[np.ndarray, int, int]] = []
    orig = np.flatnonzero(graph.kind == KIND_ORIGINAL)
    syn = np.flatnonzero(graph.kind != KIND_ORIGINAL)
    per_col, row_gap, col_gap = 5, 0.5, 0.55
    groups: dict[tuple[int, int], list[int]] = {}
    for v in syn:
        a, b = int(graph.from_motion[v]), int(graph.motion[v])
        groups.setdefault((min(a, b), max(a, b)), []).append(int(v))
    n_units = np.array([np.sum(graph.motion[orig] == m) for m in range(n_m)])
    radii = 1.0 + 0.1 * np.maximum(n_units - 4, 0)
    most = max((max(sum(graph.from_motion[v] == a for v in g), sum(graph.from_motion[v] != a for v in g))
                for (a, _), g in groups.items()), default=0)
    n_cols = int(np.ceil(most / per_col)) if most else 0
    gap = 2 * float(radii.max()) + 1.5 + col_gap * n_cols  # distance between neighbouring ring centres
    if n_m <= 2:
        centres = np.stack([np.arange(n_m) * gap, np.zeros(n_m)], axis=1)
    else:
        ang = np.pi / 2 + 2 * np.pi * np.arange(n_m) / n_m
        # far enough apart that the columns of one pair stay clear of the others
        side = max(gap, 2 * np.sqrt(3) * (0.45 + row_gap * min(most, per_col)) + 1.0)
        centres = side / (2 * np.sin(np.pi / n_m)) * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    for m in range(n_m):
        units = orig[graph.motion[orig] == m]
        units = units[np.argsort(graph.from_range[units, 0])]
        theta = np.pi / 2 - 2 * np.pi * np.arange(units.size) / max(units.size, 1)
        pos[units] = centres[m] + radii[m] * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    for (a, b), members in groups.items():
        d = centres[b] - centres[a]
        along = d / max(float(np.hypot(*d)), 1e-9)
        normal = np.array([-along[1], along[0]])
        if normal[1] < 0 or (normal[1] == 0 and normal[0] < 0):
            normal = -normal
        mid = 0.5 * (centres[a] + centres[b])
        forward = sorted((v for v in members if graph.from_motion[v] == a), key=lambda v: (graph.entry_vertex[v], v))
        backward = sorted((v for v in members if graph.from_motion[v] != a), key=lambda v: (graph.entry_vertex[v], v))
        for sign, vs, (src, dst) in ((1.0, forward, (a, b)), (-1.0, backward, (b, a))):
            cols = int(np.ceil(len(vs) / per_col))
            for k, v in enumerate(vs):
                row, col = k % per_col, k // per_col
                pos[v] = mid + normal * sign * (0.45 + row_gap * row) + along * (col - (cols - 1) / 2) * col_gap
            if vs:
                labels.append((mid + normal * sign * (0.45 + row_gap * min(len(vs), per_col) + 0.05), src, dst))
    return pos, labels


def plot_motion_graph(
    graph: MotionGraph,
    path: str | Path,
    *,
    title: str | None = None,
    dpi: int = 150,
) -> Path:
    """Draw ``graph`` to a PNG file at ``path`` (written atomically) and return the path.

    Vertices are coloured by motion (synthetic ones orange, shaped by case), labelled with their
    frame counts; the legend names the motions and the counts of vertices and edges.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrowPatch

    pos, labels = _layout(graph)
    n_syn = int(np.sum(graph.kind != KIND_ORIGINAL))
    extent = np.ptp(pos, axis=0) + 2.0
    fig = Figure(figsize=(float(np.clip(extent[0] * 0.75, 6.0, 30.0)), float(np.clip(extent[1] * 0.75 + 1.2, 4.0, 30.0))))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.set_aspect("equal")
    ax.axis("off")
    size = 18.0  # marker size in points

    for src, dst in graph.edges():
        same = graph.kind[src] == KIND_ORIGINAL and graph.kind[dst] == KIND_ORIGINAL
        colour = MOTION_COLOURS[int(graph.motion[src]) % len(MOTION_COLOURS)] if same else "#555555"
        ax.add_patch(FancyArrowPatch(
            tuple(pos[src]), tuple(pos[dst]), arrowstyle="-|>", mutation_scale=9,
            connectionstyle="arc3,rad=0.18", color=colour, lw=0.9, alpha=0.8 if same else 0.5,
            shrinkA=size * 0.55, shrinkB=size * 0.55, zorder=1,
        ))
    for v in range(graph.n_vertices):
        kind = int(graph.kind[v])
        if kind == KIND_ORIGINAL:
            face, marker = MOTION_COLOURS[int(graph.motion[v]) % len(MOTION_COLOURS)], "o"
        else:
            face, marker = SYNTHETIC_COLOUR, ("s" if kind == KIND_SPLICE else "D")
        ax.plot(*pos[v], marker=marker, markersize=size if marker != "D" else size * 0.85, color=face,
                markeredgecolor="black", markeredgewidth=0.8, zorder=2)
        ax.text(*pos[v], str(int(graph.vertex_lengths[v])), ha="center", va="center", fontsize=7,
                color="white" if kind == KIND_ORIGINAL else "black", zorder=3, fontweight="bold")
    for m, name in enumerate(graph.motion_names):
        units = pos[(graph.kind == KIND_ORIGINAL) & (graph.motion == m)]
        if units.size:
            ax.text(units[:, 0].mean(), units[:, 1].max() + 0.55, f"{name} ({int(graph.cycle_frames[m])} frames)",
                    ha="center", va="bottom", fontsize=9,
                    color=MOTION_COLOURS[m % len(MOTION_COLOURS)], fontweight="bold")
    for anchor, a, b in labels:
        ax.text(anchor[0], anchor[1], f"{graph.motion_names[a]} \u2192 {graph.motion_names[b]}", ha="center",
                va="center", fontsize=7, color="#444444",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8}, zorder=4)
    handles = [Line2D([], [], marker="o", ls="", color=MOTION_COLOURS[m % len(MOTION_COLOURS)],
                      markeredgecolor="black", label=name) for m, name in enumerate(graph.motion_names)]
    if np.any(graph.kind == KIND_SPLICE):
        handles.append(Line2D([], [], marker="s", ls="", color=SYNTHETIC_COLOUR, markeredgecolor="black",
                              label="synthetic: splice (i \u2265 j)"))
    if np.any(graph.kind == KIND_BLEND):
        handles.append(Line2D([], [], marker="D", ls="", color=SYNTHETIC_COLOUR, markeredgecolor="black",
                              label="synthetic: blend (i < j)"))
    ax.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, -0.12), ncol=min(len(handles), 4),
              fontsize=8, frameon=False)
    heading = title if title is not None else "Character motion graph"
    ax.set_title(f"{heading}\n{graph.n_vertices} vertices ({graph.n_vertices - n_syn} original, {n_syn} synthetic), "
                 f"{graph.n_edges} edges; numbers are frames at {graph.fps:g} fps", fontsize=9)
    pad = 0.9
    ax.set_xlim(pos[:, 0].min() - pad, pos[:, 0].max() + pad)
    ax.set_ylim(pos[:, 1].min() - pad, pos[:, 1].max() + pad + 0.5)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    path = Path(path)
    write_bytes_atomic(path, buf.getvalue())
    return path
