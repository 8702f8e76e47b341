"""Small PNG figures of the evaluation (matplotlib, Agg): a leg DOF over time under each method
beside the designed cycle, footfall diagrams (feet x time, stance bars), and the class timeline
over the performer's clip. Each function takes plain arrays and writes one file atomically."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..io.files import atomic_write

if TYPE_CHECKING:
    from ..classify.reliability import Reliability

__all__ = ["METHOD_COLORS", "plot_class_timeline", "plot_footfall", "plot_leg_dof", "plot_reliability"]

#: Line colours of the methods (and the designed cycle).
METHOD_COLORS: dict[str, str] = {"pose_only": "#1f77b4", "designed_only": "#2ca02c", "hybrid": "#d62728",
                                 "designed": "#555555", "truth": "#555555"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> None:
    plt = _plt()
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=80)
    plt.close(fig)


def plot_leg_dof(path: str | Path, values: Mapping[str, Sequence[float]], designed_cycle: Sequence[float], *, fps: float,
                 dof_name: str, designed_motion: str, segments: Sequence[tuple[int, int, str]] = (),
                 title: str = "") -> None:
    """One DOF over time under each method (left) beside two periods of the designed cycle (right).

    Parameters
    ----------
    values : method -> (n_ticks,) DOF values, radians or units.
    designed_cycle : (T,) the DOF over one designed cycle.
    segments : (start, stop, name) pieces of the performance, drawn as bands.
    """
    plt = _plt()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 2.8), gridspec_kw={"width_ratios": [4, 1]}, sharey=True)
    for k, (a, b, name) in enumerate(segments):
        if k % 2:
            ax.axvspan(a / fps, b / fps, color="#eeeeee", lw=0)
        ax.text((a + b) / 2 / fps, 1.0, name, transform=ax.get_xaxis_transform(), ha="center", va="bottom", fontsize=7)
    for name, v in values.items():
        v = np.asarray(v, dtype=float)
        ax.plot(np.arange(v.size) / fps, v, lw=1.2, color=METHOD_COLORS.get(name), label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(dof_name, fontsize=8)
    ax.legend(fontsize=7, loc="lower right", ncol=3)
    c = np.tile(np.asarray(designed_cycle, dtype=float), 2)
    bx.plot(np.arange(c.size) / fps, c, color=METHOD_COLORS["designed"], lw=1.2)
    bx.set_title(f"designed {designed_motion}", fontsize=8)
    bx.set_xlabel("time (s)")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def plot_footfall(path: str | Path, stance: Mapping[str, Sequence[Sequence[int]]], *, feet: Sequence[str], fps: float,
                  title: str = "") -> None:
    """Footfall diagrams: one panel per pattern (the designed gait and each method), a row per
    foot, a bar where the foot is planted.

    Parameters
    ----------
    stance : name -> (n_feet, n_frames) 0/1 stance flags.
    feet : foot names (row labels).
    """
    plt = _plt()
    names = list(stance)
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 0.55 * len(feet) * len(names) + 0.8), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names, strict=True):
        s = np.asarray(stance[name], dtype=bool)
        for f in range(s.shape[0]):
            col = s[f]
            edges = np.flatnonzero(np.diff(np.concatenate([[0], col.astype(int), [0]])))
            bars = [(a / fps, (b - a) / fps) for a, b in zip(edges[::2], edges[1::2], strict=True)]
            ax.broken_barh(bars, (f - 0.35, 0.7), color=METHOD_COLORS.get(name, "#555555"))
        ax.set_yticks(range(s.shape[0]))
        ax.set_yticklabels(feet, fontsize=6)
        ax.set_ylim(-0.6, s.shape[0] - 0.4)
        ax.invert_yaxis()
        ax.set_ylabel(name, fontsize=7, rotation=0, ha="right", va="center")
    axes[-1, 0].set_xlabel("time (s)")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def plot_class_timeline(path: str | Path, truth: Sequence[str], labels: Mapping[str, Sequence[str]], *,
                        classes: Sequence[str], fps: float, segments: Sequence[tuple[int, int, str]] = (),
                        title: str = "") -> None:
    """The performer's truth and each classifying method's label per tick, as coloured bands.

    Parameters
    ----------
    truth : (n_ticks,) truth class per tick (``"?"`` where open).
    labels : method -> (n_ticks,) the recogniser's label at each tick.
    classes : the classes, for the colours.
    """
    plt = _plt()
    rows = {"truth": list(truth), **{k: list(v) for k, v in labels.items()}}
    palette = ["#bbbbbb", "#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b"]
    color = {c: palette[k % len(palette)] for k, c in enumerate(classes)}
    color["?"] = "#ffffff"
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(rows) + 0.9))
    for r, seq in enumerate(rows.values()):
        seq = np.asarray(seq)
        k = 0
        while k < seq.size:
            j = k
            while j < seq.size and seq[j] == seq[k]:
                j += 1
            ax.broken_barh([(k / fps, (j - k) / fps)], (r - 0.4, 0.8), color=color.get(str(seq[k]), "#000000"))
            k = j
    for a, _b, _name in segments:
        ax.axvline(a / fps, color="k", lw=0.5)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(list(rows), fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("time (s)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=color[c]) for c in classes]
    ax.legend(handles, classes, fontsize=7, loc="center left", bbox_to_anchor=(1.005, 0.5), frameon=False)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def plot_reliability(tables: Mapping[str, Reliability], path: str | Path, *, title: str = "reliability") -> Path:
    """Draw reliability diagrams (accuracy against mean confidence per bin, one line per table,
    with the diagonal of perfect calibration) to an image file (``.png``, ``.svg``, ...).

    Parameters
    ----------
    tables : name -> Reliability (e.g. one per protocol or per probability method).
    path : the image file to write.

    Returns
    -------
    Path — the file written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.5, 4.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1], color="0.6", linestyle="--", linewidth=1, label="calibrated")
    for name, r in tables.items():
        ok = r.count > 0
        ax.plot(r.confidence[ok], r.accuracy[ok], marker="o", label=f"{name} (ECE {r.ece:.3f})")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("confidence (largest probability)")
    ax.set_ylabel("accuracy")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(out, "wb") as f:
        fig.savefig(f, format=out.suffix.lstrip(".") or "png")
    return out
