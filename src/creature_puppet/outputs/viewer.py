"""The browser viewer: the performer's skeleton and the skinned creature side by side, live or
replayed, served by viser on 127.0.0.1.

::

    tick thread:  LiveLoop -> ViewerSink.send(tick)   copies the tick into a one-slot mailbox (never blocks)
    push thread:  mailbox -> skin the mesh (numpy LBS) -> one batched viser update per frame

Scene (Y up, metres): the performer on the left, the creature on the right, each on its own
ground grid. With *follow* on (the default) the view follows each figure's travel: the figure
stays in its half and its grid slides under it; with follow off the figures walk over fixed
grids and *reset position* brings them back to their marks. The creature is scaled to a
common size (its longest bind-pose extent 1.8 m) and drawn from the model's own mesh; a
texture, if the mesh has one, is sampled per face and quantised to a few colours (viser's
updatable meshes carry one colour each, so the mesh is split into one mesh per colour over
shared vertices). Over the mesh, the creature's bones are drawn in the colour of what drives
them: orange where the designed cycle (the motion graph) drives the joint's DOFs, blue where
the pose mapping does (the per-DOF graph weight of the tick, averaged per joint; in between
while a fade runs); *x-ray* makes the mesh translucent so the bones show.

Per frame only vertex positions (one array per colour group) and the bone segments are sent,
in one batched message (``server.atomic()``): LIBRARIES.md measured CPU skinning plus a
vertex update at ~10x less than per-bone messages. The mesh faces, colours and grids are sent
once.

The overlay (GUI panel) shows the recognised class and its probability, the graph vertex,
the body parts driven by the cycle and by the mapping, input and output rates and the
tick's latency (from the loop's ring); it is refreshed a few times a second. Controls:
pause (freezes the view; the loop goes on), follow, reset position, x-ray, the One Euro
filter (live), the model (switch between the models given on the command line), and in a
replay a timeline scrubber with play.
"""

from __future__ import annotations

import contextlib
import io
import queue
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..core.conventions import NON_CYCLIC, PERFORMER_INDEX, PERFORMER_PARENTS

#: The creature's longest bind-pose extent in the view, metres.
CREATURE_SIZE_M = 1.8
#: Where the two figures stand (x, metres): performer left, creature right.
PERFORMER_X = -1.1
CREATURE_X = 1.1
#: Colours of the driving overlay: designed cycle (graph) and pose mapping.
GRAPH_RGB = np.array([235, 120, 20], dtype=float)
MAPPING_RGB = np.array([30, 110, 220], dtype=float)
PERFORMER_RGB = (44, 93, 138)
#: Each figure's ground grid: its side and cell, metres (side + cell < the figures' distance).
GRID_M = 1.9
GRID_CELL_M = 0.25
_TORSO = PERFORMER_INDEX["torso"]
_PERF_BONES = np.array([(j, p) for j, p in enumerate(PERFORMER_PARENTS) if p >= 0], dtype=np.int64)


def texture_face_colors(mesh, n_colors: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Colour groups of a mesh's faces from its texture (or its base colour).

    Parameters
    ----------
    mesh : SkinnedMesh
    n_colors : at most this many groups.

    Returns
    -------
    group : ndarray of shape (n_faces,), int — the colour group of each face.
    palette : ndarray of shape (n_groups, 3), uint8 — sRGB colour of each group.
    """
    base = np.clip(np.asarray(mesh.base_color[:3], dtype=float), 0, 1)
    n_faces = mesh.faces.shape[0]
    if mesh.texture_png is None or mesh.uvs is None or n_faces == 0:
        return np.zeros(n_faces, dtype=np.int64), (base[None] * 255).astype(np.uint8)
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(mesh.texture_png)).convert("RGB"), dtype=float)
    h, w = img.shape[:2]
    uv = mesh.uvs[mesh.faces]  # (F, 3, 2): sample at the corners and the centre, average
    pts = np.concatenate([uv, uv.mean(axis=1, keepdims=True)], axis=1)
    u = np.mod(pts[..., 0], 1.0)
    v = np.mod(pts[..., 1], 1.0)  # glTF: origin top left, as the image rows
    px = np.clip((u * w).astype(np.int64), 0, w - 1)
    py = np.clip((v * h).astype(np.int64), 0, h - 1)
    col = img[py, px].mean(axis=1) * base[None]  # (F, 3)
    q = Image.fromarray(col.astype(np.uint8)[None]).quantize(colors=max(1, int(n_colors)))
    group = np.asarray(q, dtype=np.int64)[0]
    pal = np.asarray(q.getpalette()[: 3 * (group.max() + 1)], dtype=np.uint8).reshape(-1, 3)
    used, group = np.unique(group, return_inverse=True)
    return group.reshape(-1), pal[used]


def joint_graph_weight(parents: np.ndarray, dof_joints: np.ndarray, from_graph: np.ndarray) -> np.ndarray:
    """Per joint, how much the designed cycle drives it: the mean graph weight of its DOFs
    (0 = the pose mapping, 1 = the graph); a joint without DOFs takes its parent's.

    Parameters
    ----------
    parents : ndarray of shape (n_joints,), int — parents before children.
    dof_joints : ndarray of shape (n_dofs,), int — the joint of each DOF (``DofTable.joints``).
    from_graph : ndarray of shape (n_dofs,) — the tick's graph weight per DOF.

    Returns
    -------
    ndarray of shape (n_joints,)
    """
    parents = np.asarray(parents)
    counts = np.bincount(dof_joints, minlength=parents.size)
    w = np.bincount(dof_joints, weights=np.asarray(from_graph, dtype=float), minlength=parents.size)
    w = w / np.maximum(counts, 1)
    for j, p in enumerate(parents):
        if counts[j] == 0 and p >= 0:
            w[j] = w[p]
    return w


class CreatureView:
    """One model's creature in a viser scene: its mesh (one viser mesh per colour group) and
    its bones coloured by what drives them. Built once; :meth:`draw` sends vertex positions
    and bone segments only.

    Parameters
    ----------
    server : viser.ViserServer
    model : PuppetModel
    name : scene node name (unique per model).
    """

    def __init__(self, server, model, name: str):
        from ..core.motion import local_from_dofs

        self.server = server
        self.model = model
        self.name = name
        c = model.character
        sk = c.skeleton
        self.parents = np.asarray(sk.parents)
        rest_lr, rest_lt = local_from_dofs(sk, model.table, np.zeros(model.table.n_dofs))
        world = c.joint_world_matrices(rest_lr, rest_lt)
        verts = [m.skin(world) for m in c.meshes] or [world[:, :3, 3]]
        allv = np.concatenate(verts)
        lo, hi = allv.min(axis=0), allv.max(axis=0)
        self.scale = CREATURE_SIZE_M / max(float((hi - lo).max()), 1e-9)
        self.floor = float(lo[1]) * self.scale
        self._dof_joint = np.asarray(model.table.joints)  # which DOFs average into a joint's driving colour
        self._bones = np.array([(j, p) for j, p in enumerate(self.parents) if p >= 0], dtype=np.int64)
        self.root = server.scene.add_frame(name, show_axes=False, position=(CREATURE_X, -self.floor, 0.0))
        self.groups = []
        for k, mesh in enumerate(c.meshes):
            group, pal = texture_face_colors(mesh)
            for g in range(pal.shape[0]):
                faces = mesh.faces[group == g]
                used, inv = np.unique(faces.reshape(-1), return_inverse=True)
                h = server.scene.add_mesh_simple(f"{name}/mesh{k}_{g}", verts[k][used] * self.scale,
                                                 inv.reshape(-1, 3), color=tuple(int(x) for x in pal[g]),
                                                 side="double", opacity=None)
                self.groups.append((k, used, h))
        seg = self._segments(world)
        self.bones = server.scene.add_line_segments(f"{name}/bones", seg, colors=np.broadcast_to(
            MAPPING_RGB.astype(np.uint8), seg.shape).copy(), thickness=6.0,
            thickness_units="screen")
        self.grid = server.scene.add_grid(f"{name}_grid", width=GRID_M, height=GRID_M, plane="xz", cell_size=GRID_CELL_M,
                                          section_size=GRID_CELL_M, position=(CREATURE_X, 0.0, 0.0))
        self.xray = False

    def _segments(self, world: np.ndarray) -> np.ndarray:
        p = world[:, :3, 3] * self.scale
        return np.stack([p[self._bones[:, 1]], p[self._bones[:, 0]]], axis=1).astype(np.float32)

    def joint_graph_weight(self, from_graph: np.ndarray) -> np.ndarray:
        """Per joint (n_joints,): see :func:`joint_graph_weight`."""
        return joint_graph_weight(self.parents, self._dof_joint, from_graph)

    def set_visible(self, visible: bool) -> None:
        self.root.visible = visible
        self.grid.visible = visible

    def set_xray(self, on: bool) -> None:
        self.xray = bool(on)
        for _, _, h in self.groups:
            h.opacity = 0.4 if on else None

    def draw(self, local_rotations: np.ndarray, local_translations: np.ndarray, root_position: np.ndarray,
             from_graph: np.ndarray, travel_origin: np.ndarray | None) -> None:
        """Pose the creature; ``travel_origin`` None follows the root (the grid slides), else the
        root travel is shown relative to that point (character units)."""
        c = self.model.character
        world = c.joint_world_matrices(local_rotations, local_translations)
        s = self.scale
        skinned = [(m.skin(world) * s).astype(np.float32) for m in c.meshes]
        for k, used, h in self.groups:
            h.vertices = skinned[k][used]
        self.bones.points = self._segments(world)
        w = self.joint_graph_weight(from_graph)[self._bones[:, 0]]
        rgb = w[:, None] * GRAPH_RGB + (1 - w[:, None]) * MAPPING_RGB
        rgb = np.where(np.isfinite(rgb), rgb, 128.0).astype(np.uint8)  # unknown (a .glb take): grey
        self.bones.colors = np.repeat(rgb[:, None, :], 2, axis=1)
        root = np.asarray(root_position, dtype=float) * s
        origin = root if travel_origin is None else np.asarray(travel_origin, dtype=float) * s
        self.root.position = (CREATURE_X - origin[0], -self.floor, -origin[2])
        self.grid.position = _grid_position(CREATURE_X, origin)

    def driving_text(self, from_graph: np.ndarray) -> tuple[str, str]:
        """Names of the joints driven by the cycle and by the mapping (active joints only)."""
        w = self.joint_graph_weight(from_graph)
        if not np.isfinite(w).all():
            return "unknown", "unknown"
        names = self.model.character.skeleton.names
        active = np.zeros(self.parents.size, dtype=bool)
        active[self._dof_joint[self.model.table.active]] = True
        g = [names[j] for j in np.flatnonzero(active & (w > 0.5))]
        m = [names[j] for j in np.flatnonzero(active & (w <= 0.5))]
        return _short(g), _short(m)


def _grid_position(x: float, origin: np.ndarray) -> tuple[float, float, float]:
    """A figure's grid stays put in the figure's world, snapped to whole cells under the view,
    so it slides by the travel and never leaves its half."""
    snap = np.round(origin[[0, 2]] / GRID_CELL_M) * GRID_CELL_M
    return (x - origin[0] + snap[0], 0.0, -origin[2] + snap[1])


def _short(names: list[str], n: int = 6) -> str:
    if not names:
        return "none"
    return ", ".join(names[:n]) + (f" (+{len(names) - n})" if len(names) > n else "")


class PerformerView:
    """The performer's 15-joint skeleton on its own ground grid (left half)."""

    def __init__(self, server):
        seg = np.zeros((len(_PERF_BONES), 2, 3), dtype=np.float32)
        self.root = server.scene.add_frame("/performer", show_axes=False, position=(PERFORMER_X, 0.0, 0.0))
        self.lines = server.scene.add_line_segments("/performer/bones", seg, colors=PERFORMER_RGB, thickness=0.035)
        self.joints = server.scene.add_point_cloud("/performer/joints", np.zeros((15, 3), dtype=np.float32),
                                                   colors=PERFORMER_RGB, point_size=0.07, point_shape="circle")
        self.grid = server.scene.add_grid("/performer_grid", width=GRID_M, height=GRID_M, plane="xz",
                                          cell_size=GRID_CELL_M, section_size=GRID_CELL_M, position=(PERFORMER_X, 0.0, 0.0))

    def draw(self, performer: np.ndarray, travel_origin: np.ndarray | None) -> None:
        p = np.asarray(performer, dtype=float)
        shown = bool(np.isfinite(p).all())
        if self.root.visible != shown:  # a take without the performer (a .glb): hide it
            self.root.visible = shown
        if not shown:
            return
        foot = min(p[11, 1], p[14, 1])
        q = (p - np.array([0.0, foot, 0.0])).astype(np.float32)
        self.lines.points = np.stack([q[_PERF_BONES[:, 1]], q[_PERF_BONES[:, 0]]], axis=1)
        self.joints.points = q
        origin = p[_TORSO] if travel_origin is None else np.asarray(travel_origin, dtype=float)
        self.root.position = (PERFORMER_X - origin[0], 0.0, -origin[2])
        self.grid.position = _grid_position(PERFORMER_X, origin)


@dataclass
class ViewFrame:
    """What one viewer frame draws (copies, owned by the viewer)."""

    local_rotations: np.ndarray
    local_translations: np.ndarray
    root_position: np.ndarray
    performer: np.ndarray
    from_graph: np.ndarray
    label: str = NON_CYCLIC
    proba: float | None = None
    vertex: int = -1
    time_s: float = 0.0


class Viewer:
    """The viser server, the scene (one :class:`CreatureView` per model, one :class:`PerformerView`)
    and the overlay; :meth:`draw` draws a :class:`ViewFrame` in one batched update.

    Parameters
    ----------
    models : list of PuppetModel — the first is shown first.
    port : TCP port on 127.0.0.1 (0: a free one).
    """

    def __init__(self, models, *, port: int = 0, title: str = "creature-puppet"):
        import viser

        if port == 0:
            port = _free_port()
        self.models = list(models)
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints a banner whatever `verbose` says
            self.server = viser.ViserServer(host="127.0.0.1", port=int(port), verbose=False)
        self.port = self.server.get_port()
        s = self.server
        s.scene.set_up_direction("+y")
        s.initial_camera.position = (0.0, 1.4, 3.9)
        s.initial_camera.look_at = (0.0, 0.65, 0.0)
        s.initial_camera.up = (0.0, 1.0, 0.0)
        s.gui.configure_theme(control_width="medium", show_logo=False)
        self.performer = PerformerView(s)
        self.creatures = [CreatureView(s, m, f"/creature{k}") for k, m in enumerate(self.models)]
        self.active = 0
        for k, cv in enumerate(self.creatures):
            cv.set_visible(k == 0)
        self.title = title
        self.overlay = s.gui.add_markdown(f"**{title}**")
        self.pause = s.gui.add_checkbox("pause", False, hint="freeze the view (the puppetry goes on)")
        self.follow = s.gui.add_checkbox("follow", True, hint="keep the figures in view; the floor slides")
        self.xray = s.gui.add_checkbox("x-ray", True, hint="translucent mesh: see the bones' driving colours")
        self.reset = s.gui.add_button("reset position")
        self.model_menu = s.gui.add_dropdown("model", tuple(f"{k}: {m.name}" for k, m in enumerate(self.models)))
        self._origin_creature: np.ndarray | None = None
        self._origin_performer: np.ndarray | None = None
        self._last: ViewFrame | None = None
        self.frames_drawn = 0
        self.xray.on_update(lambda _e: self._set_xray(self.xray.value))
        self.reset.on_click(lambda _e: self._reset())
        self._set_xray(True)

    def _set_xray(self, on: bool) -> None:
        for cv in self.creatures:
            cv.set_xray(on)

    def _reset(self) -> None:
        f = self._last
        if f is not None:
            self._origin_creature = np.asarray(f.root_position, dtype=float).copy()
            self._origin_performer = np.asarray(f.performer[_TORSO], dtype=float).copy()

    def show_model(self, index: int) -> None:
        """Show model ``index`` (the scene of the others stays, hidden)."""
        self.active = int(index)
        for k, cv in enumerate(self.creatures):
            cv.set_visible(k == self.active)

    def draw(self, f: ViewFrame) -> None:
        """Draw one frame (batched into one websocket message)."""
        self._last = f
        follow = self.follow.value
        if self._origin_creature is None:
            self._reset()
        cv = self.creatures[self.active]
        with self.server.atomic():
            cv.draw(f.local_rotations, f.local_translations, f.root_position, f.from_graph,
                    None if follow else self._origin_creature)
            self.performer.draw(f.performer, None if follow else self._origin_performer)
        self.frames_drawn += 1

    def overlay_text(self, f: ViewFrame, extra: str = "") -> str:
        cv = self.creatures[self.active]
        g, m = cv.driving_text(f.from_graph)
        p = "" if f.proba is None else f" ({f.proba:.0%})"
        return (f"**{cv.model.name}** · **{f.label}**{p} · vertex {f.vertex}  \n"
                f"<span style='color:#eb7814'>■ cycle</span>: {g}  \n"
                f"<span style='color:#1e6edc'>■ mapping</span>: {m}  \n" + extra)

    def set_overlay(self, text: str) -> None:
        self.overlay.content = text

    def close(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _proba_of(state) -> float | None:
    if state.proba is None or not state.classes or state.label not in state.classes:
        return None
    return float(state.proba[state.classes.index(state.label)])


class _Slot:
    """The one-frame mailbox between the tick thread and the viewer process: float64 fields in
    shared memory, guarded by a sequence counter (odd while being written: the reader retries)."""

    STATS = ("in_hz", "out_hz", "latency", "compute", "queue", "filter_on", "pushed")

    def __init__(self, n_joints: int, n_dofs: int, name: str | None = None):
        from multiprocessing import shared_memory

        self.n_joints, self.n_dofs = int(n_joints), int(n_dofs)
        sizes = {"seq": 1, "lr": 4 * n_joints, "lt": 3 * n_joints, "root": 3, "performer": 45, "w": n_dofs,
                 "meta": 6, "stats": len(self.STATS)}
        self.offsets, off = {}, 0
        for k, n in sizes.items():
            self.offsets[k] = (off, off + n)
            off += n
        self.owner = name is None
        self.shm = shared_memory.SharedMemory(name=name, create=self.owner, size=8 * off)
        self.buf = np.ndarray((off,), dtype=np.float64, buffer=self.shm.buf)
        if self.owner:
            self.buf[:] = 0.0
        self.view = {k: self.buf[i:j] for k, (i, j) in self.offsets.items()}

    @property
    def name(self) -> str:
        return self.shm.name

    def write(self, lr, lt, root, performer, w, meta) -> None:
        v = self.view
        v["seq"][0] += 1  # odd: being written
        nj, nd = lr.shape[0], w.shape[0]
        v["lr"][: 4 * nj] = lr.reshape(-1)
        v["lt"][: 3 * nj] = lt.reshape(-1)
        v["root"][:] = root
        v["performer"][:] = performer.reshape(-1)
        v["w"][:nd] = w
        v["meta"][:] = meta
        v["seq"][0] += 1

    def read(self):
        """(seq, copies of the fields) of a consistent frame, or None while one is being written."""
        v = self.view
        s1 = v["seq"][0]
        if int(s1) % 2:
            return None
        out = {k: v[k].copy() for k in ("lr", "lt", "root", "performer", "w", "meta")}
        if v["seq"][0] != s1:
            return None
        return s1, out

    def close(self) -> None:
        self.view = {}
        self.buf = None
        self.shm.close()
        if self.owner:
            self.shm.unlink()


class ViewerSink:
    """A live-loop sink that shows the session in the browser (see the module docs).

    The viewer (viser server, skinning, websocket pushes) runs in a *process* of its own, so
    its Python work never holds the tick thread's interpreter lock. :meth:`send` (the tick
    thread) copies the tick into a one-slot shared-memory mailbox (a few microseconds) and
    returns; the viewer process draws the newest tick at most ``max_hz`` times a second (a
    slow browser never backs up the loop: ticks in between are skipped). The page's controls
    come back through a queue that :meth:`send` polls and hands to
    :meth:`LiveLoop.request <creature_puppet.runtime.live.LiveLoop.request>`.

    Parameters
    ----------
    models : list of PuppetModel — the first is the one the loop starts with (sent to the
        viewer process once, pickled).
    port : TCP port on 127.0.0.1 (0: a free one; :attr:`port` tells).
    max_hz : the viewer's frame-rate cap.
    overlay_hz : overlay refreshes per second.
    start_timeout_s : how long to wait for the viewer process to serve.

    Attributes
    ----------
    counters : dict — ``ticks`` (sent to the sink), ``pushed`` (frames the viewer drew).
    """

    def __init__(self, models, *, port: int = 0, max_hz: float = 60.0, overlay_hz: float = 4.0,
                 start_timeout_s: float = 120.0):
        import multiprocessing as mp

        self.models = list(models)
        self.max_hz = float(max_hz)
        nj = max(m.character.skeleton.n_joints for m in self.models)
        nd = max(m.table.n_dofs for m in self.models)
        self._slot = _Slot(nj, nd)
        self._labels = [{n: i for i, n in enumerate((NON_CYCLIC, *m.cyclic))} for m in self.models]
        ctx = mp.get_context("spawn")  # no fork of a process with threads (the loop's sources)
        self._ctrl = ctx.Queue()
        self._ready = ctx.Queue()
        self._stop = ctx.Event()
        self._proc = ctx.Process(target=_viewer_process, name="creature-puppet-viewer", daemon=True,
                                 args=(self.models, int(port), self._slot.name, nj, nd, self._ctrl, self._ready,
                                       self._stop, self.max_hz, float(overlay_hz)))
        self._proc.start()
        try:
            kind, value = self._ready.get(timeout=start_timeout_s)
        except Exception:
            self._shutdown()
            raise RuntimeError("the viewer process did not start") from None
        if kind != "ready":
            self._shutdown()
            raise RuntimeError(f"the viewer process failed: {value}")
        self.port = int(value)
        self.loop = None
        self.puppeteers = None
        self.active = 0
        self._n = 0
        self._pushed = 0
        self._rates = {"t": time.perf_counter(), "frames_in": 0, "ticks": 0, "in_hz": 0.0, "out_hz": 0.0}
        self._meta = np.zeros(6)

    @property
    def counters(self) -> dict[str, int]:
        if self._slot is not None and self._slot.view:
            self._pushed = int(self._slot.view["stats"][_Slot.STATS.index("pushed")])
        return {"ticks": self._n, "pushed": self._pushed}

    def attach(self, loop, puppeteers=None) -> None:
        """Connect the page's controls to a :class:`~creature_puppet.runtime.live.LiveLoop`
        (the filter, the rates, the latency) and, for the model menu, one Puppeteer per model
        (in the order of ``models``)."""
        self.loop = loop
        self.puppeteers = puppeteers

    def describe(self) -> str:
        return f"viewer on http://127.0.0.1:{self.port}"

    def control(self, kind: str, value) -> None:
        """What the page's controls send (thread-safe): ``("filter", bool)`` switches the One Euro
        filter, ``("model", index)`` drives another model; applied on the tick thread."""
        self._ctrl.put((kind, value))

    def _control(self, kind: str, value) -> None:
        loop, pups = self.loop, self.puppeteers
        if loop is None:
            return
        if kind == "filter":
            loop.set_filter_enabled(bool(value))
        elif kind == "model" and pups and 0 <= int(value) < len(pups) and pups[int(value)] is not loop.puppeteer:
            loop.set_puppeteer(pups[int(value)])
            self.active = int(value)

    def _stats(self) -> None:
        loop = self.loop
        st = self._slot.view["stats"]
        if loop is None:
            return
        now = time.perf_counter()
        r = self._rates
        dt = now - r["t"]
        if dt >= 0.5:
            fi, tk = loop.counters["frames_in"], loop.counters["ticks"]
            r["in_hz"], r["out_hz"] = (fi - r["frames_in"]) / dt, (tk - r["ticks"]) / dt
            r.update(t=now, frames_in=fi, ticks=tk)
        ring = loop.ring
        if ring.count:
            last = ring.data[:, (ring.count - 1) % ring.size]
            st[2], st[3], st[4] = last[0], last[2], last[1]
        st[0], st[1], st[5] = r["in_hz"], r["out_hz"], float(loop.filter.params.enabled)

    def send(self, tick) -> None:
        """Put the tick in the mailbox (a copy into shared memory); never blocks on the browser."""
        if self.loop is not None and not self._ctrl.empty():  # the page's controls, run on the tick thread
            while True:
                try:
                    kind, value = self._ctrl.get_nowait()
                except queue.Empty:
                    break
                self.loop.request(lambda k=kind, v=value: self._control(k, v))
        st = tick.state
        m = self._meta
        m[0] = self.active
        m[1] = self._labels[self.active].get(st.label, 0)
        m[2] = _proba_of(st) if _proba_of(st) is not None else np.nan
        m[3] = st.vertex
        m[4] = tick.source_time_s
        m[5] = tick.index
        if self._n % 8 == 0:
            self._stats()
        self._slot.write(tick.local_rotations, tick.local_translations, st.root_position, tick.performer,
                         st.from_graph, m)
        self._n += 1

    def _shutdown(self) -> None:
        self._stop.set()
        self._proc.join(timeout=10.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=2.0)

    def close(self) -> None:
        """Stop the viewer process and free the mailbox."""
        if self._slot is None:
            return
        self.counters  # noqa: B018 - read the pushed count while the mailbox exists
        self._shutdown()
        self._slot.close()
        self._slot = None


def _viewer_process(models, port, slot_name, nj, nd, ctrl, ready, stop, max_hz, overlay_hz) -> None:
    """The viewer process of :class:`ViewerSink`: serve, then draw the mailbox's newest frame."""
    try:
        slot = _Slot(nj, nd, name=slot_name)
        viewer = Viewer(models, port=port, title="creature-puppet live")
        g = viewer.server.gui
        stats = slot.view["stats"]
        filter_box = g.add_checkbox("One Euro filter", True, hint="the jitter filter on the incoming joints")

        def on_filter(_e):
            if bool(filter_box.value) != bool(stats[5]):  # a click, not the display following the loop
                ctrl.put(("filter", bool(filter_box.value)))

        filter_box.on_update(on_filter)
        viewer.model_menu.on_update(lambda _e: ctrl.put(("model", int(viewer.model_menu.value.split(":", 1)[0]))))
    except BaseException as e:  # noqa: BLE001 - tell the parent, whatever it was
        ready.put(("error", repr(e)))
        return
    ready.put(("ready", viewer.port))
    labels = [(NON_CYCLIC, *m.cyclic) for m in models]
    i_pushed = _Slot.STATS.index("pushed")
    period = 1.0 / max_hz
    last_seq, next_overlay, pushed = -1.0, 0.0, 0
    try:
        while not stop.is_set():
            t0 = time.perf_counter()
            got = slot.read()
            if got is not None and got[0] != last_seq and got[0] > 0 and not viewer.pause.value:
                last_seq, f = got
                meta = f["meta"]
                k = int(meta[0])
                if k != viewer.active:
                    viewer.show_model(k)
                m = models[k]
                j, d = m.character.skeleton.n_joints, m.table.n_dofs
                frame = ViewFrame(f["lr"][: 4 * j].reshape(j, 4), f["lt"][: 3 * j].reshape(j, 3), f["root"],
                                  f["performer"].reshape(15, 3), f["w"][:d], labels[k][int(meta[1])],
                                  None if not np.isfinite(meta[2]) else float(meta[2]), int(meta[3]), float(meta[4]))
                try:
                    viewer.draw(frame)
                    pushed += 1
                    stats[i_pushed] = pushed
                    if t0 >= next_overlay:
                        if filter_box.value != bool(stats[5]):
                            filter_box.value = bool(stats[5])
                        viewer.set_overlay(viewer.overlay_text(frame, _stats_text(stats, pushed)))
                        next_overlay = t0 + 1.0 / overlay_hz
                except Exception:  # a client that went away mid-message: keep serving the others
                    pass
            spent = time.perf_counter() - t0
            stop.wait(max(period - spent, 0.002))
    finally:
        viewer.close()
        slot.close()


def _stats_text(stats: np.ndarray, pushed: int) -> str:
    def ms(v):
        return "–" if not np.isfinite(v) or v <= 0 else f"{v * 1e3:.2f}"

    return (f"in {stats[0]:.0f} Hz · out {stats[1]:.0f} Hz · view {pushed} frames  \n"
            f"latency {ms(stats[2])} ms (compute {ms(stats[3])}, queue {ms(stats[4])}) · "
            f"filter {'on' if stats[5] else 'off'}")


def replay_frames(model, perf) -> list[ViewFrame]:
    """A :class:`~creature_puppet.runtime.Performance` as viewer frames."""
    from ..core.motion import local_from_dofs
    from ..runtime.puppeteer import apply_root_motion

    sk = model.character.skeleton
    lr, lt = local_from_dofs(sk, model.table, perf.dofs)
    lr, lt = apply_root_motion(sk.parents, lr, lt, perf.root_position, perf.root_yaw)
    return [ViewFrame(lr[k], lt[k], perf.root_position[k], perf.performer[k], perf.from_graph[k], perf.labels[k],
                      None, int(perf.vertices[k]), k / perf.fps) for k in range(perf.n_ticks)]


def glb_frames(model, path) -> list[ViewFrame]:
    """The ``puppet`` animation of a .glb (written by ``run`` or ``live --record``) as viewer
    frames of ``model``'s creature (joints matched by name; no performer, no driving colours)."""
    from ..core.errors import InputError
    from ..io.gltf import read_gltf

    fps = float(model.parameters.fps)
    c = read_gltf(path, fps=fps)
    try:
        anim = c.animation("puppet")
    except ValueError as e:
        raise InputError(str(e), path) from None
    sk = model.character.skeleton
    index = {n: i for i, n in enumerate(c.skeleton.names)}
    missing = [n for n in sk.names if n not in index]
    if missing:
        raise InputError(f"the animation does not fit {model.name}: no joint {missing[0]!r}", path)
    order = [index[n] for n in sk.names]
    lr, lt = anim.local_rotations[:, order], anim.local_translations[:, order]
    root = int(np.flatnonzero(sk.parents < 0)[0])
    travel = lt[:, root] - lt[0, root]
    travel[:, 1] = 0.0
    nan15 = np.full((15, 3), np.nan)
    nan_w = np.full(model.table.n_dofs, np.nan)
    return [ViewFrame(lr[k], lt[k], travel[k], nan15, nan_w, "—", None, -1, k / fps) for k in range(lr.shape[0])]


class ReplayViewer:
    """Replay recorded performances (one per model) with a timeline scrubber.

    Parameters
    ----------
    models : list of PuppetModel
    takes : list of list of ViewFrame — the frames of each model's performance (same length
        not required).
    fps : playback rate (the runtime's internal rate).
    port : TCP port on 127.0.0.1 (0: a free one).
    """

    def __init__(self, models, takes, *, fps: float, port: int = 0):
        self.viewer = Viewer(models, port=port, title="creature-puppet view")
        self.port = self.viewer.port
        self.takes = takes
        self.fps = float(fps)
        g = self.viewer.server.gui
        n = max(len(takes[0]), 1)
        self.play = g.add_checkbox("play", True)
        self.speed = g.add_slider("speed", min=0.1, max=2.0, step=0.1, initial_value=1.0)
        self.timeline = g.add_slider("frame", min=0, max=n - 1, step=1, initial_value=0)
        self.frame = 0
        self._scrubbed = threading.Event()
        self.timeline.on_update(lambda _e: self._on_scrub())
        self.viewer.model_menu.on_update(lambda _e: self._on_model())
        self._stop = threading.Event()
        self.counters = {"pushed": 0}

    def _on_scrub(self) -> None:
        if int(self.timeline.value) != self.frame:
            self.frame = int(self.timeline.value)
            self._scrubbed.set()

    def _on_model(self) -> None:
        k = int(self.viewer.model_menu.value.split(":", 1)[0])
        self.viewer.show_model(k)
        n = max(len(self.takes[k]), 1)
        self.timeline.max = n - 1
        self.frame = min(self.frame, n - 1)
        self._scrubbed.set()

    def run(self, duration_s: float | None = None) -> None:
        """Play until :meth:`stop` (or ``duration_s``); loops at the end."""
        t_end = None if duration_s is None else time.perf_counter() + duration_s
        acc = 0.0
        last = time.perf_counter()
        while not self._stop.is_set() and (t_end is None or time.perf_counter() < t_end):
            now = time.perf_counter()
            take = self.takes[self.viewer.active]
            if self.play.value and not self.viewer.pause.value:
                acc += (now - last) * float(self.speed.value) * self.fps
                steps = int(acc)
                acc -= steps
                if steps:
                    self.frame = (self.frame + steps) % len(take)
                    self.timeline.value = self.frame
            last = now
            f = take[min(self.frame, len(take) - 1)]
            self.viewer.draw(f)
            self.counters["pushed"] += 1
            if self.counters["pushed"] % 8 == 1 or self._scrubbed.is_set():
                self.viewer.set_overlay(self.viewer.overlay_text(
                    f, f"frame {self.frame} / {len(take) - 1} · {f.time_s:.2f} s"))
            self._scrubbed.clear()
            self._stop.wait(max(0.0, 1.0 / self.fps - (time.perf_counter() - now)))

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self.viewer.close()
