"""Creature Puppet OSC receiver: a Blender add-on that drives an imported creature live.

It listens for the ``/creature/*`` OSC stream of ``creature-puppet live MODEL --osc HOST:PORT``
(one bundle per output tick, ``/creature/bone NAME px py pz qx qy qz qw`` per bone, glTF axes)
and poses the armature of the creature's .glb imported in Blender; with *Record* on it keys
every bone on each received tick, so the take is kept as an action.

Install: Edit > Preferences > Add-ons > Install..., pick this file, enable "Creature Puppet OSC".
Use: 3-D view sidebar (N) > Creature tab: *Import character* (the model's .glb, e.g. the file
``creature-puppet live ... --record`` or ``run`` wrote, or the character .glb the spec names),
set the port, *Start*; then run ``creature-puppet live MODEL --source ... --osc 127.0.0.1:PORT``.

How a glTF local transform becomes a pose bone's (this needs the glTF rest pose, which Blender
does not keep: *Import character* reads it from the file and stores it on the armature). With
``K`` the importer's axis change (glTF Y up -> Blender Z up), ``G_rest`` a node's glTF world
rest matrix and ``B_rest`` its bone's armature-space rest matrix (``bone.matrix_local``), the
bone's fixed axis correction is ``D = G_rest^-1 K^-1 B_rest``, and a streamed local transform
``L`` (relative to the parent node) gives ``matrix_basis = D^-1 L_rest^-1 L D`` with ``L_rest``
the node's glTF rest local transform.

This file runs inside Blender's Python (bpy, mathutils); it has no other dependency.
"""

from __future__ import annotations

import json
import socket
import struct

bl_info = {
    "name": "Creature Puppet OSC",
    "author": "creature-puppet developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Creature",
    "description": "Drive an imported creature live from the creature-puppet OSC stream, and record it",
    "category": "Animation",
}

REST_KEY = "creature_puppet_rest"


# ---------------------------------------------------------------- OSC decoding (no bpy)
def _string(data: bytes, pos: int) -> tuple[str, int]:
    end = data.index(b"\x00", pos)
    return data[pos:end].decode("utf-8"), pos + ((end - pos) // 4 + 1) * 4


def decode_message(data: bytes) -> tuple[str, list]:
    address, pos = _string(data, 0)
    tags, pos = _string(data, pos)
    args = []
    for tag in tags[1:]:
        if tag == "f":
            args.append(struct.unpack_from(">f", data, pos)[0])
            pos += 4
        elif tag == "i":
            args.append(struct.unpack_from(">i", data, pos)[0])
            pos += 4
        elif tag == "s":
            s, pos = _string(data, pos)
            args.append(s)
        else:
            raise ValueError(f"unsupported OSC type tag {tag!r}")
    return address, args


def decode_packet(data: bytes) -> list[tuple[str, list]]:
    """A message or a bundle (flattened) -> [(address, args)]."""
    if not data.startswith(b"#bundle"):
        return [decode_message(data)]
    out, pos = [], 16
    while pos + 4 <= len(data):
        (size,) = struct.unpack_from(">i", data, pos)
        pos += 4
        out.extend(decode_packet(data[pos : pos + size]))
        pos += size
    return out


def parse_tick(messages) -> dict:
    """The creature bundle -> {"tick": int, "t": float, "label": str, "bones": {name: (px, py, pz, qx, qy, qz, qw)}}."""
    out = {"tick": -1, "t": 0.0, "label": "", "bones": {}}
    for address, args in messages:
        if address == "/creature/bone" and len(args) == 8:
            out["bones"][args[0]] = tuple(args[1:])
        elif address == "/creature/tick":
            out["tick"], out["t"] = int(args[0]), float(args[1])
        elif address == "/creature/label":
            out["label"] = args[0]
    return out


# ---------------------------------------------------------------- glTF rest pose (no bpy)
def gltf_rest(path: str) -> dict[str, dict]:
    """Per node name of a .glb/.gltf: its parent's name, local rest TRS (t xyz, r xyzw, s xyz)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        (length,) = struct.unpack_from("<I", data, 12)
        doc = json.loads(data[20 : 20 + length].decode("utf-8"))
    else:
        doc = json.loads(data.decode("utf-8"))
    nodes = doc.get("nodes", [])
    parent = {}
    for i, n in enumerate(nodes):
        for c in n.get("children", []):
            parent[c] = i
    out = {}
    for i, n in enumerate(nodes):
        name = n.get("name", f"node_{i}")
        rest = {"parent": nodes[parent[i]].get("name", f"node_{parent[i]}") if i in parent else None}
        if "matrix" in n:
            rest["matrix"] = n["matrix"]
        else:
            rest["t"] = n.get("translation", [0.0, 0.0, 0.0])
            rest["r"] = n.get("rotation", [0.0, 0.0, 0.0, 1.0])
            rest["s"] = n.get("scale", [1.0, 1.0, 1.0])
        out[name] = rest
    return out


# ---------------------------------------------------------------- posing (bpy, mathutils)
def _local_matrix(rest):
    from mathutils import Matrix, Quaternion, Vector

    if "matrix" in rest:
        m = rest["matrix"]  # column-major
        return Matrix([[m[c * 4 + r] for c in range(4)] for r in range(4)])
    t, r, s = rest["t"], rest["r"], rest["s"]
    return (Matrix.Translation(Vector(t)) @ Quaternion((r[3], r[0], r[1], r[2])).to_matrix().to_4x4()
            @ Matrix.Diagonal((s[0], s[1], s[2], 1.0)))


def _axis_change():
    from mathutils import Matrix

    return Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))  # glTF (x, y, z) -> (x, -z, y)


class Binding:
    """The per-bone constants of an armature bound to its glTF rest pose."""

    def __init__(self, armature_object):
        rest = json.loads(armature_object[REST_KEY])
        K = _axis_change()
        K_inv = K.inverted()
        world = {}

        def g(name):
            if name not in world:
                r = rest[name]
                local = _local_matrix(r)
                world[name] = local if r["parent"] is None else g(r["parent"]) @ local
            return world[name]

        self.arm = armature_object
        self.bones = {}
        for bone in armature_object.data.bones:
            if bone.name not in rest:
                continue
            D = g(bone.name).inverted() @ K_inv @ bone.matrix_local
            L_rest = _local_matrix(rest[bone.name])
            self.bones[bone.name] = (D, D.inverted(), L_rest, L_rest.inverted())
        self.K, self.K_inv = K, K_inv

    def apply(self, bones: dict) -> int:
        """Pose every bone of a parsed tick; returns how many bones were set."""
        from mathutils import Matrix, Quaternion, Vector

        pose = self.arm.pose.bones
        n = 0
        for name, v in bones.items():
            c = self.bones.get(name)
            if c is None:
                continue
            D, D_inv, _, L_rest_inv = c
            L = Matrix.Translation(Vector(v[:3])) @ Quaternion((v[6], v[3], v[4], v[5])).to_matrix().to_4x4()
            pb = pose[name]
            pb.rotation_mode = "QUATERNION"
            pb.matrix_basis = D_inv @ L_rest_inv @ L @ D
            n += 1
        return n

    def read_local(self) -> dict:
        """Every bound bone's evaluated local transform back in glTF terms, from Blender's own pose
        matrices: {name: (px, py, pz, qw, qx, qy, qz)} (call after a depsgraph update)."""
        out = {}
        world = {}
        for name, (_, D_inv, _, _) in self.bones.items():
            world[name] = self.K_inv @ self.arm.pose.bones[name].matrix @ D_inv
        for name in self.bones:
            bone = self.arm.data.bones[name]
            parent = bone.parent.name if bone.parent is not None and bone.parent.name in world else None
            local = world[name] if parent is None else world[parent].inverted() @ world[name]
            t = local.to_translation()
            q = local.to_quaternion()
            out[name] = (t.x, t.y, t.z, q.w, q.x, q.y, q.z)
        return out

    def key(self, frame: float) -> None:
        """Insert a location and rotation key on every bound bone at ``frame``."""
        for name in self.bones:
            pb = self.arm.pose.bones[name]
            pb.keyframe_insert("location", frame=frame, group=name)
            pb.keyframe_insert("rotation_quaternion", frame=frame, group=name)


class Receiver:
    """A non-blocking UDP socket; :meth:`poll` applies the newest bundle that arrived."""

    def __init__(self, armature_object, host: str = "127.0.0.1", port: int = 9001):
        self.binding = Binding(armature_object)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind((host, int(port)))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.received = 0
        self.applied = 0
        self.malformed = 0
        self.last = None
        self.record = False
        self.t0 = None
        self.start_frame = 1

    def poll(self):
        """Read every pending datagram, pose the newest tick; returns it (or None)."""
        newest = None
        while True:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            self.received += 1
            try:
                tick = parse_tick(decode_packet(data))
            except (ValueError, struct.error, UnicodeDecodeError):
                self.malformed += 1
                continue
            if newest is None or tick["tick"] >= newest["tick"]:
                newest = tick
        if newest is None:
            return None
        self.binding.apply(newest["bones"])
        self.applied += 1
        self.last = newest
        if self.record:
            import bpy

            scene = bpy.context.scene
            if self.t0 is None:
                self.t0 = newest["t"]
                self.start_frame = scene.frame_current
            fps = scene.render.fps / scene.render.fps_base
            self.binding.key(self.start_frame + (newest["t"] - self.t0) * fps)
        return newest

    def close(self):
        self.sock.close()


# ---------------------------------------------------------------- UI
_STATE: dict = {}


def import_character(filepath: str):
    """Import a .glb with Blender's glTF importer and store its glTF rest pose on the armature."""
    import bpy

    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=filepath)
    new = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if not new:
        raise RuntimeError(f"{filepath}: no armature imported")
    arm = new[0]
    arm[REST_KEY] = json.dumps(gltf_rest(filepath))
    return arm


def _timer():
    rx = _STATE.get("receiver")
    if rx is None:
        return None
    rx.poll()
    return 1.0 / 120.0


def start(armature_object, port: int, record: bool = False):
    """Start listening (and, in the UI, polling from a timer); returns the Receiver."""
    stop()
    if armature_object.animation_data is not None:  # an active action would override the live pose
        armature_object.animation_data.action = None
    rx = Receiver(armature_object, port=port)
    rx.record = record
    _STATE["receiver"] = rx
    try:
        import bpy

        if not bpy.app.background:
            bpy.app.timers.register(_timer, first_interval=0.0)
    except ImportError:
        pass
    return rx


def stop():
    rx = _STATE.pop("receiver", None)
    if rx is not None:
        rx.close()


def _register_ui():
    import bpy

    class CREATURE_OT_import(bpy.types.Operator):
        """Import a creature .glb and remember its glTF rest pose (needed to drive it)"""

        bl_idname = "creature_puppet.import_character"
        bl_label = "Import character"
        filepath: bpy.props.StringProperty(subtype="FILE_PATH")
        filter_glob: bpy.props.StringProperty(default="*.glb;*.gltf", options={"HIDDEN"})

        def invoke(self, context, event):
            context.window_manager.fileselect_add(self)
            return {"RUNNING_MODAL"}

        def execute(self, context):
            arm = import_character(self.filepath)
            context.view_layer.objects.active = arm
            return {"FINISHED"}

    class CREATURE_OT_start(bpy.types.Operator):
        """Listen to the creature-puppet OSC stream and drive the active armature"""

        bl_idname = "creature_puppet.start"
        bl_label = "Start"

        def execute(self, context):
            arm = context.active_object
            if arm is None or arm.type != "ARMATURE" or REST_KEY not in arm:
                self.report({"ERROR"}, "select an armature imported with 'Import character'")
                return {"CANCELLED"}
            s = context.scene
            start(arm, s.creature_puppet_port, s.creature_puppet_record)
            return {"FINISHED"}

    class CREATURE_OT_stop(bpy.types.Operator):
        """Stop listening"""

        bl_idname = "creature_puppet.stop"
        bl_label = "Stop"

        def execute(self, context):
            stop()
            return {"FINISHED"}

    class CREATURE_PT_panel(bpy.types.Panel):
        bl_label = "Creature Puppet"
        bl_space_type = "VIEW_3D"
        bl_region_type = "UI"
        bl_category = "Creature"

        def draw(self, context):
            s = context.scene
            col = self.layout.column()
            col.operator("creature_puppet.import_character")
            col.prop(s, "creature_puppet_port")
            col.prop(s, "creature_puppet_record")
            rx = _STATE.get("receiver")
            if rx is None:
                col.operator("creature_puppet.start")
            else:
                col.operator("creature_puppet.stop")
                last = rx.last or {}
                col.label(text=f"port {rx.port}: {rx.applied} ticks, {last.get('label', '')}")

    bpy.types.Scene.creature_puppet_port = bpy.props.IntProperty(name="Port", default=9001, min=1, max=65535)
    bpy.types.Scene.creature_puppet_record = bpy.props.BoolProperty(
        name="Record", description="key every bone on each received tick", default=False)
    classes = (CREATURE_OT_import, CREATURE_OT_start, CREATURE_OT_stop, CREATURE_PT_panel)
    for c in classes:
        bpy.utils.register_class(c)
    _STATE["classes"] = classes


def register():
    _register_ui()


def unregister():
    import bpy

    stop()
    for c in reversed(_STATE.pop("classes", ())):
        bpy.utils.unregister_class(c)
    del bpy.types.Scene.creature_puppet_port
    del bpy.types.Scene.creature_puppet_record
