"""Shared, trained-once fixtures of the evaluation tests: the Fox model of examples/fox.toml and
its loaded design data."""

from __future__ import annotations

from pathlib import Path

import pytest

from creature_puppet.config import load_spec
from creature_puppet.io.assets import load_design_data
from creature_puppet.train import train

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


@pytest.fixture(scope="session")
def fox_model(data_root):
    return train(EXAMPLES / "fox.toml", data_root=data_root)


@pytest.fixture(scope="session")
def fox_design(data_root):
    return load_design_data(load_spec(EXAMPLES / "fox.toml"), data_root)
