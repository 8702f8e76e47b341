"""Benchmarks (pytest-benchmark): `make bench`. They read ../shared/data like the tests, with the
tests' fixtures."""

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_tests_conftest", Path(__file__).resolve().parents[1] / "tests" / "conftest.py")
_tests = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tests)

data_root = _tests.data_root
manifest = _tests.manifest
