"""Every export on every rig: each spec of examples/ trained once, then `run` on a held-out walk with
--bvh --report --preview; the BVH re-imports (ours and Blender's) with the report's frames and the
.glb's joint positions, and the .glb passes the Khronos validator and imports in Blender.

The wolf (a 100x armature scale and float-noise scales on every bone: the BVH writer used to stop
with "BVH cannot store non-uniform scales") runs in `make test` (the spider runs from `init` on in
tests/test_draft.py); the other rigs are marked slow (`make test-all`)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from creature_puppet.cli import main
from creature_puppet.core.skeleton import global_matrices
from creature_puppet.io.bvh import read_bvh
from creature_puppet.io.gltf import read_gltf

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
TOOLS = REPO / "tools"
SPECS = sorted(p.stem for p in EXAMPLES.glob("*.toml"))
CHEAP = {"wolf"}  # the spider runs end to end, from init, in tests/test_draft.py
#: a walk in none of the specs (they name dataset-2_walk_normal_001)
HELD_OUT_WALK = "human/bandai/dataset-2_walk_normal_002.bvh"
PARAMS = [pytest.param(s, marks=() if s in CHEAP else pytest.mark.slow) for s in SPECS]


def test_the_examples_are_the_six_shared_characters():
    assert set(SPECS) == {"fox", "wolf", "horse", "velociraptor", "robot", "spider"}


@pytest.fixture(scope="module")
def outputs(tmp_path_factory, data_root):
    """spec name -> the files of its run (trained and run once per module)."""
    cache: dict[str, dict] = {}

    def get(name: str) -> dict:
        if name not in cache:
            d = tmp_path_factory.mktemp(name)
            model = d / f"{name}.puppet"
            assert main(["train", str(EXAMPLES / f"{name}.toml"), "-o", str(model), "--data-root", str(data_root)]) == 0
            files = {k: d / f"out.{k}" for k in ("glb", "bvh", "json", "png")}
            code = main(["run", str(model), str(data_root / HELD_OUT_WALK), "-o", str(files["glb"]),
                         "--bvh", str(files["bvh"]), "--report", str(files["json"]), "--preview", str(files["png"])])
            assert code == 0
            cache[name] = {"model": model, **files}
        return cache[name]

    return get


@pytest.mark.parametrize("name", PARAMS)
def test_run_writes_every_export_and_the_bvh_holds_the_glb_motion(outputs, name, capsys):
    out = outputs(name)
    capsys.readouterr()
    for k in ("glb", "bvh", "json", "png"):
        assert out[k].stat().st_size > 0, k
    report = json.loads(out["json"].read_text())
    bvh = read_bvh(out["bvh"])
    assert bvh.n_frames == report["n_frames"] == len(report["frames"]) > 200
    # the BVH joints are where the .glb's puppet animation puts them (node scales baked into the offsets)
    glb = read_gltf(out["glb"])
    anim = glb.animation("puppet")
    sk = glb.skeleton
    scales = anim.local_scales if anim.local_scales is not None else sk.rest_scales
    want = global_matrices(sk.parents, anim.local_rotations, anim.local_translations, scales)[..., :3, 3]
    s2, a2 = bvh.to_skeleton_animation(scale=0.01, up="y")
    got = a2.global_positions(s2)[:, [s2.names.index(n) for n in sk.names]]
    size = float(np.ptp(want[0], axis=0).max())
    assert anim.n_frames == bvh.n_frames
    assert np.abs(got - want).max() < 1e-4 * size


def _validate(path: Path) -> dict:
    node = shutil.which("node")
    if node is None or not (TOOLS / "node_modules" / "gltf-validator").is_dir():
        pytest.fail("the Khronos glTF validator is not installed: run `make test`, or `npm ci --prefix tools`")
    r = subprocess.run([node, str(TOOLS / "validate_gltf.mjs"), str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode in (0, 1), r.stderr
    return json.loads(r.stdout)


@pytest.mark.external
@pytest.mark.parametrize("name", PARAMS)
def test_khronos_validator_accepts_the_run_glb(outputs, name):
    report = _validate(outputs(name)["glb"])
    assert report["issues"]["numErrors"] == 0, [m for m in report["issues"]["messages"] if m["severity"] == 0][:5]
    assert report["info"]["animationCount"] >= 2  # the puppet animation and the designed cycles


_BLENDER_BVH = r"""
import builtins, json, sys, traceback
_open = builtins.open
builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)  # importer uses "rU"
import bpy
path, out = sys.argv[sys.argv.index("--") + 1:]
report = {"ok": False}
try:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=path, global_scale=1.0, rotate_mode="NATIVE", axis_forward="-Z",
                            axis_up="Y", update_scene_fps=False, update_scene_duration=True)
    arm = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
    lo, hi = arm.animation_data.action.frame_range
    report.update(ok=True, n_bones=len(arm.data.bones), first=int(lo), last=int(hi),
                  scene=[bpy.context.scene.frame_start, bpy.context.scene.frame_end])
except Exception:
    report["traceback"] = traceback.format_exc()
with _open(out, "w") as f:
    json.dump(report, f)
"""


def _blender(args: list[str], out: Path) -> dict:
    blender = shutil.which("blender")
    if blender is None:
        pytest.fail("Blender is not installed: run `make test` (Debian: apt-get install blender python3-numpy)")
    r = subprocess.run([blender, "-b", "--factory-startup", *args], capture_output=True, text=True, timeout=240)
    assert out.is_file(), f"Blender wrote no report (exit {r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    report = json.loads(out.read_text())
    assert report["ok"], report.get("traceback") or report
    return report


@pytest.mark.external
@pytest.mark.parametrize("name", PARAMS)
def test_blender_imports_the_run_glb_and_bvh_with_every_frame(outputs, name, tmp_path):
    out = outputs(name)
    n_frames = json.loads(out["json"].read_text())["n_frames"]
    n_joints = read_gltf(out["glb"]).skeleton.n_joints
    script = tmp_path / "bvh_check.py"
    script.write_text(_BLENDER_BVH)
    bvh = _blender(["--python", str(script), "--", str(out["bvh"]), str(tmp_path / "bvh.json")], tmp_path / "bvh.json")
    assert bvh["n_bones"] == n_joints
    assert bvh["last"] - bvh["first"] + 1 == n_frames
    glb = _blender(["--python", str(TOOLS / "blender_import_check.py"), "--", str(out["glb"]), str(tmp_path / "glb.json")],
                   tmp_path / "glb.json")
    assert sum(a["n_bones"] for a in glb["armatures"]) >= 1
    assert any(a == "puppet" or a.startswith("puppet_") for a in glb["actions"]), glb["actions"]
    assert all(m["armature_modifier"] for m in glb["meshes"] if m["n_vertices"])


def test_bvh_joint_names_are_made_safe_and_stay_unique():
    from creature_puppet.outputs.export import bvh_joint_names

    names, note = bvh_joint_names(("Left Arm", "x{1}", "", "Left_Arm", "ok"))
    assert all(n and not any(c.isspace() or c in "{}" for c in n) for n in names)
    assert len(set(names)) == 5 and names[-1] == "ok"
    assert note.startswith("4 joint names renamed for BVH") and "\n" not in note
    assert bvh_joint_names(("a", "b")) == (("a", "b"), None)


@pytest.mark.parametrize("character", ["quaternius_Wolf", "quaternius_Spider", "RobotExpressive"])
def test_convert_a_scaled_rig_animation_to_bvh(character, data_root, tmp_path, capsys):
    out = tmp_path / "a.bvh"
    code = main(["convert", str(data_root / "characters" / f"{character}.glb"), str(out)])
    assert code == 0, capsys.readouterr().err
    b = read_bvh(out)
    first = next(iter(read_gltf(data_root / "characters" / f"{character}.glb").animations.values()))
    assert b.n_frames == first.n_frames
