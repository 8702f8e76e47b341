"""What every fuzz target shares: the seeds (cut from the shared data and the procedural demo at
start-up, never committed), a scratch folder, and the contract of the command line on bad input
(tests/hostile_inputs.py: exit 0 or 2; on 2 one line naming the file; on 0 finite outputs).

Run a target with ``make fuzz`` or directly::

    python fuzz/fuzz_bvh.py -rss_limit_mb=1024 -timeout=10 -max_total_time=300

A contract violation raises, which atheris reports as a crash with the input saved beside; a run
over 10 s (``-timeout``) or over 1 GB resident (``-rss_limit_mb``) is reported the same way.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "tests"))
sys.path.insert(0, str(REPO / "tests" / "io"))
DATA_ROOT = Path(os.environ.get("CREATURE_PUPPET_DATA", REPO.parent / "shared" / "data"))
SCRATCH = Path(tempfile.mkdtemp(prefix="creature-puppet-fuzz-"))


def seed_folder(name: str, seeds: dict[str, bytes]) -> str:
    """Write ``seeds`` into a corpus folder for the target (outside the repository)."""
    folder = SCRATCH / f"corpus-{name}"
    folder.mkdir(exist_ok=True)
    for k, data in seeds.items():
        (folder / k).write_bytes(data)
    return str(folder)


def main(name: str, test_one_input, seeds: dict[str, bytes]) -> None:
    """Start atheris on ``test_one_input`` with the seed corpus (extra argv goes to libFuzzer)."""
    import atheris

    corpus = seed_folder(name, seeds)
    argv = [sys.argv[0], *sys.argv[1:], corpus]
    atheris.Setup(argv, test_one_input)
    atheris.Fuzz()
