"""Joint maps: built-in maps, detection of unknown humanoids, user map files."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from creature_puppet.core.conventions import PERFORMER_JOINTS
from creature_puppet.core.errors import InputError
from creature_puppet.io.bvh import BvhFile, bvh_to_performer, plan_performer, read_bvh
from creature_puppet.io.jointmap import (
    BUILTIN_JOINT_MAPS,
    JointMap,
    detect_joint_map,
    find_humanoid_joints,
    get_joint_map,
    load_joint_map,
)

FIXTURES = Path(__file__).resolve().parents[1] / "data"
CMU = "human/cmu/cmu_05_01_walk.bvh"
BANDAI = "human/bandai/dataset-2_wave-left-hand_normal_001.bvh"


@pytest.fixture(scope="module")
def cmu(data_root: Path) -> BvhFile:
    return read_bvh(data_root / CMU)


@pytest.fixture(scope="module")
def bandai(data_root: Path) -> BvhFile:
    return read_bvh(data_root / BANDAI)


def _flat(names: list[str]) -> np.ndarray:
    return np.full(len(names), -1)


# --------------------------------------------------------------------------------------------
# built-in maps on synthetic name lists


@pytest.mark.parametrize("key", sorted(BUILTIN_JOINT_MAPS))
def test_each_builtin_map_is_detected_from_its_names(key: str) -> None:
    jm = BUILTIN_JOINT_MAPS[key]
    first = [jm.candidates[k][0] for k in PERFORMER_JOINTS]
    names = ["Root", *first, "Extra_Toe", "Extra_Finger1"]
    got, text = detect_joint_map(names, _flat(names))
    assert got.name == key, text
    assert got.resolve(names) == dict(zip(PERFORMER_JOINTS, first, strict=True))
    assert key in text


def test_cgspeed_alternative_names() -> None:
    """The CMU-release column of the data README: Chest, {Left,Right}{Shoulder,Elbow,Wrist,Hip,Knee,Ankle}."""
    names = ["Hips", "Chest", "Neck", "Head"] + [
        f"{s}{p}" for s in ("Left", "Right") for p in ("Shoulder", "Elbow", "Wrist", "Hip", "Knee", "Ankle")
    ]
    jm, _ = detect_joint_map(names, _flat(names))
    found = jm.resolve(names)
    assert jm.name == "cgspeed"
    assert (
        found["torso"] == "Chest"
        and found["l_shoulder"] == "LeftShoulder"
        and found["r_foot"] == "RightAnkle"
    )


def test_cgspeed_motionbuilder_names_prefer_the_arm_over_the_collar() -> None:
    names = ["Hips", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"] + [
        f"{s}{p}"
        for s in ("Left", "Right")
        for p in ("Shoulder", "Arm", "ForeArm", "Hand", "HipJoint", "UpLeg", "Leg", "Foot", "ToeBase")
    ]
    jm, _ = detect_joint_map(names, _flat(names))
    found = jm.resolve(names)
    assert jm.name == "cgspeed"
    assert (found["l_shoulder"], found["l_elbow"], found["l_hip"], found["l_knee"], found["torso"]) == (
        "LeftArm",
        "LeftForeArm",
        "LeftUpLeg",
        "LeftLeg",
        "Spine",
    )


@pytest.mark.parametrize("prefix", ["mixamorig:", "Character1:"])
def test_mixamo_namespace_is_stripped(prefix: str) -> None:
    base = ["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "HeadTop_End"] + [
        f"{s}{p}"
        for s in ("Left", "Right")
        for p in ("Shoulder", "Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase")
    ]
    names = [prefix + n for n in base]
    jm, text = detect_joint_map(names, _flat(names))
    assert jm.name == "mixamo", text
    found = jm.resolve(names)
    assert found["torso"] == prefix + "Spine1" and found["l_shoulder"] == prefix + "LeftArm"


def test_resolve_names_what_is_missing() -> None:
    names = ["Head", "Neck"]
    with pytest.raises(InputError, match=r"no joint for torso.*l_shoulder") as info:
        BUILTIN_JOINT_MAPS["cgspeed"].resolve(names)
    assert "none of Spine, Spine1, Chest" in info.value.message


# --------------------------------------------------------------------------------------------
# detection of unknown humanoids


def _suffix_style(name: str) -> str:
    # CC_Base_L_Thigh -> thigh.L ; CC_Base_Spine01 -> spine01
    n = name.replace("CC_Base_", "")
    m = re.match(r"([LR])_(.*)", n)
    return f"{m.group(2).lower()}.{m.group(1)}" if m else n.lower()


def _prefix_style(name: str) -> str:
    # CC_Base_L_Thigh -> LeftUpperLeg ; synonyms for every body part
    syn = {
        "Thigh": "UpperLeg",
        "Calf": "Shin",
        "Upperarm": "UpperArm",
        "Forearm": "LowerArm",
        "Hand": "Wrist",
        "Foot": "Ankle",
    }
    n = name.replace("CC_Base_", "")
    m = re.match(r"([LR])_([A-Za-z]+)(.*)", n)
    if not m:
        return "Rig" + n
    part = syn.get(m.group(2), m.group(2))
    return ("Left" if m.group(1) == "L" else "Right") + part + m.group(3)


def _glued_style(name: str) -> str:
    # CC_Base_L_Thigh -> bip_lThigh (a lower-case side letter glued to a capitalised part)
    n = name.replace("CC_Base_", "")
    m = re.match(r"([LR])_(.*)", n)
    return "bip_" + (m.group(1).lower() + m.group(2) if m else n)


@pytest.mark.parametrize("style", [_suffix_style, _prefix_style, _glued_style])
def test_fallback_finds_the_joints_of_a_renamed_cmu_skeleton(cmu: BvhFile, style) -> None:
    renamed = [style(n) for n in cmu.names]
    assert len(set(renamed)) == len(renamed)
    rename = dict(zip(cmu.names, renamed, strict=True))
    pose = cmu.global_positions(slice(0, 1))[0]
    jm, text = detect_joint_map(renamed, cmu.parents, pose)
    assert jm.name == "detected", text
    want = {k: rename[v] for k, v in BUILTIN_JOINT_MAPS["cmu_ccbase"].resolve(cmu.names).items()}
    assert jm.resolve(renamed) == want, text
    assert "WARNING" not in text
    # and the whole reduction gives the same motion
    other = dataclasses.replace(cmu, names=tuple(renamed))
    np.testing.assert_array_equal(bvh_to_performer(other).positions, bvh_to_performer(cmu).positions)


def test_fallback_on_renamed_bandai(bandai: BvhFile) -> None:
    syn = {"UpperLeg": "Thigh", "LowerLeg": "Knee", "UpperArm": "Arm", "LowerArm": "Elbow", "Chest": "Chest"}

    def rename(n: str) -> str:
        m = re.match(r"([A-Za-z]+)_([LR])$", n)
        if not m:
            return "ch:" + n.lower()
        return f"ch:{m.group(2)}_{syn.get(m.group(1), m.group(1))}"

    renamed = [rename(n) for n in bandai.names]
    jm, text = detect_joint_map(renamed, bandai.parents, bandai.global_positions(slice(0, 1))[0])
    assert jm.name == "detected"
    found = jm.resolve(renamed)
    # the deepest shoulder-like joint above the elbow, not the collar Shoulder_L
    assert found["l_shoulder"] == "ch:L_Arm"
    assert found["r_knee"] == "ch:R_Knee" and found["torso"] == "ch:spine" and found["neck"] == "ch:neck"


def test_fallback_tells_sides_by_position_when_names_do_not(cmu: BvhFile) -> None:
    renamed = [n.replace("_L_", "_A_").replace("_R_", "_B_") for n in cmu.names]
    pose = cmu.global_positions(slice(0, 1))[0]
    found, notes = find_humanoid_joints(renamed, cmu.parents, pose)
    want = BUILTIN_JOINT_MAPS["cmu_ccbase"].resolve(cmu.names)
    assert {k: cmu.names[v] for k, v in found.items()} == want
    assert any("told by position" in n for n in notes)


def test_mirrored_names_are_flagged(cmu: BvhFile) -> None:
    swapped = [n.replace("_L_", "_X_").replace("_R_", "_L_").replace("_X_", "_R_") for n in cmu.names]
    jm, text = detect_joint_map(swapped, cmu.parents, cmu.global_positions(slice(0, 1))[0])
    assert jm.name == "cmu_ccbase"
    assert "WARNING" in text and "mirrored" in text
    _, text_ok = detect_joint_map(cmu.names, cmu.parents, cmu.global_positions(slice(0, 1))[0])
    assert "WARNING" not in text_ok


def test_fallback_without_positions_takes_the_middle_spine_joint() -> None:
    names = ["pelvis", "spine_a", "spine_b", "spine_c", "neck", "head"] + [
        f"{p}_{s}" for s in "lr" for p in ("upperarm", "forearm", "hand", "thigh", "calf", "foot")
    ]
    parents = [-1, 0, 1, 2, 3, 4, 3, 6, 7, 0, 9, 10, 3, 12, 13, 0, 15, 16]
    found, _ = find_humanoid_joints(names, np.array(parents))
    assert names[found["torso"]] == "spine_b"
    assert names[found["l_hip"]] == "thigh_l" and names[found["r_hand"]] == "hand_r"


def test_non_humanoid_is_an_input_error() -> None:
    names = [
        "b_Root_00",
        "b_Hip_01",
        "b_Spine01_02",
        "b_Tail01_012",
        "b_LeftLeg01_015",
        "b_Neck_04",
        "b_Head_05",
    ]
    parents = [-1, 0, 1, 1, 1, 2, 5]
    with pytest.raises(InputError, match="could not find the performer joints") as info:
        detect_joint_map(names, np.array(parents))
    assert "l_shoulder" in info.value.message


def test_plan_on_unknown_skeleton_names_the_file(cmu: BvhFile) -> None:
    other = dataclasses.replace(cmu, names=tuple(f"bone{i}" for i in range(cmu.n_joints)))
    with pytest.raises(InputError) as info:
        plan_performer(other)
    assert info.value.path == cmu.path


# --------------------------------------------------------------------------------------------
# user maps


def test_toml_user_map(cmu: BvhFile) -> None:
    path = FIXTURES / "cmu_ccbase_map.toml"
    jm = load_joint_map(path)
    assert jm.name == "cmu_ccbase_map" and jm.source == str(path)
    assert jm.candidates["torso"] == ("CC_Base_Spine01", "CC_Base_Waist")
    np.testing.assert_array_equal(
        bvh_to_performer(cmu, joint_map=path).positions, bvh_to_performer(cmu).positions
    )
    np.testing.assert_array_equal(
        bvh_to_performer(cmu, joint_map=str(path)).positions, bvh_to_performer(cmu).positions
    )
    assert "cmu_ccbase_map" in plan_performer(cmu, joint_map=path).description


def test_json_user_map_and_mapping(cmu: BvhFile, tmp_path: Path) -> None:
    table = {k: v[0] for k, v in BUILTIN_JOINT_MAPS["cmu_ccbase"].candidates.items()}
    table["torso"] = ["No_Such_Joint", "CC_Base_Waist"]
    path = tmp_path / "map.json"
    path.write_text(json.dumps(table, indent=1))
    assert load_joint_map(path).resolve(cmu.names)["torso"] == "CC_Base_Waist"
    a = bvh_to_performer(cmu, joint_map=path)
    b = bvh_to_performer(cmu, joint_map=table)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert get_joint_map("bandai") is BUILTIN_JOINT_MAPS["bandai"]
    assert get_joint_map(BUILTIN_JOINT_MAPS["bandai"]) is BUILTIN_JOINT_MAPS["bandai"]


def _toml(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "user.toml"
    path.write_text(text)
    return path


_GOOD = (FIXTURES / "cmu_ccbase_map.toml").read_text()


def test_user_map_unknown_key_names_file_line_and_key(tmp_path: Path) -> None:
    path = _toml(tmp_path, _GOOD.replace('l_hand = "CC_Base_L_Hand"', 'l_hnd = "CC_Base_L_Hand"'))
    with pytest.raises(InputError, match="unknown performer joint 'l_hnd'") as info:
        load_joint_map(path)
    err = info.value
    assert err.path == str(path) and err.field == "l_hnd"
    assert err.line == _GOOD.splitlines().index('l_hand = "CC_Base_L_Hand"') + 1
    assert str(err).startswith(f"{path}:{err.line}: l_hnd: ")


def test_user_map_missing_keys(tmp_path: Path) -> None:
    text = "\n".join(ln for ln in _GOOD.splitlines() if not ln.startswith(("l_knee", "r_foot")))
    with pytest.raises(InputError, match="missing performer joint.*l_knee, r_foot") as info:
        load_joint_map(_toml(tmp_path, text))
    assert info.value.path is not None


def test_user_map_bad_values_and_syntax(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="expected a joint name") as info:
        load_joint_map(_toml(tmp_path, _GOOD.replace('neck = "CC_Base_NeckTwist01"', "neck = 3")))
    assert info.value.field == "neck" and info.value.line == 4
    with pytest.raises(InputError, match="not valid TOML") as info:
        load_joint_map(
            _toml(tmp_path, _GOOD.replace('neck = "CC_Base_NeckTwist01"', 'neck = "CC_Base_NeckTwist01'))
        )
    assert info.value.line == 4
    bad_json = tmp_path / "m.json"
    bad_json.write_text('{\n "head": "Head",\n}')
    with pytest.raises(InputError, match="not valid JSON") as info:
        load_joint_map(bad_json)
    assert info.value.line == 3
    other = tmp_path / "m.yaml"
    other.write_text("head: Head")
    with pytest.raises(InputError, match=r"\.toml or \.json"):
        load_joint_map(other)
    with pytest.raises(InputError, match="built-in maps are"):
        get_joint_map("no_such_map")


def test_user_map_naming_an_absent_joint(cmu: BvhFile, tmp_path: Path) -> None:
    path = _toml(tmp_path, _GOOD.replace('l_elbow = "CC_Base_L_Forearm"', 'l_elbow = "CC_Base_L_Elbow"'))
    with pytest.raises(InputError, match="no joint for l_elbow") as info:
        bvh_to_performer(cmu, joint_map=path)
    assert info.value.path == str(path)
    assert info.value.line == _GOOD.splitlines().index('l_elbow = "CC_Base_L_Forearm"') + 1
    assert "CC_Base_L_Elbow" in info.value.message


def test_joint_map_validates_its_keys() -> None:
    with pytest.raises(InputError, match="does not say which joint is"):
        JointMap(name="partial", candidates={"head": ("Head",)})
    with pytest.raises(InputError, match="unknown performer joint 'hips'"):
        JointMap(name="extra", candidates={**{k: (k,) for k in PERFORMER_JOINTS}, "hips": ("Hips",)})
