"""Shared fixtures: the real data in ../shared/data (override with CREATURE_PUPPET_DATA), and the
models every test package uses, each trained once per session.

Training is most of the suite's cost (the motion classifier's cross-validation above all): a test
that needs the Fox model of ``examples/fox.toml`` or the demo model takes ``fox_model`` /
``demo_model`` (or the saved file, ``fox_model_path`` / ``demo_model_path``) instead of training
its own. The models are shared, so tests must not change them.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
DATA_ROOT = Path(os.environ.get("CREATURE_PUPPET_DATA", REPO_ROOT.parent / "shared" / "data"))
FIXTURES = Path(__file__).resolve().parent / "data"
FOX_SPEC = REPO_ROOT / "examples" / "fox.toml"


@pytest.fixture(scope="session")
def data_root() -> Path:
    """The shared real data; the suite fails (never skips) when it is missing."""
    if not (DATA_ROOT / "MANIFEST.json").is_file():
        pytest.fail(
            f"real test data not found at {DATA_ROOT}: put ../shared beside the checkout "
            "or set CREATURE_PUPPET_DATA"
        )
    return DATA_ROOT


@pytest.fixture(scope="session")
def manifest(data_root: Path) -> list[dict]:
    import json

    return json.loads((data_root / "MANIFEST.json").read_text())


@pytest.fixture(scope="session")
def fox_design(data_root):
    """The Fox spec (examples/fox.toml) loaded on the shared data: a DesignData."""
    from creature_puppet.assets import load_design_data
    from creature_puppet.io.spec import load_spec

    return load_design_data(load_spec(FOX_SPEC), data_root)


@pytest.fixture(scope="session")
def fox_model(data_root):
    """The PuppetModel trained from examples/fox.toml on the shared data, once per session."""
    from creature_puppet.train import train

    return train(FOX_SPEC, data_root=data_root)


@pytest.fixture(scope="session")
def fox_model_path(fox_model, tmp_path_factory) -> Path:
    """``fox_model`` saved once as a .puppet file (read it; do not write over it)."""
    from creature_puppet.model import save_model

    path = tmp_path_factory.mktemp("fox_model") / "fox.puppet"
    save_model(path, fox_model)
    return path


@pytest.fixture(scope="session")
def demo_model():
    """The PuppetModel trained from the embedded demo spec (no data files), once per session."""
    from creature_puppet.demo import DEMO_SPEC
    from creature_puppet.train import train

    return train(DEMO_SPEC)


@pytest.fixture(scope="session")
def demo_model_path(demo_model, tmp_path_factory) -> Path:
    """``demo_model`` saved once as a .puppet file (read it; do not write over it)."""
    from creature_puppet.model import save_model

    path = tmp_path_factory.mktemp("demo_model") / "demo.puppet"
    save_model(path, demo_model)
    return path
