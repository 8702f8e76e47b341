"""Shared fixtures of the classifier tests: the Fox spec's classifier (fitted as ``train`` fits
it: the fitted scikit-learn parts are kept, which a model read from its file does not have) and
the real held-out clips of the shared data."""

from __future__ import annotations

import pytest

from creature_puppet.evaluation.data import heldout_clips
from creature_puppet.io.performer import read_performer


@pytest.fixture(scope="session")
def fox_classifier(fox_design):
    """(classifier, report) fitted on the Fox spec with the default settings, as ``train`` fits
    it (:func:`~creature_puppet.classify.design_classifier`)."""
    from creature_puppet.classify import design_classifier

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
