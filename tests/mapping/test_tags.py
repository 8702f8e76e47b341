"""Tag suggestion on the real Fox and on the demo creature: legs to limbs, head to head."""

from pathlib import Path

import pytest

from creature_puppet.assets import load_design_data
from creature_puppet.config import load_spec
from creature_puppet.demo import DEMO_SPEC
from creature_puppet.mapping.tags import format_tags, joint_groups, suggest_tags

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def suggestions_by_joint(spec_name, data_root):
    path = DEMO_SPEC if spec_name == "DEMO" else EXAMPLES / spec_name
    design = load_design_data(load_spec(path), data_root)
    out = {}
    for s in suggest_tags(design):
        for j in s.joints:
            out[j] = s.markers
    return design, out


@pytest.mark.parametrize(
    "spec, joint, expect",
    [
        ("fox.toml", "b_LeftUpperArm_09", {"l_hand", "l_elbow"}),
        ("fox.toml", "b_RightForeArm_07", {"r_hand", "r_elbow"}),
        ("fox.toml", "b_LeftLeg01_015", {"l_foot", "l_knee"}),
        ("fox.toml", "b_RightFoot02_022", {"r_foot", "r_knee"}),
        ("fox.toml", "b_Head_05", {"head", "neck"}),
        ("DEMO", "leg_front_left_upper", {"l_hand", "l_elbow"}),
        ("DEMO", "leg_hind_right_foot", {"r_foot", "r_knee"}),
        ("DEMO", "head", {"head", "neck"}),
    ],
)
def test_suggestion_tags_legs_to_limbs_and_head_to_head(data_root, spec, joint, expect):
    _, tags = suggestions_by_joint(spec, data_root)
    assert set(tags[joint]) == expect


def test_groups_are_chains_and_the_output_is_spec_syntax(data_root):
    import tomllib

    design, _ = suggestions_by_joint("fox.toml", data_root)
    groups = joint_groups(design.character.skeleton)
    assert sum(len(g) for g in groups) == design.character.skeleton.n_joints
    text = format_tags(suggest_tags(design))
    doc = tomllib.loads(text)
    tagged = design.spec.__class__(character="x", tags={k: tuple(v) for k, v in doc["tags"].items()}, cyclic=())
    # every joint of the fox is covered by exactly the suggested table
    assert set(tagged.tags_for(design.character.skeleton.names)) == set(design.character.skeleton.names)
