"""Options several commands share: how a BVH performer is read, and the data root."""

from __future__ import annotations

import argparse


def add_performer_options(p: argparse.ArgumentParser) -> None:
    """``--joint-map``, ``--scale``, ``--up``: how a BVH file becomes the 15 performer joints."""
    g = p.add_argument_group("BVH performer options")
    g.add_argument(
        "--joint-map",
        metavar="NAME|FILE",
        help="joint map to the 15 performer joints: a built-in name (cmu_ccbase, bandai, cgspeed, mixamo) "
        "or a TOML/JSON file {openni_joint = 'BvhJoint'}; default: detect",
    )
    g.add_argument("--scale", type=float, metavar="M_PER_UNIT", help="metres per file unit (default: detect)")
    g.add_argument("--up", metavar="AXIS", help="the file's up axis: y, z, -y, ... (default: detect)")


def add_data_root(q: argparse.ArgumentParser) -> None:
    """``--data-root``: the folder a spec's relative paths point into."""
    q.add_argument("--data-root", metavar="DIR", default=None,
                   help="folder the spec's relative paths point into (default: $CREATURE_PUPPET_DATA "
                   "or ../shared/data)")
