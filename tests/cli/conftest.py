"""Fixtures of the command-line tests."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from creature_puppet.io.spec import load_spec

FOX_SPEC = Path(__file__).resolve().parents[2] / "examples" / "fox.toml"

#: the labelled clips of the few-clips data root, beside the Fox spec's own: CMU subjects 2, 5 and 7
FEW_CLIPS = ["human/cmu/cmu_02_01_walk.bvh", "human/cmu/cmu_02_03_run_jog.bvh", "human/cmu/cmu_02_05_punch_strike.bvh",
             "human/cmu/cmu_05_01_walk.bvh", "human/cmu/cmu_07_06_walk.bvh", "human/cmu/cmu_07_12_brisk_walk.bvh"]


@pytest.fixture(scope="session")
def few_clips_root(data_root, tmp_path_factory):
    """A data root that holds the shared data's files (linked, not copied) but lists in its
    MANIFEST.json only the characters, the Fox spec's clips and :data:`FEW_CLIPS`: the
    cross-validating commands then load and train on 17 labelled clips instead of 212."""
    spec = load_spec(FOX_SPEC)
    named = {r.file for c in spec.cyclic for r in c.performer} | {r.file for r in spec.non_cyclic}
    named |= {r.file for r in spec.performer_range}
    root = tmp_path_factory.mktemp("few_clips")
    for d in data_root.iterdir():
        if d.is_dir():
            (root / d.name).symlink_to(d, target_is_directory=True)
    manifest = json.loads((data_root / "MANIFEST.json").read_text())
    keep = [e for e in manifest if e.get("kind") != "human" or e["file"] in named or e["file"] in FEW_CLIPS]
    assert sum(e["file"] in FEW_CLIPS for e in keep) == len(FEW_CLIPS)
    (root / "MANIFEST.json").write_text(json.dumps(keep))
    return root
