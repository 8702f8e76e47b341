"""``creature-puppet bench``: design-phase time per stage, per-tick step time of the runtime on a
real performance with a breakdown of where it goes, model file size and resident memory."""

from __future__ import annotations

import resource
import tempfile
import time
from pathlib import Path

# the library is imported by the functions, so that the command's parser (which reads the
# defaults below) starts without numpy or scikit-learn

#: What ``bench`` measures by default: the Fox spec and a CMU walk in none of its clips.
DEFAULT_SPEC = Path("examples") / "fox.toml"
DEFAULT_INPUT = "human/cmu/cmu_06_01_walk.bvh"


def _breakdown(model, motion, repeats: int) -> dict[str, float]:
    """Median microseconds per tick of each part of the tick, measured part by part on the
    performance's own frames (each part once per tick; classification once per unit)."""
    import numpy as np

    from .features.pose import reference_scale
    from .runtime.puppeteer import _BLAS, Puppeteer

    pup = Puppeteer(model, performer_height_m=motion.upright_height())
    pup._scale = reference_scale(pup.performer_height_m)
    fps = pup.fps
    m = motion.resample(fps) if abs(motion.fps - fps) > 1e-9 else motion
    p = m.positions * pup._scale
    origin = np.array([p[0, 2, 0], 0.0, p[0, 2, 2]])
    ev = pup._evaluator
    parts: dict[str, list[float]] = {"features": [], "mapping": [], "classify_per_unit": [], "graph_and_compose": []}
    L = pup.L
    with _BLAS.limit(limits=1, user_api="blas"):
        for _ in range(repeats):
            for k in range(2, m.n_frames):
                t0 = time.perf_counter()
                x = ev.frame(p[k - 2:k + 1], fps, origin=origin)
                t1 = time.perf_counter()
                if pup._dense_map is not None:
                    y = pup._dense_map @ x + pup._map_b
                    np.clip(y, pup._lower, pup._upper, out=y)
                t2 = time.perf_counter()
                parts["features"].append(t1 - t0)
                parts["mapping"].append(t2 - t1)
                if pup.classifier is not None and k >= L and k % L == 0:
                    t3 = time.perf_counter()
                    pup._classify(p[k - L:k])
                    parts["classify_per_unit"].append(time.perf_counter() - t3)
                if pup.graph is not None:
                    t4 = time.perf_counter()
                    pup._label_index = max(pup._label_index, 0)
                    pup._advance_graph()
                    pup._y_graph[:] = pup._graph_frame()
                    pup._out[:] = pup._weight * (pup._y_graph - pup._y_map) + pup._y_map
                    pup._move_root(m.positions[k])
                    parts["graph_and_compose"].append(time.perf_counter() - t4)
    return {k: round(float(np.median(v)) * 1e6, 2) for k, v in parts.items() if v}


def run_bench(spec: str | Path = DEFAULT_SPEC, *, input_clip: str | Path = DEFAULT_INPUT,
              data_root: str | Path | None = None, repeats: int = 5) -> dict:
    """Measure everything ``creature-puppet bench`` reports; returns plain data."""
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
    steps = []
    for _ in range(repeats):
        perf = run_performance(model, motion)
        steps.append(perf.step_s)
    s = np.concatenate(steps)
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
        "step_breakdown_us": _breakdown(model, motion, 1),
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
