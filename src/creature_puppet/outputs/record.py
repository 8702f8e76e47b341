"""The live recorder: every output tick appended to preallocated arrays; on close (the loop's
one stop path: Ctrl-C, ``--duration`` or the end of the source) the session is written
atomically as the creature's animation, ``.glb`` and/or ``.bvh``, with the writers of
:mod:`creature_puppet.outputs.export` (the same files ``creature-puppet run`` writes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.conventions import N_PERFORMER_JOINTS
from ..runtime.puppeteer import Performance


class Recorder:
    """Collect the ticks of a live session and write them on :meth:`close`.

    Parameters
    ----------
    model : PuppetModel
    glb : path of the .glb to write (the creature with the animation ``puppet``), or None.
    bvh : path of the .bvh to write, or None.
    capacity_ticks : initial capacity; the arrays double when full (never per tick).
    """

    def __init__(self, model, *, glb: str | Path | None = None, bvh: str | Path | None = None,
                 capacity_ticks: int = 30 * 60 * 5):
        self.model = model
        self.glb = None if glb is None else Path(glb)
        self.bvh = None if bvh is None else Path(bvh)
        self.fps = float(model.parameters.fps)
        self.n = 0
        self.written: list[Path] = []
        self._alloc(max(int(capacity_ticks), 16))

    def _alloc(self, cap: int) -> None:
        n_dofs = self.model.table.n_dofs
        new = {
            "dofs": np.zeros((cap, n_dofs)),
            "root_position": np.zeros((cap, 3)),
            "root_yaw": np.zeros(cap),
            "vertices": np.zeros(cap, dtype=np.int64),
            "from_graph": np.zeros((cap, n_dofs), dtype=np.float32),
            "step_s": np.zeros(cap),
            "performer": np.zeros((cap, N_PERFORMER_JOINTS, 3)),
            "labels": np.zeros(cap, dtype=np.int32),
        }
        old = getattr(self, "_a", None)
        if old is not None:
            for k, arr in new.items():
                arr[: self.n] = old[k][: self.n]
        else:
            self._label_names: list[str] = []
            self._label_index: dict[str, int] = {}
        self._a = new
        self.capacity = cap

    def send(self, tick) -> None:
        """Append one :class:`~creature_puppet.runtime.live.LiveTick` (copies its arrays)."""
        if self.n == self.capacity:
            self._alloc(2 * self.capacity)
        a, k, st = self._a, self.n, tick.state
        a["dofs"][k] = st.dofs
        a["root_position"][k] = st.root_position
        a["root_yaw"][k] = st.root_yaw
        a["vertices"][k] = st.vertex
        a["from_graph"][k] = st.from_graph
        a["step_s"][k] = st.step_s
        a["performer"][k] = tick.performer
        li = self._label_index.get(st.label)
        if li is None:
            li = self._label_index[st.label] = len(self._label_names)
            self._label_names.append(st.label)
        a["labels"][k] = li
        self.n += 1

    def performance(self) -> Performance:
        """The recorded ticks as a :class:`~creature_puppet.runtime.Performance`."""
        a, n = self._a, self.n
        return Performance(fps=self.fps, dofs=a["dofs"][:n].copy(), root_position=a["root_position"][:n].copy(),
                           root_yaw=a["root_yaw"][:n].copy(),
                           labels=tuple(self._label_names[i] for i in a["labels"][:n]),
                           vertices=a["vertices"][:n].copy(), from_graph=a["from_graph"][:n].copy(),
                           step_s=a["step_s"][:n].copy(), performer=a["performer"][:n].copy())

    def describe(self) -> str:
        outs = [str(p) for p in (self.glb, self.bvh) if p is not None]
        return f"recording to {', '.join(outs)} on stop"

    @property
    def counters(self) -> dict[str, int]:
        return {"ticks": self.n}

    def close(self) -> None:
        """Write the files (atomically: a temporary file, then a rename); nothing without ticks."""
        from .export import write_bvh_performance, write_glb_performance

        if self.n == 0 or self.written:
            return
        perf = self.performance()
        if self.glb is not None:
            write_glb_performance(self.glb, self.model, perf)
            self.written.append(self.glb)
        if self.bvh is not None:
            write_bvh_performance(self.bvh, self.model, perf)
            self.written.append(self.bvh)
