"""``demo``: train the embedded demo creature and puppet the demo performance (``make demo``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .run import write_run_outputs


def cmd_demo(args: argparse.Namespace) -> int:
    from ..demo import DEMO_SPEC, demo_performer
    from ..io.performer import write_performer
    from ..model import save_model
    from ..runtime import run_performance
    from ..runtime.summary import format_performance
    from ..train import train

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"training the demo creature from {DEMO_SPEC.name} (embedded, procedural: no data files) ...")
    model = train(DEMO_SPEC, progress=lambda m: print("  " + m))
    model_path = out / "demo.puppet"
    save_model(model_path, model)
    performer = demo_performer(fps=30.0)
    perf_path = out / "demo_performer.json"
    write_performer(perf_path, performer)
    segments = " -> ".join(dict.fromkeys(performer.labels or ()))
    print(f"running the demo performance ({segments}, {performer.duration_s:.1f} s) ...")
    perf = run_performance(model, performer)
    print("  " + format_performance(perf))
    glb, preview = out / "demo_puppet.glb", out / "demo_preview.gif"
    print(f"wrote {model_path}  (the trained model)")
    print(f"wrote {perf_path}  (the performer)")
    for line in write_run_outputs(model, perf, output=glb, bvh=out / "demo_puppet.bvh",
                                  report=out / "demo_report.json", preview=preview):
        print(f"wrote {line}")
    print(f"Open {glb} in Blender (File > Import > glTF 2.0) or any glTF viewer, or look at {preview}.")
    return 0


def register(sub) -> None:
    """Add ``demo`` to the subparsers ``sub``."""
    p = sub.add_parser(
        "demo",
        help="train the embedded demo creature and puppet the demo performance (make demo)",
        description="Train the procedural demo creature from its embedded spec, run the procedural demo "
        "performance (walk, run, stand, walk with a raised arm, bend the knees) through the runtime, and write "
        "the model, the creature's animation (.glb, .bvh), the per-frame report and a preview GIF to OUT.",
    )
    p.add_argument("--out", default="out/demo", metavar="DIR", help="output folder (default: out/demo)")
    p.set_defaults(func=cmd_demo)
