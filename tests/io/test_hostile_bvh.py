"""Hostile BVH files and flag values through the command line: exit 2 with one line naming the
file (and line), or a result with finite numbers only; never a traceback."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hostile_inputs import FIXTURES, bvh_seed, check_contract, hostile_settings, mutated_bytes, run_cli

BANDAI_WALK = "human/bandai/dataset-1_walk_normal_001.bvh"
CMU_WALK = "human/cmu/cmu_07_06_walk.bvh"
SETTINGS = hostile_settings(30)


@pytest.fixture(scope="module")
def seeds(data_root) -> list[bytes]:
    """Small real BVH files: the chain fixture, 12 frames of a Bandai walk, 6 of a CMU walk."""
    return [(FIXTURES / "chain.bvh").read_bytes(), bvh_seed(data_root / BANDAI_WALK, 12),
            bvh_seed(data_root / CMU_WALK, 6)]


@SETTINGS
@given(data=st.data())
def test_mutated_bvh_is_rejected_in_one_line_or_read_finite(data, seeds, tmp_path: Path) -> None:
    seed = data.draw(st.sampled_from(seeds))
    bad = tmp_path / "bad.bvh"
    bad.write_bytes(data.draw(mutated_bytes(seed)))
    out = tmp_path / "out.bvh"
    if check_contract(["info", bad], [bad]) == 0:
        check_contract(["convert", bad, out], [bad, out], [out])


def test_huge_frame_time_frames_and_values_are_refused(seeds, tmp_path: Path) -> None:
    text = seeds[1].decode()
    ft_line = next(line for line in text.splitlines() if line.startswith("Frame Time"))
    rows = text.splitlines()
    rows[-1] = " ".join(["1e308"] + rows[-1].split()[1:])
    cases = {
        "Frame Time": text.replace(ft_line, "Frame Time: 1e300"),
        "at most": text.replace("Frames: 12", "Frames: 1000000000"),
        "beyond": "\n".join(rows) + "\n",
    }
    for what, content in cases.items():
        bad = tmp_path / "bad.bvh"
        bad.write_text(content)
        code, _, err = run_cli(["info", bad])
        assert code == 2 and err.count("\n") == 1 and f"{bad}:" in err and what in err, (what, err)


@pytest.mark.parametrize("flag, value", [("--scale", "0"), ("--scale", "nan"), ("--scale", "-1"),
                                         ("--scale", "inf"), ("--up", "w"), ("--up", "")])
def test_bad_flag_values_exit_2_without_traceback(flag, value) -> None:
    code, _, err = run_cli(["info", FIXTURES / "chain.bvh", flag, value])
    assert code == 2 and "Traceback" not in err and f"argument {flag}" in err


@pytest.mark.parametrize("value", ["0", "1e9", "nan", "-30", "x"])
def test_bad_fps_for_convert_exits_2_before_writing(value, tmp_path: Path) -> None:
    out = tmp_path / "o.json"
    code, _, err = run_cli(["convert", FIXTURES / "chain.bvh", out, "--fps", value])
    assert code == 2 and "argument --fps" in err and not out.exists()


def test_all_joints_at_the_origin_is_a_clean_error(seeds, tmp_path: Path) -> None:
    bad = tmp_path / "zero.bvh"
    bad.write_text(re.sub(r"OFFSET [^\n]*", "OFFSET 0 0 0", seeds[2].decode()))
    code, _, err = run_cli(["info", bad])
    assert code == 2 and str(bad) in err and err.count("\n") == 1, err


def test_zero_motion_rows_give_a_sane_result(seeds, tmp_path: Path) -> None:
    """Every channel 0 (the rest pose, in place): read, with a finite standing height."""
    text = seeds[2].decode()
    head, _, body = text.partition("Frame Time:")
    ft, _, rows = body.partition("\n")
    zero = "\n".join(" ".join("0" for _ in r.split()) for r in rows.splitlines() if r.strip())
    good = tmp_path / "still.bvh"
    good.write_text(f"{head}Frame Time:{ft}\n{zero}\n")
    assert check_contract(["convert", good, tmp_path / "still.json"], [good], [tmp_path / "still.json"]) == 0
