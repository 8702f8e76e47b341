"""``creature-puppet bench``: design-phase time per stage, per-tick step time of the runtime on a
real performance with a breakdown by runtime stage (as each tick times its stages, see
:attr:`~creature_puppet.runtime.puppeteer.PuppetState.stage_s`), model file size and resident
memory."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .runtime.puppeteer import Performance

# the library (and tempfile, resource) is imported by the functions, so that the command's parser
# (which reads the defaults below) starts without numpy or scikit-learn

#: What ``bench`` measures by default: the Fox spec and a CMU walk in none of its clips.
DEFAULT_SPEC = Path("examples") / "fox.toml"
DEFAULT_INPUT = "human/cmu/cmu_06_01_walk.bvh"


def _breakdown(perfs: list[Performance], recognised_every: int) -> dict[str, float]:
    """Median microseconds per tick of each runtime stage (:attr:`Puppeteer.STAGES`), as the
    ticks themselves timed them; the recogniser's over every tick (``recognise``) and over the
    ticks that classified the sliding window (every ``recognised_every``-th tick, the spec's
    ``recognition_hop``), as ``recognise_per_decision``."""
    import numpy as np

    from .runtime.puppeteer import Puppeteer

    st = np.concatenate([p.stage_s for p in perfs])
    out = {}
    for k, name in enumerate(Puppeteer.STAGES):
        if name == "recognise":
            idx = np.arange(recognised_every - 1, perfs[0].n_ticks, recognised_every)
            per_unit = np.concatenate([p.stage_s[idx, k] for p in perfs])
            out[name] = round(float(np.median(st[:, k])) * 1e6, 2)
            if per_unit.size:
                out["recognise_per_decision"] = round(float(np.median(per_unit)) * 1e6, 2)
            continue
        out[name] = round(float(np.median(st[:, k])) * 1e6, 2)
    return out


def run_bench(spec: str | Path = DEFAULT_SPEC, *, input_clip: str | Path = DEFAULT_INPUT,
              data_root: str | Path | None = None, repeats: int = 5) -> dict:
    """Measure everything ``creature-puppet bench`` reports; returns plain data."""
    import resource
    import tempfile

    import numpy as np

    from .io.assets import resolve
    from .io.performer import read_performer
    from .model import load_model, save_model
    from .runtime.puppeteer import run_performance
    from .train import train

    t0 = time.perf_counter()
    model = train(spec, data_root=data_root)
    train_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "model.puppet"
        t = time.perf_counter()
        save_model(path, model)
        save_s = time.perf_counter() - t
        size = path.stat().st_size
        t = time.perf_counter()
        model = load_model(path)
        load_s = time.perf_counter() - t
    clip = Path(input_clip)
    if not clip.is_absolute() and not clip.is_file():
        clip = resolve(str(input_clip), data_root)
    motion = read_performer(clip)
    perfs = [run_performance(model, motion) for _ in range(repeats)]
    s = np.concatenate([p.step_s for p in perfs])
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    times = model.design.get("times", {})
    return {
        "spec": str(spec),
        "input": str(input_clip),
        "ticks": int(s.size),
        "step_ms_median": round(float(np.median(s)) * 1e3, 4),
        "step_ms_p99": round(float(np.percentile(s, 99)) * 1e3, 4),
        "step_ms_max": round(float(s.max()) * 1e3, 4),
        "frames_per_second": round(1.0 / float(np.mean(s)), 1),
        "step_breakdown_us": _breakdown(perfs, model.parameters.recognition_hop),
        "design_s": {k.removesuffix("_s"): round(v, 3) for k, v in times.items()},
        "train_wall_s": round(train_s, 3),
        "model_bytes": int(size),
        "model_save_s": round(save_s, 4),
        "model_load_s": round(load_s, 4),
        "max_rss_mb": round(rss_mb, 1),
    }


def format_bench(r: dict) -> str:
    """The bench result as text."""
    lines = [
        f"spec {r['spec']}, performance {r['input']} ({r['ticks']} ticks)",
        f"step (everything but drawing): median {r['step_ms_median']:.3f} ms, p99 {r['step_ms_p99']:.3f} ms, "
        f"max {r['step_ms_max']:.3f} ms, {r['frames_per_second']:.0f} frames/s",
        "  where a tick goes (median us): " + ", ".join(f"{k} {v:.1f}" for k, v in r["step_breakdown_us"].items()),
        "design phase (s): " + ", ".join(f"{k} {v:.3f}" for k, v in r["design_s"].items()),
        f"model file {r['model_bytes'] / 1e6:.2f} MB (save {r['model_save_s']:.3f} s, load {r['model_load_s']:.3f} s)",
        f"resident memory (max RSS) {r['max_rss_mb']:.0f} MB",
    ]
    return "\n".join(lines)
