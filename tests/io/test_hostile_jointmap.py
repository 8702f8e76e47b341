"""Hostile joint-map files (TOML and JSON) through ``creature-puppet info CLIP --joint-map FILE``:
exit 2 with one line naming the map (or the clip it does not fit), or a read clip; never a
traceback; a map of many keys is read in linear time."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hostile_inputs import (
    FIXTURES,
    bvh_seed,
    check_contract,
    hostile_settings,
    mutated_bytes,
    mutated_json,
    run_cli,
)

CMU_WALK = "human/cmu/cmu_07_06_walk.bvh"
SETTINGS = hostile_settings(20)


@pytest.fixture(scope="module")
def clip(data_root, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("clip") / "walk.bvh"
    path.write_bytes(bvh_seed(data_root / CMU_WALK, 4))
    return path


@SETTINGS
@given(data=st.data())
def test_mutated_joint_map_is_rejected_in_one_line_or_used(data, clip, tmp_path: Path) -> None:
    seed = (FIXTURES / "cmu_ccbase_map.toml").read_bytes()
    if data.draw(st.booleans()):
        bad = tmp_path / "map.toml"
        bad.write_bytes(data.draw(mutated_bytes(seed)))
    else:
        bad = tmp_path / "map.json"
        bad.write_text(json.dumps(data.draw(mutated_json(tomllib.loads(seed.decode())))))
    check_contract(["info", clip, "--joint-map", bad], [bad, clip])


def test_non_utf8_deep_and_huge_joint_maps_are_clean_errors(clip, tmp_path: Path) -> None:
    cases = {
        "map.toml": (FIXTURES / "cmu_ccbase_map.toml").read_bytes().replace(b"head", b"he\xffad", 1),
        "deep.json": b"[" * 50_000 + b"]" * 50_000,
        "many.json": json.dumps({f"k{i}": "x" for i in range(40_000)}).encode(),
    }
    for name, content in cases.items():
        bad = tmp_path / name
        bad.write_bytes(content)
        code, _, err = run_cli(["info", clip, "--joint-map", bad])
        assert code == 2 and err.count("\n") == 1 and str(bad) in err, (name, err)
