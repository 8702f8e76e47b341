"""Shared fixtures: the real data in ../shared/data (override with CREATURE_PUPPET_DATA)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
DATA_ROOT = Path(os.environ.get("CREATURE_PUPPET_DATA", REPO_ROOT.parent / "shared" / "data"))
FIXTURES = Path(__file__).resolve().parent / "data"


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
