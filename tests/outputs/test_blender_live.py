"""Headless Blender with the Creature Puppet OSC add-on follows a 5 s live stream of the Fox."""

from __future__ import annotations

import json
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from creature_puppet.cli import main
from creature_puppet.core.skeleton import forward_kinematics
from creature_puppet.io.gltf import write_glb
from creature_puppet.model import load_model

REPO = Path(__file__).resolve().parents[2]
ADDON = REPO / "tools" / "blender" / "creature_puppet_osc.py"
SCRIPT = REPO / "tools" / "blender" / "live_check.py"


@pytest.mark.external
def test_blender_addon_poses_the_fox_as_the_stream_says(fox_model_path, data_root, osc_receiver, tmp_path):
    blender = shutil.which("blender")
    if blender is None:
        pytest.fail("Blender is not installed: run `make test` (Debian: apt-get install blender python3-numpy)")
    model = load_model(fox_model_path)
    glb = tmp_path / "fox.glb"
    write_glb(glb, model.character)
    port_file, out = tmp_path / "port.txt", tmp_path / "report.json"
    proc = subprocess.Popen([blender, "-b", "--factory-startup", "--python", str(SCRIPT), "--", str(ADDON), str(glb),
                             str(port_file), str(out), "90"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        end = time.monotonic() + 90
        while not port_file.is_file() and proc.poll() is None and time.monotonic() < end:
            time.sleep(0.1)
        assert port_file.is_file(), proc.communicate(timeout=10)[0][-3000:]
        port = int(port_file.read_text())
        clip = data_root / "human/bandai/dataset-2_walk_active_002.bvh"
        assert main(["live", str(fox_model_path), "--source", f"file:{clip}", "--duration", "3",
                     "--osc", f"127.0.0.1:{port}", "--osc", f"127.0.0.1:{osc_receiver.port}", "-q"]) == 0
        log = proc.communicate(timeout=60)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert out.is_file(), log[-3000:]
    report = json.loads(out.read_text())
    assert report["ok"], report.get("traceback")
    ticks = {int(k): v for k, v in report["ticks"].items()}
    sent = {}
    for b in osc_receiver.bundles:
        (tick,) = [p for a, p in b if a == "/creature/tick"]
        sent[tick[0]] = {p[0]: np.array(p[1:], dtype=float) for a, p in b if a == "/creature/bone"}
    assert len(sent) >= 84  # 3 s at 30 Hz
    assert len(ticks) >= 0.5 * len(sent)  # Blender keeps the newest bundle when it polls late
    names = set(model.character.skeleton.names)
    worst = 0.0
    for k, bones in ticks.items():
        assert set(bones) == names
        for name, v in bones.items():
            q_sent = sent[k][name][[6, 3, 4, 5]]  # x y z w -> w x y z
            q_back = np.array(v[3:])
            worst = max(worst, 1.0 - abs(float(q_sent @ q_back)) / (np.linalg.norm(q_sent) * np.linalg.norm(q_back)),
                        float(np.min([np.abs(q_sent - q_back).max(), np.abs(q_sent + q_back).max()])))
            np.testing.assert_allclose(v[:3], sent[k][name][:3], atol=1e-4 * max(1.0, np.abs(sent[k][name][:3]).max()))
    print(f"blender: {len(ticks)} of {len(sent)} ticks applied, worst rotation difference {worst:.2e}")
    assert worst <= 1e-4
    # and the creature stands where the stream puts it: every bone's head in Blender's world (Z up) is the
    # glTF forward kinematics of the streamed transforms with Y up turned into Z up, (x, y, z) -> (x, -z, y)
    sk = model.character.skeleton
    for k in list(ticks)[:: max(1, len(ticks) // 20)]:
        v = np.array([sent[k][n] for n in sk.names])
        _, gp = forward_kinematics(sk.parents, v[:, [6, 3, 4, 5]], v[:, :3], sk.rest_scales)
        heads = np.array([report["heads"][str(k)][n] for n in sk.names])
        np.testing.assert_allclose(heads, gp[:, [0, 2, 1]] * [1, -1, 1], atol=1e-4 * np.abs(gp).max())
    # the armature moved with the stream, and Record kept the take as an action
    first, last = min(ticks), max(ticks)
    moved = max(np.abs(np.array(ticks[first][n][3:]) - np.array(ticks[last][n][3:])).max() for n in names)
    assert moved > 0.05
    assert report["action"] and report["keyed_frames"] >= len(ticks) - 1
