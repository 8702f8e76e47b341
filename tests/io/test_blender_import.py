"""A real client reads what we export: Blender imports a GLB written by write_glb."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from creature_puppet.io.gltf import read_gltf, write_glb

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "tools" / "blender_import_check.py"


@pytest.mark.external
def test_blender_imports_written_fox(data_root, tmp_path):
    blender = shutil.which("blender")
    if blender is None:
        pytest.fail("Blender is not installed: run `make test` (Debian: apt-get install blender python3-numpy)")
    fox = read_gltf(data_root / "characters" / "Fox.glb")
    glb = tmp_path / "fox.glb"
    write_glb(glb, fox)
    out = tmp_path / "report.json"
    r = subprocess.run(
        [blender, "-b", "--factory-startup", "--python", str(SCRIPT), "--", str(glb), str(out)],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.is_file(), f"Blender wrote no report (exit {r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    report = json.loads(out.read_text())
    assert report["ok"], report.get("traceback") or report
    (armature,) = report["armatures"]
    assert armature["n_bones"] == fox.skeleton.n_joints == 25
    assert set(armature["bones"]) == set(fox.skeleton.names)
    (mesh,) = report["meshes"]
    assert mesh["n_vertices"] == fox.meshes[0].n_vertices
    assert mesh["n_polygons"] == len(fox.meshes[0].faces)
    assert mesh["armature_modifier"]
    # Blender names an imported action "<animation>_<armature>"
    actions = report["actions"]
    assert len(actions) == 3
    for name in ("Survey", "Walk", "Run"):
        assert any(a == name or a.startswith(name + "_") for a in actions), (name, actions)
