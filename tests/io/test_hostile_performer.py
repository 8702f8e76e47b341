"""Hostile performer files (the JSON and CSV formats, MSRC-12 Kinect v1 recordings) through the
command line: exit 2 with one line naming the file (and line or JSON pointer), or a result with
finite numbers only; never a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from creature_puppet.io.bvh import bvh_to_performer, parse_bvh
from creature_puppet.io.performer import write_performer
from hostile_inputs import (
    bvh_seed,
    check_contract,
    hostile_settings,
    kinect_seed,
    mutated_bytes,
    mutated_json,
    run_cli,
)

BANDAI_WALK = "human/bandai/dataset-1_walk_normal_001.bvh"
KINECT = "kinect/msrc12_P1_1_1_p06.csv"
SETTINGS = hostile_settings(30)


@pytest.fixture(scope="module")
def seeds(data_root, tmp_path_factory) -> dict[str, bytes]:
    """8 frames of a real Bandai walk as performer JSON and CSV, and 8 tracked Kinect rows."""
    folder = tmp_path_factory.mktemp("seeds")
    motion = bvh_to_performer(parse_bvh(bvh_seed(data_root / BANDAI_WALK, 8).decode(), path="walk.bvh"))
    out = {}
    for suffix in (".json", ".csv"):
        write_performer(folder / f"walk{suffix}", motion)
        out[suffix] = (folder / f"walk{suffix}").read_bytes()
    out["kinect"] = kinect_seed(data_root / KINECT, 8)
    return out


def _check(bad: Path, tmp_path: Path) -> None:
    if check_contract(["info", bad], [bad]) == 0:
        out = tmp_path / "out.csv"
        check_contract(["convert", bad, out, "--fps", "60"], [bad, out], [out])


@SETTINGS
@given(data=st.data())
def test_mutated_performer_json_is_rejected_in_one_line_or_read_finite(data, seeds, tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    if data.draw(st.booleans()):
        bad.write_text(json.dumps(data.draw(mutated_json(json.loads(seeds[".json"])))))
    else:
        bad.write_bytes(data.draw(mutated_bytes(seeds[".json"])))
    _check(bad, tmp_path)


@SETTINGS
@given(data=st.data())
def test_mutated_performer_csv_and_kinect_are_rejected_in_one_line_or_read_finite(data, seeds, tmp_path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_bytes(data.draw(mutated_bytes(seeds[data.draw(st.sampled_from([".csv", "kinect"]))])))
    _check(bad, tmp_path)


@pytest.mark.parametrize(
    "edit, where",
    [
        (lambda rows: rows.__setitem__(2, rows[2].replace(rows[2].split(",")[3], "nan", 1)), ":3:"),
        (lambda rows: rows.__setitem__(3, "inf" + rows[3][rows[3].index(","):]), ":4:"),
        (lambda rows: rows.__setitem__(-1, "10000000" + rows[-1][rows[-1].index(","):]), ":9:"),
        (lambda rows: rows.__setitem__(2, rows[2].encode("latin-1").decode("latin-1") + "\udcff"), ":3:"),
    ],
)
def test_nan_inf_huge_time_and_non_utf8_csv_name_the_line(edit, where, seeds, tmp_path: Path) -> None:
    rows = seeds[".csv"].decode().splitlines()
    edit(rows)
    bad = tmp_path / "bad.csv"
    bad.write_bytes("\n".join(rows).encode("utf-8", "surrogateescape"))
    code, _, err = run_cli(["info", bad])
    assert code == 2 and err.count("\n") == 1 and f"{bad}{where}" in err, err


def test_swapped_kinect_rows_and_tiny_json_fps_are_clean_errors(seeds, tmp_path: Path) -> None:
    rows = seeds["kinect"].decode().splitlines()
    rows[2], rows[3] = rows[3], rows[2]
    bad = tmp_path / "swapped.csv"
    bad.write_text("\n".join(rows))
    code, _, err = run_cli(["info", bad])
    assert code == 2 and f"{bad}:4: time must increase" in err, err
    doc = json.loads(seeds[".json"])
    doc["fps"] = 1e-300
    bad = tmp_path / "slow.json"
    bad.write_text(json.dumps(doc))
    code, _, err = run_cli(["info", bad])
    assert code == 2 and f"{bad}: fps: expected a number in [1, 1000]" in err, err


def test_deep_json_and_degenerate_body_are_clean_errors(seeds, tmp_path: Path) -> None:
    bad = tmp_path / "deep.json"
    bad.write_text("[" * 100_000 + "]" * 100_000)
    code, _, err = run_cli(["info", bad])
    assert code == 2 and "nested deeper" in err
    doc = json.loads(seeds[".json"])
    doc["positions"] = np.zeros((5, 15, 3)).tolist()
    flat = tmp_path / "origin.json"
    flat.write_text(json.dumps(doc))
    code, _, err = run_cli(["info", flat])
    assert code == 2 and "degenerate body" in err and str(flat) in err, err
