"""Shared, trained-once fixtures of the classifier tests: the Fox spec's classifier and the real
held-out clips of the shared data."""

from __future__ import annotations

from pathlib import Path

import pytest

from creature_puppet.assets import load_design_data
from creature_puppet.classify import design_classifier
from creature_puppet.config import load_spec
from creature_puppet.evaluation.data import heldout_clips
from creature_puppet.io.performer import read_performer

REPO = Path(__file__).resolve().parents[2]
FOX_SPEC = REPO / "examples" / "fox.toml"


@pytest.fixture(scope="session")
def fox_design(data_root):
    return load_design_data(load_spec(FOX_SPEC), data_root)


@pytest.fixture(scope="session")
def fox_classifier(fox_design):
    """(classifier, report) trained on the Fox spec with the default settings."""
    return design_classifier(fox_design)


@pytest.fixture(scope="session")
def heldout(data_root, fox_design):
    """(labelled, other): the shared data's clips the Fox spec does not name, loaded at 30 Hz:
    lists of (PerformerMotion named by its file, truth)."""
    labelled, other = heldout_clips(data_root, fox_design.spec)

    def load(items):
        out = []
        for f, truth in items:
            m = read_performer(data_root / f, fps=30.0)
            out.append((type(m)(positions=m.positions, fps=m.fps, name=f), truth))
        return out

    return load(labelled), load(other)
