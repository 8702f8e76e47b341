"""Shared fixtures of the classifier tests: the Fox spec's classifier (the one in the session's
``fox_model``, tests/conftest.py) and the real held-out clips of the shared data."""

from __future__ import annotations

import pytest

from creature_puppet.evaluation.data import heldout_clips
from creature_puppet.io.performer import read_performer


@pytest.fixture(scope="session")
def fox_classifier(fox_model):
    """(classifier, report) trained on the Fox spec with the default settings: the classifier
    of the session's Fox model (``train`` fits it with ``design_classifier``) and its report."""
    return fox_model.classifier, fox_model.design["classifier"]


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
