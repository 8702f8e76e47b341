"""glTF reading and writing, on the six shared characters and on tiny generated files with
known answers; the Khronos validator and pygltflib check what we write."""

from __future__ import annotations

import base64
import json
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pygltflib
import pytest

from creature_puppet.core import Character, InputError, quat
from creature_puppet.core.skeleton import global_matrices
from creature_puppet.io.gltf import gltf_summary, read_gltf, write_glb

REPO = Path(__file__).resolve().parents[2]
TOOLS = REPO / "tools"
CHARACTERS = [
    "characters/Fox.glb",
    "characters/RobotExpressive.glb",
    "characters/quaternius_Horse.glb",
    "characters/quaternius_Spider.glb",
    "characters/quaternius_Velociraptor.glb",
    "characters/quaternius_Wolf.glb",
]
# every joint of a skin is listed; the skeleton adds their ancestors (scene root, armature)
EXTRA_ANCESTORS = {"Fox": 1, "RobotExpressive": 3}


def _entry(manifest, file):
    return next(e for e in manifest if e["file"] == file)


@pytest.fixture(scope="module")
def characters(data_root) -> dict[str, Character]:
    return {Path(f).stem: read_gltf(data_root / f) for f in CHARACTERS}


@pytest.fixture(scope="module")
def fox_written(characters, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("gltf") / "fox_written.glb"
    write_glb(path, characters["Fox"])
    return path


# ------------------------------------------------------------------------------------------
# the shared characters
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("file", CHARACTERS)
def test_character_animations_match_manifest(characters, manifest, file):
    entry = _entry(manifest, file)
    c = characters[Path(file).stem]
    expected = {a["name"]: a for a in entry["animations"]}
    assert set(c.animations) == set(expected)
    labels = {name.split("|")[-1] for name in c.animations}
    assert labels == set(entry["labels"])
    for name, anim in c.animations.items():
        assert anim.source_duration_s == pytest.approx(expected[name]["duration_s"], abs=0.01)
        assert anim.fps == 30.0
        assert anim.n_frames == int(np.floor(anim.source_duration_s * 30.0 + 1e-3)) + 1
        assert anim.n_joints == c.skeleton.n_joints
        assert np.allclose(np.linalg.norm(anim.local_rotations, axis=-1), 1.0)
        assert np.all(np.isfinite(anim.local_translations))


@pytest.mark.parametrize("file", CHARACTERS)
def test_summary_matches_manifest(data_root, manifest, file):
    entry = _entry(manifest, file)
    s = gltf_summary(data_root / file)
    assert s["n_joints"] == entry["joints"]
    assert s["n_nodes"] == entry["glb"]["nodes"]
    assert len(s["meshes"]) == entry["glb"]["meshes"]
    assert [k["n_joints"] for k in s["skins"]] == [k["joints"] for k in entry["glb"]["skins"]]
    assert s["images"] == entry["glb"]["images"]
    assert [a["name"] for a in s["animations"]] == [a["name"] for a in entry["animations"]]
    for got, want in zip(s["animations"], entry["animations"], strict=True):
        assert got["duration_s"] == pytest.approx(want["duration_s"], abs=0.01)
        assert got["n_channels"] == want["channels"]
        assert got["n_keys"] == want["keys"]
        assert got["loop_rot_err_deg"] == pytest.approx(want["loop_rot_err_deg"], abs=0.5)


@pytest.mark.parametrize("file", CHARACTERS)
def test_loop_error_of_sampled_animation_matches_manifest(data_root, manifest, file):
    """Sampled at the 24 Hz key rate, the last frame is the last key: closed loops end where
    they start, open loops are off by the manifest's angle."""
    c = read_gltf(data_root / file, fps=24.0)
    checked = 0
    for want in _entry(manifest, file)["animations"]:
        anim = c.animations[want["name"]]
        if abs(want["duration_s"] * 24.0 - round(want["duration_s"] * 24.0)) > 0.01:
            continue  # Fox Run: keys at 20.7 Hz
        err = np.degrees(anim.loop_rotation_error())
        if want["loop_rot_err_deg"] == 0.0:
            assert err < 0.01, want["name"]
        else:
            assert err == pytest.approx(want["loop_rot_err_deg"], abs=1.0), want["name"]
        checked += 1
    assert checked >= 2


def test_skeletons_are_skin_joints_plus_ancestors(characters, data_root, manifest):
    for file in CHARACTERS:
        c = characters[Path(file).stem]
        extra = EXTRA_ANCESTORS.get(c.name, 2)  # Quaternius: RootNode, Armature
        assert c.skeleton.n_joints == _entry(manifest, file)["joints"] + extra
        assert gltf_summary(data_root / file)["n_skeleton_joints"] == c.skeleton.n_joints
        assert np.sum(c.skeleton.parents < 0) == 1
        # the summary's joint tree is the skeleton read_gltf builds: same joints, same parents
        joints = gltf_summary(data_root / file)["joints"]
        sk = c.skeleton
        assert {j["name"]: j["parent"] for j in joints} == {
            sk.names[k]: (sk.names[p] if p >= 0 else None) for k, p in enumerate(sk.parents)}
    fox = characters["Fox"].skeleton
    assert fox.names[:3] == ("root", "_rootJoint", "b_Root_00")
    wolf = characters["quaternius_Wolf"].skeleton
    armature = wolf.index("AnimalArmature")
    assert np.allclose(wolf.rest_scales[armature], 100.0)


def test_meshes_materials_and_texture(characters):
    fox = characters["Fox"]
    assert len(fox.meshes) == 1
    m = fox.meshes[0]
    assert (m.n_vertices, len(m.faces)) == (1728, 576)  # non-indexed triangles
    assert np.array_equal(m.faces.reshape(-1), np.arange(1728))
    assert m.uvs is not None and m.normals is None
    assert m.texture_png is not None and m.texture_png[:8] == b"\x89PNG\r\n\x1a\n"
    assert m.texture_mime == "image/png"
    assert np.allclose(m.weights.sum(axis=1), 1.0)
    horse = characters["quaternius_Horse"]
    assert len(horse.meshes) == 8  # one per primitive, each with its material colour
    assert len({tuple(m.base_color) for m in horse.meshes}) == 8
    assert all(m.normals is not None and m.texture_png is None for m in horse.meshes)


def test_robot_four_skins_and_rigid_parts(characters, data_root):
    robot = characters["RobotExpressive"]
    sk = robot.skeleton
    by_name = {m.name: m for m in robot.meshes}
    assert len(robot.meshes) == 19  # 4 skinned hand meshes + 15 rigid body parts
    hands = [by_name[n] for n in ("HandR_1", "HandR_2", "HandL_1", "HandL_2")]
    for m in hands:
        used = {sk.names[j] for j in np.unique(m.joints[m.weights > 0])}
        side = m.name[4]
        assert len(used) > 3
        assert all(n.endswith(side) for n in used), used  # hand and finger bones of that side
    # a rigid part follows its bone exactly: weight 1 on the nearest skeleton node
    head = by_name["Head_2"]
    assert np.all(head.weights[:, 0] == 1.0)
    assert set(np.unique(head.joints[:, 0])) == {sk.index("Head")}
    assert len(gltf_summary(data_root / CHARACTERS[1])["skins"]) == 4


def _edge_scale(mesh, world):
    """Edge lengths of the skinned mesh over its bind edge lengths: median and the fraction
    of edges within 10 % of it (a torn mesh, from wrong joints or matrices, fails this)."""
    p = mesh.skin(world)
    e = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    bind = np.linalg.norm(mesh.positions[e[:, 0]] - mesh.positions[e[:, 1]], axis=1)
    posed = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    ok = bind > 1e-6 * np.abs(mesh.positions).max()
    ratio = posed[ok] / bind[ok]
    s = np.median(ratio)
    return s, np.mean(np.abs(ratio / s - 1.0) < 0.1)


def test_bind_pose_versus_rest_pose(characters):
    """Fox: the rest pose is the bind pose, skinning it reproduces the mesh. The Quaternius
    animals and the Robot's skinned hands were bound in another pose than their nodes' rest
    TRS (up to 350 units apart), so skinning the rest pose moves them, but keeps the mesh
    whole at the skin's scale (the armature's 100, the raptor's 352)."""
    fox = characters["Fox"]
    sk = fox.skeleton
    rest = global_matrices(sk.parents, sk.rest_rotations, sk.rest_translations, sk.rest_scales)
    m = fox.meshes[0]
    assert np.abs(m.skin(rest) - m.positions).max() < 1e-4 * np.abs(m.positions).max()
    for name in ("RobotExpressive", "quaternius_Horse", "quaternius_Spider", "quaternius_Velociraptor", "quaternius_Wolf"):
        c = characters[name]
        sk = c.skeleton
        rest = global_matrices(sk.parents, sk.rest_rotations, sk.rest_translations, sk.rest_scales)
        anim = next(iter(c.animations.values()))
        k = anim.n_frames // 2
        posed = c.joint_world_matrices(anim.local_rotations[k], anim.local_translations[k], None)
        for m in c.meshes:
            moved = np.abs(m.skin(rest) - m.positions).max()
            s, whole = _edge_scale(m, rest)
            if name == "RobotExpressive" and not m.name.startswith("Hand"):
                assert moved < 1e-6 and s == pytest.approx(1.0)  # rigid parts: rest = bind
            else:
                assert moved > 1.0, (name, m.name)
                assert s > 90.0, (name, m.name)
            assert whole > 0.65, (name, m.name, whole)
            assert _edge_scale(m, posed)[1] > 0.65, (name, m.name)


# ------------------------------------------------------------------------------------------
# writing
# ------------------------------------------------------------------------------------------


def test_fox_walk_round_trip_world_positions(characters, tmp_path):
    fox = characters["Fox"]
    walk = fox.animation("Walk")
    path = tmp_path / "walk.glb"
    write_glb(path, fox, {"Walk": walk})
    back = read_gltf(path, fps=30.0)
    assert back.skeleton.names == fox.skeleton.names
    assert list(back.animations) == ["Walk"]
    again = back.animations["Walk"]
    assert again.n_frames == walk.n_frames == 22
    assert again.source_duration_s == pytest.approx(21 / 30, abs=1e-6)
    a = walk.global_positions(fox.skeleton)
    b = again.global_positions(back.skeleton)
    assert np.abs(a - b).max() < 1e-4
    m0, m1 = fox.meshes[0], back.meshes[0]
    assert np.array_equal(m0.faces, m1.faces)
    assert np.abs(m0.positions - m1.positions).max() < 1e-4
    assert np.abs(m0.weights - m1.weights).max() < 1e-6
    assert np.array_equal(m0.joints[m0.weights > 0], m1.joints[m0.weights > 0])
    assert m1.texture_png == m0.texture_png


def test_written_file_seen_by_pygltflib(characters, fox_written, data_root):
    fox = characters["Fox"]
    g = pygltflib.GLTF2().load(str(fox_written))
    assert len(g.nodes) == fox.skeleton.n_joints + len(fox.meshes)
    assert len(g.skins) == 1 and len(g.skins[0].joints) == fox.skeleton.n_joints
    assert len(g.images) == 1 and g.images[0].mimeType == "image/png"
    src = pygltflib.GLTF2().load(str(data_root / CHARACTERS[0]))
    src_names = [n.name for n in src.nodes]
    for anim, src_anim in zip(g.animations, src.animations, strict=True):
        assert anim.name == src_anim.name
        paths = [c.target.path for c in anim.channels]
        assert paths.count("rotation") == fox.skeleton.n_joints
        assert paths.count("scale") == 0
        # translation channels: exactly the joints the source file moves
        written = {g.nodes[c.target.node].name for c in anim.channels if c.target.path == "translation"}
        moved = {src_names[c.target.node] for c in src_anim.channels if c.target.path == "translation"}
        assert written == moved and written
        times = g.accessors[anim.samplers[0].input]
        assert times.min == [0.0] and times.count == fox.animations[anim.name].n_frames


def test_write_is_atomic(characters, tmp_path):
    fox = characters["Fox"]
    path = tmp_path / "fox.glb"
    write_glb(path, fox)
    before = path.read_bytes()
    wrong = characters["quaternius_Wolf"].animation("Walk")  # another skeleton
    with pytest.raises(ValueError, match="joints"):
        write_glb(path, fox, [wrong])
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fox.glb"]


def _validate(path: Path) -> dict:
    node = shutil.which("node")
    if node is None or not (TOOLS / "node_modules" / "gltf-validator").is_dir():
        pytest.fail(
            "the Khronos glTF validator is not installed: run `make test`, or `npm ci --prefix tools` "
            "(needs node and npm)"
        )
    r = subprocess.run([node, str(TOOLS / "validate_gltf.mjs"), str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode in (0, 1), r.stderr
    return json.loads(r.stdout)


@pytest.mark.external
@pytest.mark.parametrize("name", ["Fox", "RobotExpressive", "quaternius_Wolf"])
def test_khronos_validator_accepts_written_files(characters, fox_written, tmp_path, name):
    if name == "Fox":
        path = fox_written
    else:
        path = tmp_path / f"{name}.glb"
        write_glb(path, characters[name])
    report = _validate(path)
    errors = [m for m in report["issues"]["messages"] if m["severity"] == 0]
    assert report["issues"]["numErrors"] == 0, errors[:5]
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"][:5]
    assert report["info"]["animationCount"] == len(characters[name].animations)


# ------------------------------------------------------------------------------------------
# tiny generated files with known answers
# ------------------------------------------------------------------------------------------


def _tiny(tmp_path: Path, form: str, *, tweak=None) -> Path:
    """Two joints J0 (under a "base" node placed at x = 1 by a matrix) and J1 (one up), one
    skinned triangle, and three animations: "step" (STEP), "cubic" (CUBICSPLINE translation),
    "slerp" (LINEAR rotation, plus a channel on a node outside the skeleton).

    form: "glb", "gltf" (external .bin) or "data" (.gltf with a data: URI). The file is
    valid glTF but for vertex 1's weights (100/255 twice), left unnormalised on purpose.
    """
    parts: list[bytes] = []
    views: list[dict] = []

    def view(data: bytes, **extra) -> int:
        offset = sum(len(p) for p in parts)
        parts.append(data + b"\0" * (-len(data) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data), **extra})
        return len(views) - 1

    f32 = lambda a: np.asarray(a, dtype="<f4").tobytes()  # noqa: E731
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    nrm = np.array([[0, 0, 1]] * 3, dtype=np.float32)
    interleaved = np.concatenate([pos, nrm], axis=1).tobytes()  # byteStride 24
    s45 = np.sin(np.pi / 4)
    c45 = np.cos(np.pi / 4)
    v_vertex = view(interleaved, byteStride=24, target=34962)
    v_joints = view(np.array([[0, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0]], dtype=np.uint8).tobytes(), target=34962)
    v_weights = view(np.array([[255, 0, 0, 0], [100, 100, 0, 0], [255, 0, 0, 0]], dtype=np.uint8).tobytes(), target=34962)
    ibm = np.stack([np.eye(4), np.eye(4)])
    ibm[0, :3, 3] = [-1, 0, 0]
    ibm[1, :3, 3] = [-1, -1, 0]
    v_ibm = view(f32(ibm.transpose(0, 2, 1)))  # column-major
    v_t3 = view(f32([0, 1, 2]))
    v_t2 = view(f32([0, 1]))
    v_step = view(f32([[0, 1, 0], [0, 2, 0], [0, 3, 0]]))
    # in-tangent, value, out-tangent per key: y(s) = 2 s - s^2 over one second
    v_cubic = view(f32([[0, 0, 0], [0, 0, 0], [0, 2, 0], [0, 0, 0], [0, 1, 0], [0, 0, 0]]))
    v_rot = view(f32([[0, 0, 0, 1], [0, s45, 0, c45]]))  # xyzw: 0 -> 90 deg about +Y
    v_sparse_idx = view(np.array([2], dtype=np.uint8).tobytes())
    v_sparse_val = view(f32([[5, 5, 5]]))
    accessors = [
        {"bufferView": v_vertex, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": v_vertex, "byteOffset": 12, "componentType": 5126, "count": 3, "type": "VEC3"},
        {"bufferView": v_joints, "componentType": 5121, "count": 3, "type": "VEC4"},
        {"bufferView": v_weights, "componentType": 5121, "normalized": True, "count": 3, "type": "VEC4"},
        {"bufferView": v_ibm, "componentType": 5126, "count": 2, "type": "MAT4"},
        {"bufferView": v_t3, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0], "max": [2]},
        {"bufferView": v_t2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
        {"bufferView": v_step, "componentType": 5126, "count": 3, "type": "VEC3"},
        {"bufferView": v_cubic, "componentType": 5126, "count": 6, "type": "VEC3"},
        {"bufferView": v_rot, "componentType": 5126, "count": 2, "type": "VEC4"},
        {  # zeros but the last key, (5, 5, 5): a sparse accessor without a bufferView
            "componentType": 5126,
            "count": 3,
            "type": "VEC3",
            "sparse": {
                "count": 1,
                "indices": {"bufferView": v_sparse_idx, "componentType": 5121},
                "values": {"bufferView": v_sparse_val},
            },
        },
    ]
    matrix = np.eye(4)
    matrix[:3, 3] = [1, 0, 0]
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 3, 4]}],
        "nodes": [
            {"name": "base", "matrix": matrix.T.reshape(-1).tolist(), "children": [1]},
            {"name": "J0", "children": [2]},
            {"name": "J1", "translation": [0, 1, 0]},
            {"name": "tri", "mesh": 0, "skin": 0},
            {"name": "prop"},
        ],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": 4}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2, "WEIGHTS_0": 3}}]}],
        "animations": [
            {
                "name": "step",
                "samplers": [
                    {"input": 5, "output": 7, "interpolation": "STEP"},
                    {"input": 5, "output": 10, "interpolation": "STEP"},
                ],
                "channels": [
                    {"sampler": 0, "target": {"node": 2, "path": "translation"}},
                    {"sampler": 1, "target": {"node": 1, "path": "translation"}},
                ],
            },
            {
                "name": "cubic",
                "samplers": [{"input": 6, "output": 8, "interpolation": "CUBICSPLINE"}],
                "channels": [{"sampler": 0, "target": {"node": 2, "path": "translation"}}],
            },
            {
                "name": "slerp",
                "samplers": [{"input": 6, "output": 9}],
                "channels": [
                    {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                    {"sampler": 0, "target": {"node": 4, "path": "rotation"}},  # not in the skeleton: ignored
                ],
            },
        ],
        "accessors": accessors,
        "bufferViews": views,
    }
    blob = b"".join(parts)
    if tweak is not None:
        tweak(doc)
    if form == "glb":
        doc["buffers"] = [{"byteLength": len(blob)}]
        text = json.dumps(doc).encode()
        text += b" " * (-len(text) % 4)
        body = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(blob), b"BIN\0") + blob
        path = tmp_path / "tiny.glb"
        path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
        return path
    if form == "gltf":
        (tmp_path / "tiny data.bin").write_bytes(blob)
        doc["buffers"] = [{"byteLength": len(blob), "uri": "tiny%20data.bin"}]
    else:
        uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        doc["buffers"] = [{"byteLength": len(blob), "uri": uri}]
    path = tmp_path / "tiny.gltf"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("form", ["glb", "gltf", "data"])
def test_tiny_file_decodes_with_known_answers(tmp_path, form):
    c = read_gltf(_tiny(tmp_path, form), fps=2.0)
    sk = c.skeleton
    assert sk.names == ("base", "J0", "J1")  # the skin's joints and their ancestor
    assert list(sk.parents) == [-1, 0, 1]
    assert np.allclose(sk.rest_translations, [[1, 0, 0], [0, 0, 0], [0, 1, 0]])  # base from its matrix
    assert np.allclose(sk.rest_rotations, [[1, 0, 0, 0]] * 3)
    (m,) = c.meshes
    assert np.array_equal(m.faces, [[0, 1, 2]])  # no indices: one triangle per 3 vertices
    assert np.allclose(m.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    assert np.allclose(m.normals, [[0, 0, 1]] * 3)  # the second half of a 24-byte stride
    assert np.allclose(m.weights, [[1, 0, 0, 0], [0.5, 0.5, 0, 0], [1, 0, 0, 0]])  # 100/255 each, normalised
    assert np.array_equal(m.joints[:, :2], [[1, 1], [1, 2], [2, 1]])  # skin joints 0, 1 -> skeleton 1, 2
    assert np.allclose(m.inverse_bind_matrices[2, :3, 3], [-1, -1, 0])  # MAT4 column-major
    assert np.allclose(m.inverse_bind_matrices[0, :3, 3], [-1, 0, 0])  # not in the skin: inverse rest
    rest = global_matrices(sk.parents, sk.rest_rotations, sk.rest_translations, sk.rest_scales)
    assert np.allclose(m.skin(rest), m.positions)
    # STEP at t = 0, 0.5, 1, 1.5, 2: J1 holds each key until the next
    step = c.animations["step"]
    assert step.source_duration_s == 2.0 and step.n_frames == 5
    assert np.allclose(step.local_translations[:, 2, 1], [1, 1, 2, 2, 3])
    # J0's translation comes from the sparse accessor: zeros, then (5, 5, 5) at the last key
    assert np.allclose(step.local_translations[:, 1], [[0, 0, 0]] * 4 + [[5, 5, 5]])
    assert np.allclose(step.local_translations[:, 0], [1, 0, 0])
    assert np.allclose(step.local_rotations, [1, 0, 0, 0])  # no rotation channel: rest


def test_cubicspline_and_slerp_known_answers(tmp_path):
    c = read_gltf(_tiny(tmp_path, "glb"), fps=4.0)
    cubic = c.animations["cubic"]
    s = np.arange(5) / 4.0
    assert cubic.source_duration_s == 1.0 and cubic.n_frames == 5
    assert np.allclose(cubic.local_translations[:, 2], np.stack([0 * s, 2 * s - s**2, 0 * s], axis=1))
    assert np.allclose(cubic.local_translations[:, :2], [[1, 0, 0], [0, 0, 0]])  # rest
    slerp = c.animations["slerp"]
    angle = np.radians(90.0) * s
    expected = quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), angle)
    assert np.allclose(np.abs(np.sum(slerp.local_rotations[:, 1] * expected, axis=1)), 1.0)
    # J1 at 45 degrees: base (1, 0, 0) plus one up (a rotation about Y keeps it)
    assert np.allclose(slerp.global_positions(c.skeleton)[2, 2], [1, 1, 0])


def test_sampled_animation_round_trips_through_the_writer(tmp_path):
    c = read_gltf(_tiny(tmp_path, "glb"), fps=4.0)
    out = tmp_path / "out.glb"
    write_glb(out, c)
    back = read_gltf(out, fps=4.0)
    for name in ("step", "cubic", "slerp"):
        a, b = c.animations[name], back.animations[name]
        assert np.allclose(a.global_positions(c.skeleton), b.global_positions(back.skeleton), atol=1e-6)


# ------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------


def _raises(path: Path, field_start: str) -> InputError:
    with pytest.raises(InputError) as info:
        read_gltf(path)
    err = info.value
    assert str(path) in str(err)
    assert err.field is not None and err.field.startswith(field_start), err.field
    return err


def test_truncated_glb(data_root, tmp_path):
    data = (data_root / CHARACTERS[0]).read_bytes()
    path = tmp_path / "cut.glb"
    path.write_bytes(data[: len(data) // 2])
    assert "truncated" in str(_raises(path, "header.length"))
    # header fixed up to the cut length: the BIN chunk now runs past the end
    cut = bytearray(data[: len(data) // 2])
    cut[8:12] = struct.pack("<I", len(cut))
    path.write_bytes(bytes(cut))
    assert "truncated" in str(_raises(path, "chunks[1]"))
    path.write_bytes(data[:7])
    _raises(path, "header")


def test_wrong_magic(data_root, tmp_path):
    data = bytearray((data_root / CHARACTERS[0]).read_bytes())
    data[:4] = b"glTX"
    path = tmp_path / "magic.glb"
    path.write_bytes(bytes(data))
    assert "magic" in str(_raises(path, "header.magic"))


def test_accessor_past_the_end_of_its_buffer(tmp_path):
    def grow(doc):
        doc["accessors"][7]["count"] = 1000  # the STEP translations

    err = _raises(_tiny(tmp_path, "glb", tweak=grow), "accessors[7]")
    assert "bufferViews[" in str(err)


def test_missing_buffer_and_bad_references(tmp_path):
    path = _tiny(tmp_path, "gltf")
    (tmp_path / "tiny data.bin").unlink()
    _raises(path, "buffers[0].uri")

    def bad_sampler(doc):
        doc["animations"][0]["channels"][0]["sampler"] = 9

    _raises(_tiny(tmp_path, "glb", tweak=bad_sampler), "animations[0].channels[0].sampler")

    def bad_interp(doc):
        doc["animations"][1]["samplers"][0]["interpolation"] = "BEZIER"

    _raises(_tiny(tmp_path, "glb", tweak=bad_interp), "animations[1].samplers[0].interpolation")

    def draco(doc):
        doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]

    _raises(_tiny(tmp_path, "glb", tweak=draco), "extensionsRequired")


def test_bad_json(tmp_path):
    path = tmp_path / "bad.gltf"
    path.write_text('{"asset": {"version": "2.0"},\n "nodes": [}')
    with pytest.raises(InputError) as info:
        read_gltf(path)
    assert str(path) in str(info.value) and info.value.line == 2


def test_sheared_node_matrix_is_rejected(tmp_path):
    def shear(doc):
        m = np.eye(4)
        m[0, 1] = 0.5
        doc["nodes"][0]["matrix"] = m.T.reshape(-1).tolist()

    assert "shear" in str(_raises(_tiny(tmp_path, "glb", tweak=shear), "nodes[0].matrix"))


@pytest.mark.parametrize(("mode", "faces"), [(5, [[0, 1, 2]]), (6, [[1, 2, 0]]), (1, None)])
def test_strips_fans_and_lines(tmp_path, mode, faces):
    def set_mode(doc):
        doc["meshes"][0]["primitives"][0]["mode"] = mode

    c = read_gltf(_tiny(tmp_path, "glb", tweak=set_mode))
    if faces is None:
        assert c.meshes == ()  # a line primitive is no surface: skipped
    else:
        assert np.array_equal(c.meshes[0].faces, faces)


@pytest.mark.external
def test_skeleton_only_character_round_trips(characters, tmp_path):
    """A character without meshes (as from BVH) still gets a skin, so it reads back."""
    wolf = characters["quaternius_Wolf"]
    bare = Character(name="bare", skeleton=wolf.skeleton, animations={"Walk": wolf.animation("Walk")})
    path = tmp_path / "bare.glb"
    write_glb(path, bare)
    back = read_gltf(path)
    assert back.skeleton.names == wolf.skeleton.names and back.meshes == ()
    a = wolf.animation("Walk").global_positions(wolf.skeleton)
    assert np.abs(back.animations["Walk"].global_positions(back.skeleton) - a).max() < 1e-4
    report = _validate(path)
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0, report["issues"]["messages"][:5]
