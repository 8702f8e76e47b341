"""``view``: replay a puppeted performance in the browser viewer, with a timeline scrubber."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _takes(models, take: Path, args):
    """(frames per model, fps, what it is) for TAKE: a performer recording (run through each
    model), a run report (its recorded input, run again) or a .glb with a ``puppet`` animation."""
    import json

    from ..core.errors import InputError
    from ..io.performer import read_performer
    from ..outputs.viewer_replay import glb_frames, replay_frames
    from ..runtime import run_performance

    suffix = take.suffix.lower()
    if suffix in (".glb", ".gltf"):
        if len(models) > 1:
            raise InputError("a .glb take holds one creature's animation: give one model", take)
        return [glb_frames(models[0], take)], float(models[0].parameters.fps), "animation"
    if suffix == ".json":
        doc = json.loads(take.read_text(encoding="utf-8"))
        if isinstance(doc, dict) and doc.get("format") == "creature-puppet/run-report":
            source = doc.get("input")
            if not source:
                raise InputError("this run report does not name its input (written by an older version): "
                                 "give the performer file instead", take)
            take = Path(source) if Path(source).is_absolute() else (take.parent / source)
            if not take.is_file():
                take = Path(source)
    motion = read_performer(take, joint_map=args.joint_map, scale=args.scale, up=args.up)
    takes = [replay_frames(m, run_performance(m, motion, performer_height_m=args.height)) for m in models]
    return takes, float(models[0].parameters.fps), f"performance {take}"


def cmd_view(args: argparse.Namespace) -> int:
    import signal
    import threading

    from ..model import load_model
    from ..outputs.viewer_replay import ReplayViewer

    take = args.take
    models = [load_model(m) for m in args.model]
    takes, fps, what = _takes(models, Path(take), args)
    viewer = ReplayViewer(models, takes, fps=fps, port=args.port)
    print(f"{', '.join(m.name for m in models)}: {what}, {len(takes[0])} frames at {fps:g} fps", file=sys.stderr)
    print(f"viewer on http://127.0.0.1:{viewer.port}  (Ctrl-C stops)", file=sys.stderr, flush=True)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, lambda *_: viewer.stop())
    try:
        viewer.run(duration_s=args.duration)
    finally:
        viewer.close()
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return 0


def register(sub) -> None:
    """Add ``view`` to the subparsers ``sub``."""
    from .options import add_performer_options, height_flag, number_flag

    p = sub.add_parser(
        "view",
        help="replay a puppeted performance in the browser viewer (timeline scrubber)",
        description="Serve the viewer on 127.0.0.1 and replay TAKE: a performer recording (.bvh/.json/.csv, run "
        "through every MODEL, switched in the page), a run report (`run --report`: its input is run again) or a "
        ".glb written by `run` or `live --record` (the creature's 'puppet' animation alone). The page shows the "
        "performer and the creature side by side, the class, the graph vertex and what drives each body part, "
        "with play, speed and a frame slider.",
    )
    p.add_argument("model", nargs="+", help="a .puppet model file; several are switched in the page")
    p.add_argument("take", help="a performer recording, a run report (.json) or a .glb with a 'puppet' animation")
    p.add_argument("--port", type=int, default=8080, help="TCP port on 127.0.0.1 (default 8080; 0: a free one, printed)")
    p.add_argument("--duration", type=number_flag(0, 86400, lo_open=True, what="seconds"), metavar="S", help="stop after S seconds (default: Ctrl-C)")
    p.add_argument("--height", type=height_flag(), metavar="M", help="the performer's upright head height over the feet "
                   "(default: from the clip's leg length)")
    add_performer_options(p)
    p.set_defaults(func=cmd_view)
