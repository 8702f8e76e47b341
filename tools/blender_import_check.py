"""Import a glTF file into Blender and report what arrived, as JSON.

usage: blender -b --factory-startup --python tools/blender_import_check.py -- FILE OUT.json

OUT.json holds ``{"blender": version, "file": FILE, "armatures": [{"name", "n_bones",
"bones"}], "meshes": [{"name", "n_vertices", "n_polygons", "parent", "armature_modifier"}],
"actions": [names], "ok": true}``, or ``{"ok": false, "error": "..."}`` when the import
failed. Blender's own exit code is not reliable for script errors, so read OUT.json.

This script runs inside Blender's Python, not the project's venv.
"""

from __future__ import annotations

import json
import sys
import traceback


def main(argv: list[str]) -> int:
    args = argv[argv.index("--") + 1 :] if "--" in argv else []
    if len(args) != 2:
        print("usage: blender -b --factory-startup --python blender_import_check.py -- FILE OUT.json", file=sys.stderr)
        return 2
    file, out = args
    report: dict = {"file": file, "ok": False}
    try:
        import warnings

        import numpy

        # Debian's Blender 3.4 glTF importer uses numpy.bool, gone from numpy 1.24-1.26
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            missing = not hasattr(numpy, "bool")
        if missing:
            numpy.bool = bool  # type: ignore[attr-defined]
        import bpy

        report["blender"] = bpy.app.version_string
        bpy.ops.wm.read_factory_settings(use_empty=True)
        result = bpy.ops.import_scene.gltf(filepath=file)
        report["import_result"] = sorted(result)
        armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
        meshes = [o for o in bpy.data.objects if o.type == "MESH"]
        report["armatures"] = [
            {"name": o.name, "n_bones": len(o.data.bones), "bones": [b.name for b in o.data.bones]} for o in armatures
        ]
        report["meshes"] = [
            {
                "name": o.name,
                "n_vertices": len(o.data.vertices),
                "n_polygons": len(o.data.polygons),
                "parent": o.parent.name if o.parent else None,
                "armature_modifier": any(m.type == "ARMATURE" and m.object is not None for m in o.modifiers),
            }
            for o in meshes
        ]
        report["actions"] = sorted(a.name for a in bpy.data.actions)
        report["ok"] = "FINISHED" in result
    except Exception as err:  # report any failure in OUT.json
        report["error"] = f"{type(err).__name__}: {err}"
        report["traceback"] = traceback.format_exc()
    with open(out, "w") as f:
        json.dump(report, f, indent=1)
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    code = main(sys.argv)
    sys.stdout.flush()
    # leave Blender with the script's status (blender -b otherwise exits 0 after an exception)
    import os

    os._exit(code)
