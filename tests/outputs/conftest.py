"""The live fixture (an OSC receiver) shared with tests/runtime; the Fox model is tests/conftest.py's."""

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_runtime_conftest", Path(__file__).resolve().parents[1] / "runtime" / "conftest.py")
_live = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_live)

osc_receiver = _live.osc_receiver
