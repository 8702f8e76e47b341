"""Fuzz target: performer JSON, CSV and Kinect v1 files through ``info`` and ``convert``; the
first byte of an input picks the suffix (see _harness.py)."""

import atheris

with atheris.instrument_imports(include=["creature_puppet"]):
    from _harness import DATA_ROOT, SCRATCH, main

    import creature_puppet.io.performer  # noqa: F401
    from hostile_inputs import bvh_seed, check_contract, kinect_seed


def test_one_input(data: bytes) -> None:
    if not data:
        return
    bad = SCRATCH / ("bad.json" if data[0] % 2 else "bad.csv")
    bad.write_bytes(data[1:])
    out = SCRATCH / "out.csv"
    if check_contract(["info", bad], [bad]) == 0:
        check_contract(["convert", bad, out, "--fps", "60"], [bad, out], [out])


def _seeds() -> dict[str, bytes]:
    from creature_puppet.io.bvh import bvh_to_performer, parse_bvh
    from creature_puppet.io.performer import write_performer

    motion = bvh_to_performer(parse_bvh(bvh_seed(DATA_ROOT / "human/bandai/dataset-1_walk_normal_001.bvh", 8).decode()))
    write_performer(SCRATCH / "s.json", motion)
    write_performer(SCRATCH / "s.csv", motion)
    return {"json": b"\x01" + (SCRATCH / "s.json").read_bytes(), "csv": b"\x00" + (SCRATCH / "s.csv").read_bytes(),
            "kinect": b"\x00" + kinect_seed(DATA_ROOT / "kinect/msrc12_P1_1_1_p06.csv", 8)}


if __name__ == "__main__":
    main("performer", test_one_input, _seeds())
