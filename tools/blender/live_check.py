"""Headless check of the Creature Puppet OSC add-on: import a creature, listen, pose it from the
stream, and report what Blender's pose evaluation gives back, as JSON.

usage: blender -b --factory-startup --python tools/blender/live_check.py -- ADDON.py FILE.glb PORT_FILE OUT.json [TIMEOUT_S]

Writes the listening port (bound to 0 on 127.0.0.1) to PORT_FILE once ready, then polls until no
bundle came for 2 s after the first one (or TIMEOUT_S, default 60). OUT.json holds ``{"ok",
"port", "received", "applied", "ticks": {tick: {bone: [px, py, pz, qw, qx, qy, qz]}}, "heads": {tick:
{bone: [x, y, z]}}, "keyed_frames", "action"}``: each applied tick's bone local transforms, read back
from Blender's evaluated pose matrices in glTF terms, every bone's head in Blender world space
(Z up), and the action recorded with Record on. This script runs inside Blender.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time
import traceback


def main(argv: list[str]) -> int:
    args = argv[argv.index("--") + 1 :] if "--" in argv else []
    if len(args) not in (4, 5):
        print(__doc__, file=sys.stderr)
        return 2
    addon_path, glb, port_file, out = args[:4]
    timeout_s = float(args[4]) if len(args) == 5 else 60.0
    report: dict = {"ok": False}
    try:
        import warnings

        import numpy

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if not hasattr(numpy, "bool"):
                numpy.bool = bool  # Debian's Blender 3.4 glTF importer uses numpy.bool (LIBRARIES.md)
        import bpy

        spec = importlib.util.spec_from_file_location("creature_puppet_osc", addon_path)
        addon = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(addon)
        addon.register()
        bpy.ops.wm.read_factory_settings(use_empty=True)
        arm = addon.import_character(glb)
        rx = addon.start(arm, 0, record=True)
        report["port"] = rx.port
        with open(port_file + ".tmp", "w") as f:
            f.write(str(rx.port))
        os.replace(port_file + ".tmp", port_file)
        ticks, heads = {}, {}
        t_end = time.monotonic() + timeout_s
        last_data = None
        while time.monotonic() < t_end:
            tick = rx.poll()
            now = time.monotonic()
            if tick is None:
                if last_data is not None and now - last_data > 2.0:
                    break
                time.sleep(0.002)
                continue
            last_data = now
            bpy.context.view_layer.update()
            ticks[str(tick["tick"])] = rx.binding.read_local()
            m = arm.matrix_world
            heads[str(tick["tick"])] = {pb.name: list(m @ pb.head) for pb in arm.pose.bones}
        report.update(received=rx.received, applied=rx.applied, malformed=rx.malformed, ticks=ticks, heads=heads)
        action = arm.animation_data.action if arm.animation_data else None
        report["action"] = action.name if action else None
        if action:
            frames = set()
            for fc in action.fcurves:
                frames.update(round(k.co[0], 3) for k in fc.keyframe_points)
            report["keyed_frames"] = len(frames)
            report["fcurves"] = len(action.fcurves)
        report["ok"] = True
        addon.stop()
    except Exception as err:
        report["error"] = f"{type(err).__name__}: {err}"
        report["traceback"] = traceback.format_exc()
    with open(out, "w") as f:
        json.dump(report, f)
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    code = main(sys.argv)
    sys.stdout.flush()
    os._exit(code)
