"""Fuzz target: glTF/GLB through ``info`` and ``convert``. An input whose first byte is even is
the JSON chunk of a GLB packed with the Fox's BIN chunk (so mutations reach the JSON reader);
odd, the raw bytes of a .glb (see _harness.py)."""

import atheris

with atheris.instrument_imports(include=["creature_puppet"]):
    from _harness import DATA_ROOT, SCRATCH, main

    import creature_puppet.io.gltf  # noqa: F401
    from hostile_inputs import check_contract, glb_parts, make_glb, trim_glb

FOX = trim_glb((DATA_ROOT / "characters/Fox.glb").read_bytes(), 8)
DOC, BIN = glb_parts(FOX)
BAD = SCRATCH / "bad.glb"
OUT = SCRATCH / "out.bvh"


def test_one_input(data: bytes) -> None:
    if not data:
        return
    BAD.write_bytes(make_glb(data[1:], BIN) if data[0] % 2 == 0 else data[1:])
    if check_contract(["info", BAD], [BAD]) == 0:
        check_contract(["convert", BAD, OUT], [BAD, OUT], [OUT])


if __name__ == "__main__":
    import json

    main("gltf", test_one_input, {"json": b"\x00" + json.dumps(DOC).encode(), "glb": b"\x01" + FOX})
