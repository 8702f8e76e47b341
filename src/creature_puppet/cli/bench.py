"""``bench``: design time per stage, per-frame step time, model size and memory."""

from __future__ import annotations

import argparse

from .options import add_data_root, int_flag


def cmd_bench(args: argparse.Namespace) -> int:
    import json

    from ..bench import format_bench, run_bench

    result = run_bench(args.spec, input_clip=args.input, data_root=args.data_root, repeats=args.repeat)
    print(json.dumps(result, indent=1) if args.json else format_bench(result))
    return 0


def register(sub) -> None:
    """Add ``bench`` to the subparsers ``sub``."""
    from ..bench import DEFAULT_INPUT, DEFAULT_SPEC

    p = sub.add_parser(
        "bench",
        help="measure design time per stage, per-frame step time, model size and memory",
        description="Train a spec (default: the Fox), run a real performance through the runtime and report "
        "the per-frame step time (median, p99, frames per second, and where a tick goes), the design-phase "
        "time per stage, the model file size and the resident memory.",
    )
    p.add_argument("--spec", default=str(DEFAULT_SPEC), help=f"puppet spec (default {DEFAULT_SPEC})")
    p.add_argument("--input", default=DEFAULT_INPUT, help=f"performance, relative to the data root (default {DEFAULT_INPUT})")
    p.add_argument("--repeat", type=int_flag(1, 1000), default=5, help="runs of the performance (default 5)")
    p.add_argument("--json", action="store_true", help="print JSON")
    add_data_root(p)
    p.set_defaults(func=cmd_bench)
