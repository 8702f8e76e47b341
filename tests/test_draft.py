"""`init` (creature_puppet.draft): a first spec drafted from the character file alone, on the six shared
characters; then `train` and `run` on it with no edits, and the creature walks when the performer walks."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from creature_puppet.cli import main
from creature_puppet.config import parse_spec
from creature_puppet.draft import animation_facts, draft_spec
from creature_puppet.evaluation.performances import DEFAULT_CLIPS, parse_clip
from creature_puppet.io.spec import load_spec
from creature_puppet.mapping.tags import suggest_skeleton_tags
from creature_puppet.model import load_model

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CHARACTERS = ["Fox", "RobotExpressive", "quaternius_Horse", "quaternius_Spider", "quaternius_Velociraptor",
              "quaternius_Wolf"]
HAND_WRITTEN = {"Fox": "fox", "RobotExpressive": "robot", "quaternius_Horse": "horse",
                "quaternius_Velociraptor": "velociraptor", "quaternius_Wolf": "wolf"}
#: the cycles a designer would pick (the hand-written specs; the spider's only walk)
EXPECTED_CYCLES = {
    "Fox": {"walk": "Walk", "run": "Run"},
    "RobotExpressive": {"walk": "Walking", "run": "Running"},
    "quaternius_Horse": {"walk": "Walk", "gallop": "Gallop"},
    "quaternius_Spider": {"walk": "Spider_Walk"},
    "quaternius_Velociraptor": {"walk": "Velociraptor_Walk", "run": "Velociraptor_Run"},
    "quaternius_Wolf": {"walk": "Walk", "gallop": "Gallop"},
}
#: what leaves the body's normal range (the hand-written specs leave these out, with the same reason)
LEFT_OUT = {
    "Fox": set(),
    "RobotExpressive": {"Death", "Sitting", "Standing"},
    "quaternius_Horse": {"Death"},
    "quaternius_Spider": {"Spider_Death"},
    "quaternius_Velociraptor": {"Velociraptor_Death"},
    "quaternius_Wolf": {"Death"},
}
#: walks in no spec, one of them also in the evaluation (the `eval` clips are in no spec either)
HELD_OUT_WALKS = ["human/bandai/dataset-2_walk_normal_002.bvh", "human/bandai/dataset-1_walk_happy_001.bvh"]


def evaluation_files() -> set[str]:
    files = set()
    for e in DEFAULT_CLIPS:
        c = parse_clip(e)
        files |= {p.file for p in c.pieces} if c.pieces else {c.file}
    return files


@pytest.fixture(scope="module")
def drafts(data_root):
    return {c: draft_spec(data_root / "characters" / f"{c}.glb", data_root=data_root) for c in CHARACTERS}


@pytest.mark.parametrize("character", CHARACTERS)
def test_draft_is_a_valid_spec_with_the_designers_cycles_and_ranges(drafts, character):
    d = drafts[character]
    spec = parse_spec(tomllib.loads(d.text), f"{character}.toml")
    assert spec.character == f"characters/{character}.glb"
    assert {c.name: c.animation for c in spec.cyclic} == EXPECTED_CYCLES[character]
    names = {f.short for f in d.animations}
    assert set(spec.character_range_animations) == names - LEFT_OUT[character]
    # every animation is listed with its reason; the left-out ones say why
    for f in d.animations:
        line = next(ln for ln in d.text.splitlines() if ln.startswith(f"#   {f.short} "))
        assert "cyclic" in line
        assert ("left out of the ranges" in line) == (f.short in LEFT_OUT[character])


@pytest.mark.parametrize("character", CHARACTERS)
def test_draft_pairs_cycles_with_labelled_clips_outside_the_evaluation(drafts, character, manifest):
    spec = parse_spec(tomllib.loads(drafts[character].text))
    labels = {e["file"]: e.get("labels") for e in manifest}
    for c in spec.cyclic:
        want = "walk" if c.name == "walk" else "run"
        assert c.performer and all(labels[r.file] == [want] for r in c.performer), c
    used = {r.file for c in spec.cyclic for r in c.performer} | {r.file for r in spec.non_cyclic}
    used |= {r.file for r in spec.performer_range}
    assert not used & evaluation_files()
    assert not used & set(HELD_OUT_WALKS)
    assert len(spec.performer_range) >= 4 and len(spec.non_cyclic) >= 4


@pytest.mark.parametrize("character", list(HAND_WRITTEN))
def test_draft_matches_the_hand_written_cycles_and_clips(drafts, character):
    """Leave-one-creature-out: the hand-written spec is never read; the draft picks its cycles and clips."""
    hand = load_spec(EXAMPLES / f"{HAND_WRITTEN[character]}.toml")
    spec = parse_spec(tomllib.loads(drafts[character].text))
    assert {c.animation: [r.file for r in c.performer] for c in spec.cyclic} == {
        c.animation: [r.file for r in c.performer] for c in hand.cyclic}
    if hand.character_range_animations:
        assert set(spec.character_range_animations) >= set(hand.character_range_animations)


def test_draft_tags_are_the_suggestions_and_review_marks_show(drafts, data_root):
    from creature_puppet.assets import load_character

    d = drafts["quaternius_Wolf"]
    spec = parse_spec(tomllib.loads(d.text))
    sk = load_character("characters/quaternius_Wolf.glb", data_root).skeleton
    sug = {j: s.markers for s in suggest_skeleton_tags(sk) for j in s.joints}
    assert spec.tags_for(sk.names) == sug
    assert d.text.count("# REVIEW") == sum(t.review for t in d.tags)


def test_animation_facts_tell_loops_steps_and_falls_apart(data_root):
    from creature_puppet.assets import load_character

    facts = {f.short: f for f in animation_facts(load_character("characters/RobotExpressive.glb", data_root))}
    assert facts["Walking"].left_right_corr < -0.9 and facts["Jump"].left_right_corr > 0.9  # alternate vs together
    assert facts["Walking"].speed < facts["Running"].speed
    assert facts["Death"].max_tilt_deg > 60 and facts["Sitting"].end_height < 0.7
    assert facts["Idle"].leg_swing < 0.05
    assert not facts["WalkJump"].cyclic and "jump" in facts["WalkJump"].why  # steps, but its name says jump


def test_without_a_manifest_the_demo_clips_stand_in_and_it_still_parses(data_root, tmp_path):
    d = draft_spec(data_root / "characters" / "Fox.glb", data_root=tmp_path)
    spec = parse_spec(tomllib.loads(d.text))
    assert spec.character == str((data_root / "characters" / "Fox.glb").resolve())
    assert all(r.file.startswith("demo:") for c in spec.cyclic for r in c.performer)
    assert "REVIEW: no MANIFEST.json" in d.text


def test_examples_spider_is_the_unedited_init_output(data_root):
    written = load_spec(EXAMPLES / "spider.toml")
    again = parse_spec(tomllib.loads(draft_spec(data_root / "characters" / "quaternius_Spider.glb", data_root=data_root,
                                                name="spider").text), EXAMPLES / "spider.toml")
    for field in ("name", "character", "tags", "cyclic", "performer_range", "character_range_animations", "non_cyclic",
                  "parameters"):
        assert getattr(written, field) == getattr(again, field), field


def test_init_refuses_to_overwrite_and_names_the_file(tmp_path, data_root, capsys):
    out = tmp_path / "x.toml"
    out.write_text("keep")
    code = main(["init", str(data_root / "characters" / "Fox.glb"), "-o", str(out), "--data-root", str(data_root)])
    assert code == 2 and out.read_text() == "keep"
    assert "x.toml: exists" in capsys.readouterr().err


def walk_share(model_path: Path, report_path: Path) -> float:
    """Share of ticks on the walk part of the graph: recognised as walk, playing a walk vertex."""
    g = load_model(model_path).graph
    walk = g.motion_names.index("walk")
    frames = json.loads(report_path.read_text())["frames"]
    return float(np.mean([f["class"] == "walk" and int(g.motion[f["vertex"]]) == walk for f in frames]))


@pytest.mark.parametrize("character", [c if c == "quaternius_Spider" else pytest.param(c, marks=pytest.mark.slow)
                                       for c in CHARACTERS])
def test_init_train_run_with_no_edits_walks_when_the_performer_walks(character, data_root, tmp_path, capsys):
    spec, model = tmp_path / "new.toml", tmp_path / "new.puppet"
    glb = data_root / "characters" / f"{character}.glb"
    assert main(["init", str(glb), "-o", str(spec), "--data-root", str(data_root)]) == 0
    assert main(["train", str(spec), "-o", str(model), "--data-root", str(data_root)]) == 0
    for k, clip in enumerate(HELD_OUT_WALKS):
        report = tmp_path / f"run{k}.json"
        code = main(["run", str(model), str(data_root / clip), "-o", str(tmp_path / f"run{k}.glb"),
                     "--bvh", str(tmp_path / f"run{k}.bvh"), "--report", str(report)])
        assert code == 0
        assert walk_share(model, report) >= 0.9, clip
    capsys.readouterr()
