"""Evaluation (``creature-puppet eval``, ``classify-eval``): pose-only, designed-only and
hybrid puppetry on the same real performances and characters, measured against Table 7.1 of the
thesis; the classifier's evaluation as text.

>>> from creature_puppet.evaluation import run_evaluation, format_table71
>>> result = run_evaluation(["examples/fox.toml"], ["human/cmu/cmu_06_01_walk.bvh"],
...                         data_root="../shared/data", out_dir="out/eval")   # doctest: +SKIP
>>> print(format_table71(result))                                              # doctest: +SKIP

What lives here
    :mod:`.run` (the experiment), :mod:`.methods` (the three methods), :mod:`.performances`
    (the clips), :mod:`.metrics`, :mod:`.footfall`, :mod:`.table` (Table 7.1), :mod:`.report`
    (report.md / report.json), :mod:`.classify_report` (``classify-eval``'s text).

What it may import
    Every stage (core, io, features, mapping, classify, graph, runtime, outputs for its plots),
    :mod:`creature_puppet.config`, ``model`` and ``train``. Nothing imports evaluation but cli.
"""

from .footfall import Footfall, body_size, footfall_pattern, pattern_errors, select_feet, stance_flags
from .methods import METHODS, make_puppeteer, neutral_pose, run_method
from .performances import DEFAULT_CLIPS, ClipSpec, LoadedClip, join_clips, load_clip, parse_clip
from .report import format_report, write_report
from .run import DEFAULT_SPECS, HUMANOID_JOINT_MAPS, Thresholds, default_specs, run_evaluation
from .table import CLAIMED, ROWS, format_table71, table71

__all__ = [
    "CLAIMED",
    "DEFAULT_CLIPS",
    "DEFAULT_SPECS",
    "HUMANOID_JOINT_MAPS",
    "METHODS",
    "ROWS",
    "ClipSpec",
    "Footfall",
    "LoadedClip",
    "Thresholds",
    "body_size",
    "default_specs",
    "footfall_pattern",
    "format_report",
    "format_table71",
    "join_clips",
    "load_clip",
    "make_puppeteer",
    "neutral_pose",
    "parse_clip",
    "pattern_errors",
    "run_evaluation",
    "run_method",
    "select_feet",
    "stance_flags",
    "table71",
    "write_report",
]
