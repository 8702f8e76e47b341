"""The command starts without the heavy packages: ``--help`` and ``info`` on a BVH import only
what they use (the import set, read from ``python -X importtime``; no timing is asserted)."""

import subprocess
import sys

#: Packages no command imports before it needs them (each costs 0.1 s to 1 s of start-up).
HEAVY = ("sklearn", "scipy.optimize", "matplotlib", "pygltflib", "quadprog")


def imported_modules(*argv: str) -> set[str]:
    """Every module ``python -X importtime -m creature_puppet.cli ARGV`` imports."""
    r = subprocess.run([sys.executable, "-X", "importtime", "-m", "creature_puppet.cli", *argv],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    names = {line.rsplit("|", 1)[1].strip() for line in r.stderr.splitlines()
             if line.startswith("import time:") and line.count("|") == 2}
    names.discard("package")  # the header line's last column
    assert "creature_puppet.cli" in names  # the parse found the imports
    return names


def heavy_among(names: set[str], packages) -> list[str]:
    return sorted(n for n in names if any(n == p or n.startswith(p + ".") for p in packages))


def test_help_imports_no_numerics_or_plotting():
    names = imported_modules("--help")
    assert heavy_among(names, HEAVY + ("numpy", "scipy")) == []
    assert "creature_puppet.bench" in names  # the parser reads bench's defaults: imported, and light
    # the standard library modules only some commands use are imported by those commands
    assert sorted(names & {"json", "signal", "threading", "tempfile", "resource"}) == []


def test_info_on_a_bvh_imports_only_the_bvh_reader(data_root):
    names = imported_modules("info", str(data_root / "human" / "cmu" / "cmu_07_06_walk.bvh"))
    assert "creature_puppet.io.bvh" in names and "numpy" in names
    assert heavy_among(names, HEAVY + ("numpy.ma",)) == []  # np.median, np.unique would import it
    assert sorted(names & {"json", "tomllib", "tempfile"}) == []  # --json, user joint maps, writers
    assert heavy_among(names, ("creature_puppet.model", "creature_puppet.mapping", "creature_puppet.classify",
                               "creature_puppet.runtime.puppeteer", "creature_puppet.runtime.stages",
                               "creature_puppet.io.gltf", "scipy")) == []


def test_live_help_lists_the_library_faults():
    from creature_puppet.cli.live import _FAULTS
    from creature_puppet.io.sources import FAULTS

    assert _FAULTS == FAULTS
