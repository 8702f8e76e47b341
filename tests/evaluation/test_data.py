"""The shared data as the experiments see it: one MANIFEST reader, one truth system in its two
settings (the classifier evaluation's and Table 7.1's), subject groups and their folds."""

from pathlib import Path

import pytest

from creature_puppet.evaluation.data import (
    DEFAULT_TRUTH,
    GESTURE_LABELS,
    Truth,
    clip_labels,
    heldout_clips,
    load_manifest,
    spec_clip_files,
)
from creature_puppet.evaluation.folds import subject_folds
from creature_puppet.io.spec import load_spec
from creature_puppet.runtime import NON_CYCLIC

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_manifest_by_file_in_its_order(data_root, manifest, tmp_path):
    by_file = load_manifest(data_root)
    assert list(by_file) == [e["file"] for e in manifest]
    assert clip_labels("human/cmu/cmu_06_02_walk_forward_dribble.bvh", by_file) == ["walk", "dribble"]
    assert clip_labels("demo:wave?seconds=2", by_file) == ["wave"]
    assert load_manifest(tmp_path) == {}
    with pytest.raises(FileNotFoundError, match="MANIFEST"):
        load_manifest(tmp_path, required=True)


def test_table71_truth_is_each_specs_classes(data_root):
    manifest = load_manifest(data_root)
    fox = Truth.for_spec(load_spec(EXAMPLES / "fox.toml"), manifest)
    wolf = Truth.for_spec(load_spec(EXAMPLES / "wolf.toml"), manifest)
    assert fox.cyclic["walk"] == "walk" and fox.cyclic["run"] == "run" and fox.cyclic["dash"] == "run"
    assert wolf.cyclic["run"] == "gallop" and wolf.label_class("dash") == "gallop"
    assert wolf.label_class("wave") == NON_CYCLIC and wolf.label_class("bend_over+scoop_up") == NON_CYCLIC
    assert wolf.label_class("walk_back") is None and wolf.label_class("dribble") == NON_CYCLIC
    assert wolf.label_class("walk+wave") is None and wolf.label_class(None) is None


def test_classifier_truth_has_the_gestures_as_background():
    assert DEFAULT_TRUTH.label_class("dash") == "run" and DEFAULT_TRUTH.label_class("walk") == "walk"
    assert all(DEFAULT_TRUTH.label_class(g) == NON_CYCLIC for g in GESTURE_LABELS)
    # unlike Table 7.1's truth, a label that is not a listed gesture is ambiguous
    assert DEFAULT_TRUTH.label_class("dribble") is None and DEFAULT_TRUTH.label_class("walk_back") is None
    assert DEFAULT_TRUTH.clip_class(["wave", "bow"]) == NON_CYCLIC
    assert DEFAULT_TRUTH.clip_class(["walk", "dribble"]) is None and DEFAULT_TRUTH.clip_class([]) is None
    assert DEFAULT_TRUTH.clip_class(["run", "dash"]) == "run" and DEFAULT_TRUTH.clip_class(["walk", "run"]) is None
    table = {"walk": "walk", "run": "run", "dash": "run", **{g: NON_CYCLIC for g in GESTURE_LABELS}}
    assert Truth.from_mapping(table) == DEFAULT_TRUTH


def test_heldout_clips_of_the_fox_spec(data_root):
    spec = load_spec(EXAMPLES / "fox.toml")
    labelled, other = heldout_clips(data_root, spec)
    assert len(labelled) == 201  # the spec protocol's clips (classify-eval)
    assert not {f for f, _ in labelled + other} & spec_clip_files(spec)
    classes = dict(labelled)
    assert classes["human/cmu/cmu_02_01_walk.bvh"] == "walk" and classes["human/bandai/dataset-1_dash_active_001.bvh"] == "run"
    assert dict(other)["human/cmu/cmu_06_02_walk_forward_dribble.bvh"] == "walk+dribble"
    # a table of labels is the same truth
    table = {"walk": "walk", "run": "run", "dash": "run", **{g: NON_CYCLIC for g in GESTURE_LABELS}}
    assert heldout_clips(data_root, spec, truth=table) == (labelled, other)


def test_subject_folds_one_per_group(data_root):
    manifest = load_manifest(data_root)
    files = [("human/cmu/cmu_02_01_walk.bvh", "walk"), ("human/cmu/cmu_02_03_run_jog.bvh", "run"),
             ("human/bandai/dataset-1_bow_normal_001.bvh", NON_CYCLIC), ("mine.bvh", "walk")]
    assert subject_folds(files, manifest) == {
        "human/cmu/cmu_02_01_walk.bvh": "cmu-subject-2", "human/cmu/cmu_02_03_run_jog.bvh": "cmu-subject-2",
        "human/bandai/dataset-1_bow_normal_001.bvh": "bandai-dataset-1", "mine.bvh": "spec"}
