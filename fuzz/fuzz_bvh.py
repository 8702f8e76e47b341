"""Fuzz target: BVH files through ``creature-puppet info`` and ``convert`` (see _harness.py)."""

import atheris

with atheris.instrument_imports(include=["creature_puppet"]):
    from _harness import DATA_ROOT, REPO, SCRATCH, main

    import creature_puppet.io.bvh  # noqa: F401
    from hostile_inputs import bvh_seed, check_contract

BAD = SCRATCH / "bad.bvh"
OUT = SCRATCH / "out.json"


def test_one_input(data: bytes) -> None:
    BAD.write_bytes(data)
    if check_contract(["info", BAD], [BAD]) == 0:
        check_contract(["convert", BAD, OUT], [BAD, OUT], [OUT])


if __name__ == "__main__":
    main("bvh", test_one_input, {
        "chain.bvh": (REPO / "tests" / "data" / "chain.bvh").read_bytes(),
        "bandai.bvh": bvh_seed(DATA_ROOT / "human/bandai/dataset-1_walk_normal_001.bvh", 12),
        "cmu.bvh": bvh_seed(DATA_ROOT / "human/cmu/cmu_07_06_walk.bvh", 6),
    })
