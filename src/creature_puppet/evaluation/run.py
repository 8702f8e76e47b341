"""``run_evaluation``: train each spec, run every performance through the three methods
(:mod:`.methods`) on the same runtime, and measure what Table 7.1 of the thesis claims.

Measures (per method and character; every number is in the result, the thresholds in
:class:`Thresholds`):

1. **Recognition** — the label of every completed unit (the runtime classifies after each L
   ticks) against the truth of its frames (units whose frames disagree are left out): unit
   accuracy, cyclic accuracy, confusion matrix. Pose-only does not classify.
2. **Natural character style** — in every *gait window* (a run of cyclic truth, from 2 L ticks +
   the fade after its start, at least two designed cycles long): the feet's stance from
   :mod:`.footfall` on the creature's own frame (forward kinematics of the DOFs), duty factor and
   phase offsets relative to the reference foot, compared with each designed cycle's; the
   *nearest* designed gait (smallest ``duty error / 0.1 + phase error / 0.05``) and the truth
   motion's are both kept. Cycle length: median touchdown interval / designed. The distance of
   the truth motion's graph DOFs to its nearest designed frame (RMS, range units).
3. **Continuity** — per-tick DOF step and acceleration (range units, p99 and max, pooled over
   clips) against the designed cycles' own; pops: ticks at which some DOF steps by more than
   1.5x its designed maximum (floored at 1/4 of the fastest DOF's, the runtime's rule); the same
   without the runtime's step limiter (``max_step_factor=1e9``) to show what the limiter removes;
   the share of ticks at which the limiter was active. Foot skating: horizontal world speed of
   planted feet (root travel and facing included: :func:`performance_animation` + FK), in body
   heights per second, against the designed cycles travelling at their designed speed.
4. **Various motion** — on non-cyclic truth (after the same skip): share of ticks whose pose is
   farther than ``new_pose_distance`` (RMS over the active DOFs, range units) from every designed
   frame while inside the DOF ranges; per DOF with tags, the largest |correlation| with its
   tagged markers' torso-relative coordinates (performer facing frame), and the share of those
   DOFs at or above ``follow_r``.
5. **Real time** — the runtime's own per-tick step time (everything but drawing); recognition
   latency: ticks from each onset of a cyclic truth to the first tick at which the classifier
   says it *and* the graph plays it, and from each onset of non-cyclic truth back to
   ``non_cyclic``.
6. **Human -> human** — for a humanoid character (:data:`HUMANOID_JOINT_MAPS`): cosine between the
   performer's and the character's upper arm, forearm, thigh and shank directions (both sides),
   each in its own body's facing frame.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..assets import load_design_data
from ..config import load_spec
from ..core.conventions import LIMB_SEGMENTS, PERFORMER_INDEX
from ..core.motion import local_from_dofs
from ..runtime.puppeteer import NON_CYCLIC, Performance, Puppeteer
from .footfall import Footfall, body_size, footfall_pattern, pattern_errors, select_feet, stance_flags
from .mapping_report import gesture_peaks, peak_summary
from .methods import METHODS, designed_frames, motion_cycle, run_method
from .metrics import (
    confusion_matrix,
    designed_step_limits,
    follow_correlations,
    limb_cosines,
    nearest_designed_distance,
    pop_ticks,
    segment_events,
    transition_latencies,
    unit_truths,
)
from .performances import (
    DEFAULT_CLIPS,
    LoadedClip,
    class_map,
    load_clip,
    load_manifest,
    parse_clip,
    truth_class,
)

__all__ = ["DEFAULT_SPECS", "HUMANOID_JOINT_MAPS", "Thresholds", "default_specs", "run_evaluation"]

#: The example specs evaluated by default (four creatures and the humanoid robot).
DEFAULT_SPECS: tuple[str, ...] = ("fox", "wolf", "horse", "velociraptor", "robot")

#: Performer joint -> joint of a humanoid character, for the human -> human measures. A character
#: is humanoid when its skeleton has every joint of one of these maps.
HUMANOID_JOINT_MAPS: dict[str, dict[str, str]] = {
    "RobotExpressive": {
        "l_shoulder": "UpperArmL", "l_elbow": "LowerArmL", "l_hand": "Palm2L",
        "r_shoulder": "UpperArmR", "r_elbow": "LowerArmR", "r_hand": "Palm2R",
        "l_hip": "UpperLegL", "l_knee": "LowerLegL", "l_foot": "FootL",
        "r_hip": "UpperLegR", "r_knee": "LowerLegR", "r_foot": "FootR",
    },
}  # fmt: skip

_SEGMENT_NAMES = ("upper_arm", "forearm", "upper_arm", "forearm", "thigh", "shank", "thigh", "shank")


@dataclass(frozen=True)
class Thresholds:
    """The thresholds behind every Y/N of Table 7.1 (and the pop and new-pose definitions)."""

    phase_error: float = 0.05
    """gait kept: median over gait windows of the mean phase-offset error, fraction of a cycle"""
    duty_error: float = 0.1
    """gait kept: median over gait windows of the mean duty-factor error"""
    new_pose_distance: float = 0.05
    """a pose is new when its RMS range-normalised distance to every designed frame exceeds this"""
    new_pose_share: float = 0.2
    """various motion: share of non-cyclic ticks with new poses"""
    pop_factor: float = 1.5
    """a pop is a DOF step above this times the DOF's designed maximum"""
    realtime_step_s: float = 1.0 / 30.0
    """real time: p99 per-tick step time at most one internal frame"""
    limb_cosine: float = 0.7
    """human -> human: mean limb-direction cosine over every tick"""
    recognition_accuracy: float = 0.7
    """human -> character: unit accuracy of a classifying method"""
    follow_r: float = 0.5
    """a tagged DOF follows the performer when |r| with its markers reaches this"""
    follow_share: float = 0.5
    """human -> character: share of tagged DOFs that follow (pose-mapping methods)"""


def default_specs() -> list[Path]:
    """The example specs: ``examples/NAME.toml`` under the working directory, else the checkout's."""
    here = Path("examples")
    if not (here / "fox.toml").is_file():
        here = Path(__file__).resolve().parents[3] / "examples"
    return [here / f"{n}.toml" for n in DEFAULT_SPECS]


def _nan(x: Any) -> Any:
    return None if isinstance(x, float) and not np.isfinite(x) else x


def _f(x: Any, nd: int = 4) -> float | None:
    if x is None:
        return None
    x = float(x)
    return round(x, nd) if np.isfinite(x) else None


def _median(xs: Iterable[float]) -> float | None:
    a = np.array([x for x in xs if x is not None and np.isfinite(x)], dtype=float)
    return float(np.median(a)) if a.size else None


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _humanoid_map(character) -> dict[str, str] | None:
    names = set(character.skeleton.names)
    for m in HUMANOID_JOINT_MAPS.values():
        if set(m.values()) <= names:
            return m
    return None


# --------------------------------------------------------------------------------- context
@dataclass(eq=False)
class _Context:
    """What every clip of one spec is measured against."""

    name: str
    model: Any
    spec: Any
    span: np.ndarray
    active: np.ndarray
    masks: np.ndarray  # (M, n_dofs) the DOFs each cyclic motion takes from the graph
    designed: np.ndarray  # (n_designed, n_dofs)
    designed_motion: np.ndarray
    cycles: list[np.ndarray]
    feet: np.ndarray
    foot_names: list[str]
    size: float
    footfalls: list[Footfall]
    designed_stance: list[np.ndarray]
    step_limit: np.ndarray
    n_negligible: int
    designed_max_step: float
    designed_max_accel: float
    runtime_max_step: np.ndarray
    designed_skate: dict
    cmap: dict
    mapped: np.ndarray
    dof_markers: list[tuple[str, ...]]
    humanoid: dict[str, str] | None
    leg_dof: int
    skip: int


def _body_positions(model, dofs: np.ndarray) -> np.ndarray:
    sk = model.character.skeleton
    lr, lt = local_from_dofs(sk, model.table, dofs)
    return sk.forward_kinematics(lr, lt)[1]


def _model_and_spec(entry, data_root) -> tuple[Any, Any, str]:
    """(model, spec, label) of a ``specs`` entry: a spec file (trained here), a ``.puppet``
    model file or a PuppetModel (the spec it was trained from is read from its ``spec_text``)."""
    import tomllib

    from ..config import parse_spec
    from ..model import PuppetModel, load_model
    from ..train import train

    if isinstance(entry, PuppetModel) or str(entry).endswith(".puppet"):
        model = entry if isinstance(entry, PuppetModel) else load_model(entry)
        if not model.spec_text:
            raise ValueError(f"model {model.name!r} holds no spec text to evaluate against")
        label = str(entry) if not isinstance(entry, PuppetModel) else f"model {model.name}"
        return model, parse_spec(tomllib.loads(model.spec_text), Path(f"{model.name}.toml")), label
    return train(entry, data_root=data_root), load_spec(entry), str(entry)


def _context(spec, model, data_root) -> _Context:
    from ..mapping.design import joint_markers

    design = load_design_data(spec, data_root)
    table = model.table
    span = np.where(table.upper - table.lower > 1e-12, table.upper - table.lower, 1.0)
    # DOFs measured in range units: active, with a range that is not negligible (a DOF that moves
    # only in an animation outside the range animations can have a range of a micrometre, where
    # clamping noise would look like a pop)
    tol = np.where(table.is_translation, 1e-3 * body_size(model.character), 1e-3)
    active = table.active & (table.upper - table.lower > tol)
    g = model.graph
    masks = model.facts.dof_masks.copy()
    designed, dmotion = designed_frames(model)
    cycles = [motion_cycle(model, m) for m in range(g.n_motions)]
    char = model.character
    size = body_size(char)
    feet = select_feet(char, _body_positions(model, cycles[0]))
    footfalls, dstance, dskate = [], [], {}
    for m, cyc in enumerate(cycles):
        body = _body_positions(model, cyc)[:, feet]
        st = stance_flags(body, g.fps, size=size, cyclic=True)
        footfalls.append(footfall_pattern(st, cyclic=True))
        dstance.append(st)
        speed = model.facts.speed(g.motion_names[m])
        v = (np.roll(body, -1, axis=0) - np.roll(body, 1, axis=0)) * (0.5 * g.fps)
        v[..., 2] += speed
        sp = np.linalg.norm(v[..., [0, 2]], axis=-1)[st] / size
        dskate[g.motion_names[m]] = {"median_h_per_s": _f(np.median(sp)) if sp.size else None,
                                     "p95_h_per_s": _f(np.percentile(sp, 95)) if sp.size else None}
    step_limit, _accel_limit, max_step, max_acc = designed_step_limits(cycles, span, active)
    mapping = model.mapping
    if hasattr(mapping, "A"):
        mapped = np.flatnonzero((np.diff(mapping.A.tocsr().indptr) > 0) & active)
    else:
        mapped = np.array(sorted(i for i in mapping.dofs if active[i]), dtype=np.int64)
    jm = joint_markers(design)
    dof_markers = [tuple(jm[int(table.joints[i])]) for i in mapped]
    # the leg DOF of the plots: the DOF of a foot's chain that moves most in the first cycle
    chain = set()
    for f in feet:
        chain.update([int(f)] + char.skeleton.ancestors(int(f))[:3])
    cand = [i for i in np.flatnonzero(active & ~table.is_translation) if int(table.joints[i]) in chain]
    ptp = np.ptp(cycles[0], axis=0) / span
    leg_dof = int(max(cand, key=lambda i: ptp[i])) if cand else int(np.argmax(ptp * active))
    fade = int(round(0.2 * g.fps))
    return _Context(
        name=model.name, model=model, spec=spec, span=span, active=active, masks=masks, designed=designed,
        designed_motion=dmotion, cycles=cycles, feet=feet, foot_names=[char.skeleton.names[f] for f in feet], size=size,
        footfalls=footfalls, designed_stance=dstance, step_limit=step_limit,
        n_negligible=int(np.count_nonzero(table.active & ~active)),
        designed_max_step=max_step, designed_max_accel=max_acc,
        runtime_max_step=Puppeteer.DEFAULT_MAX_STEP_FACTOR * model.facts.step_limits / span,
        designed_skate=dskate, cmap=class_map(spec, load_manifest(data_root)), mapped=mapped,
        dof_markers=dof_markers, humanoid=_humanoid_map(char), leg_dof=leg_dof,
        skip=2 * model.parameters.unit_frames + fade,
    )


# --------------------------------------------------------------------------------- one run
@dataclass(eq=False)
class _Measured:
    """Per-tick arrays and per-event records of one (clip, method)."""

    perf: Performance
    truth: list
    units: list  # (tick, truth, predicted)
    windows: list[dict]
    steps: np.ndarray  # (n_ticks - 1, n_active) range units
    accels: np.ndarray
    pops: np.ndarray
    pops_raw: np.ndarray | None
    pops_global: int
    pops_global_raw: int | None
    limiter_ticks: int
    planted: np.ndarray
    skate: np.ndarray  # (n_ticks, n_feet) planted-foot speed / size, NaN where not planted
    nearest: np.ndarray  # (n_ticks,)
    inside: np.ndarray  # (n_ticks,) bool
    noncyc: np.ndarray  # (n_ticks,) bool, non-cyclic truth after the skip
    follow: list[dict]
    latency: list[dict]
    cosines: np.ndarray | None


def _valid_ticks(truth: Sequence, skip: int) -> np.ndarray:
    """(n,) bool: ticks at least ``skip`` after the start of their truth run."""
    ok = np.zeros(len(truth), dtype=bool)
    for a, b, _ in segment_events(truth):
        ok[a + skip:b] = True
    return ok


def _windows(ctx: _Context, perf: Performance, truth: list, body_feet: np.ndarray) -> list[dict]:
    g = ctx.model.graph
    out = []
    for a, b, lab in segment_events(truth):
        if lab is None or lab == NON_CYCLIC or lab not in g.motion_names:
            continue
        m_true = g.motion_names.index(lab)
        start = a + ctx.skip
        if b - start < 2 * g.cycle_frames[m_true]:
            continue
        st = stance_flags(body_feet[start:b], perf.fps, size=ctx.size)
        fp = footfall_pattern(st)
        errs = []
        for m, des in enumerate(ctx.footfalls):
            de, pe = pattern_errors(fp, des)
            other = pe[1:] if pe.size > 1 else pe
            errs.append({"motion": g.motion_names[m], "duty_error": float(de.mean()), "duty_error_max": float(de.max()),
                         "phase_error": float(other.mean()), "phase_error_max": float(other.max()),
                         "cycle_ratio": _nan(fp.period_frames / g.cycle_frames[m])})
        score = [e["duty_error"] / 0.1 + e["phase_error"] / 0.05 for e in errs]
        near = errs[int(np.argmin(score))]
        sel = np.flatnonzero(ctx.designed_motion == m_true)
        d = nearest_designed_distance(perf.dofs[start:b], ctx.designed[sel], ctx.span, ctx.masks[m_true])
        out.append({"start": int(start), "stop": int(b), "truth": lab, "duty_factor": fp.duty_factor.tolist(),
                    "phase_offset": [_nan(float(x)) for x in fp.phase_offset], "period_frames": _nan(fp.period_frames),
                    "vs_truth": errs[m_true], "vs_nearest": near,
                    "dof_distance_median": float(np.median(d)), "dof_distance_p95": float(np.percentile(d, 95)),
                    "stance": st})
    return out


def _measure(ctx: _Context, clip: LoadedClip, method: str, perf: Performance, perf_raw: Performance | None,
             thr: Thresholds) -> _Measured:
    model = ctx.model
    g = model.graph
    sk = model.character.skeleton
    n = perf.n_ticks
    labels = clip.motion.labels or ("unlabelled",) * n
    truth = [truth_class(lab, ctx.cmap) for lab in labels[:n]] + [None] * max(0, n - len(labels))
    L = model.parameters.unit_frames
    units = []
    if method != "pose_only":
        units = [(t, tr, perf.labels[t]) for t, tr in unit_truths(truth, L) if tr is not None]
    body = _body_positions(model, perf.dofs)
    body_feet = body[:, ctx.feet]
    windows = _windows(ctx, perf, truth, body_feet)
    act = ctx.active
    y = perf.dofs[:, act] / ctx.span[act]
    steps = np.abs(np.diff(y, axis=0))
    accels = np.abs(np.diff(y, n=2, axis=0))
    pops = pop_ticks(perf.dofs, ctx.span, ctx.step_limit, act, factor=thr.pop_factor)
    pops_raw = None if perf_raw is None else pop_ticks(perf_raw.dofs, ctx.span, ctx.step_limit, act, factor=thr.pop_factor)
    glob = np.full(ctx.span.shape, ctx.designed_max_step)
    pops_global = int(pop_ticks(perf.dofs, ctx.span, glob, act, factor=thr.pop_factor).size)
    pops_global_raw = None if perf_raw is None else int(pop_ticks(perf_raw.dofs, ctx.span, glob, act, factor=thr.pop_factor).size)
    limiter = int(np.count_nonzero((steps >= (1 - 1e-9) * ctx.runtime_max_step[act]).any(axis=1)))
    planted = stance_flags(body_feet, perf.fps, size=ctx.size)
    from ..core.motion import heading_from_positions
    from ..outputs.export import performance_animation

    full = performance_animation(model, perf).global_positions(sk)  # world, root travel and facing included
    world = full[:, ctx.feet]
    v = np.linalg.norm(np.gradient(world[..., [0, 2]], axis=0), axis=-1) * perf.fps / ctx.size
    skate = np.where(planted, v, np.nan)
    ok = _valid_ticks(truth, ctx.skip)
    noncyc = ok & np.array([t == NON_CYCLIC for t in truth])
    nearest = nearest_designed_distance(perf.dofs, ctx.designed, ctx.span, act)
    tab = model.table
    inside = np.all((perf.dofs >= tab.lower - 1e-9) & (perf.dofs <= tab.upper + 1e-9), axis=1)
    follow = []
    for a, b, lab in segment_events(list(noncyc)):
        if not lab or b - a < 10:
            continue
        r = follow_correlations(perf.dofs[a:b], perf.performer[a:b], ctx.dof_markers, ctx.mapped)
        rr = r[np.isfinite(r)]
        spread = float(np.sqrt(np.mean(np.var(perf.dofs[a:b, act] / ctx.span[act], axis=0))))
        follow.append({"start": int(a), "stop": int(b), "n_dofs": int(rr.size), "spread": spread,
                       "median_r": _f(np.median(rr)) if rr.size else None,
                       "share_following": _f(np.mean(rr >= thr.follow_r)) if rr.size else None})
    latency = []
    if method != "pose_only":
        lab_arr = np.array(perf.labels)
        playing = g.motion[np.maximum(perf.vertices, 0)]
        reached = {c: (lab_arr == c) & (playing == k) for k, c in enumerate(g.motion_names)}
        reached[NON_CYCLIC] = lab_arr == NON_CYCLIC
        latency = [e for e in transition_latencies(truth, reached, grace=int(perf.fps))
                   if not (e["label"] == NON_CYCLIC and e["from_start"])]
    cos = None
    if ctx.humanoid is not None:
        ci = {k: sk.index(v) for k, v in ctx.humanoid.items()}
        segs = [(PERFORMER_INDEX[a], PERFORMER_INDEX[b], ci[a], ci[b]) for a, b in LIMB_SEGMENTS]
        side = (full[:, ci["r_hip"]] - full[:, ci["l_hip"]]) + (full[:, ci["r_shoulder"]] - full[:, ci["l_shoulder"]])
        c_head = np.arctan2(side[:, 2], -side[:, 0])
        cos = limb_cosines(perf.performer, full, heading_from_positions(perf.performer), c_head, segs)
    return _Measured(perf=perf, truth=truth, units=units, windows=windows, steps=steps, accels=accels, pops=pops,
                     pops_raw=pops_raw, pops_global=pops_global, pops_global_raw=pops_global_raw, limiter_ticks=limiter, planted=planted, skate=skate, nearest=nearest,
                     inside=inside, noncyc=noncyc, follow=follow, latency=latency, cosines=cos)


# --------------------------------------------------------------------------------- summaries
def _range_summary(ctx: _Context, ms: _Measured, a: int, b: int, thr: Thresholds) -> dict:
    """Measures over ticks [a, b) of one (clip, method): a whole clip or one segment."""
    units = [(tr, p) for t, tr, p in ms.units if a <= t < b]
    wins = [w for w in ms.windows if a <= w["start"] < b]
    nc = ms.noncyc[a:b]
    new = (ms.nearest[a:b] > thr.new_pose_distance) & ms.inside[a:b]
    fol = [f for f in ms.follow if a <= f["start"] < b]
    lat = [e for e in ms.latency if a <= e["onset"] < b]
    sk = ms.skate[a:b]
    cyc_ticks = np.array([t is not None and t != NON_CYCLIC for t in ms.truth[a:b]])
    out = {
        "ticks": int(b - a),
        "units": len(units),
        "unit_accuracy": _f(np.mean([tr == p for tr, p in units])) if units else None,
        "gait_windows": len(wins),
        "phase_error": _f(_median(w["vs_nearest"]["phase_error"] for w in wins)),
        "duty_error": _f(_median(w["vs_nearest"]["duty_error"] for w in wins)),
        "phase_error_vs_truth": _f(_median(w["vs_truth"]["phase_error"] for w in wins)),
        "duty_error_vs_truth": _f(_median(w["vs_truth"]["duty_error"] for w in wins)),
        "cycle_ratio_vs_truth": _f(_median(w["vs_truth"]["cycle_ratio"] for w in wins)),
        "dof_distance_cyclic": _f(_median(w["dof_distance_median"] for w in wins)),
        "noncyclic_ticks": int(nc.sum()),
        "new_pose_share": _f(np.mean(new[nc])) if nc.any() else None,
        "follow_share": _f(_median(f["share_following"] for f in fol)),
        "follow_median_r": _f(_median(f["median_r"] for f in fol)),
        "skate_cyclic_median_h_per_s": _f(np.nanmedian(sk[cyc_ticks])) if np.isfinite(sk[cyc_ticks]).any() else None,
        "pops": int(np.count_nonzero((ms.pops >= a) & (ms.pops < b))),
        "latency": [{"label": e["label"], "onset": e["onset"], "frames": e["latency_frames"]} for e in lat],
    }
    if ms.cosines is not None:
        out["limb_cosine"] = _f(ms.cosines[a:b].mean())
    return out


def _aggregate(ctx: _Context, method: str, runs: list[tuple[LoadedClip, _Measured]], thr: Thresholds) -> dict:
    g = ctx.model.graph
    classes = [NON_CYCLIC, *g.motion_names]
    pairs = [(tr, p) for _, ms in runs for _, tr, p in ms.units]
    truths, conf = confusion_matrix(pairs, classes)
    diag = sum(conf[truths.index(c), classes.index(c)] for c in truths if c in classes)
    cyc_rows = [t for t in truths if t != NON_CYCLIC]
    cyc_total = sum(int(conf[truths.index(t)].sum()) for t in cyc_rows)
    cyc_hit = sum(int(conf[truths.index(t), classes.index(t)]) for t in cyc_rows if t in classes)
    wins = [w for _, ms in runs for w in ms.windows]
    steps = np.concatenate([ms.steps.ravel() for _, ms in runs])
    accels = np.concatenate([ms.accels.ravel() for _, ms in runs])
    ticks = sum(ms.perf.n_ticks for _, ms in runs)
    step_s = np.concatenate([ms.perf.step_s for _, ms in runs])
    nc = np.concatenate([ms.noncyc for _, ms in runs])
    new = np.concatenate([(ms.nearest > thr.new_pose_distance) & ms.inside for _, ms in runs])
    near = np.concatenate([ms.nearest for _, ms in runs])
    fol = [f for _, ms in runs for f in ms.follow]
    cyc_ticks = np.concatenate([np.array([t is not None and t != NON_CYCLIC for t in ms.truth]) for _, ms in runs])
    skate = np.concatenate([ms.skate for _, ms in runs])
    sk_c = skate[cyc_ticks]
    sk_c = sk_c[np.isfinite(sk_c)]
    sk_all = skate[np.isfinite(skate)]
    lat = [e for _, ms in runs for e in ms.latency]

    def lat_stats(sel):
        got = [e["latency_frames"] for e in sel if e["latency_frames"] is not None]
        return {"events": len(sel), "missed": len(sel) - len(got),
                "median_frames": _f(np.median(got)) if got else None, "max_frames": int(max(got)) if got else None,
                "median_s": _f(np.median(got) / g.fps) if got else None}

    out = {
        "method": method,
        "clips": len(runs),
        "ticks": int(ticks),
        "recognition": None if method == "pose_only" else {
            "units": len(pairs), "unit_accuracy": _f(diag / len(pairs)) if pairs else None,
            "cyclic_accuracy": _f(cyc_hit / cyc_total) if cyc_total else None,
            "classes": classes, "truths": truths, "confusion": conf.tolist(),
            "recall": {t: _f(conf[truths.index(t), classes.index(t)] / conf[truths.index(t)].sum())
                       if t in classes and conf[truths.index(t)].sum() else None for t in truths},
        },
        "gait": {
            "windows": len(wins),
            "phase_error": _f(_median(w["vs_nearest"]["phase_error"] for w in wins)),
            "duty_error": _f(_median(w["vs_nearest"]["duty_error"] for w in wins)),
            "phase_error_max_foot": _f(_median(w["vs_nearest"]["phase_error_max"] for w in wins)),
            "duty_error_max_foot": _f(_median(w["vs_nearest"]["duty_error_max"] for w in wins)),
            "nearest_is_truth": _f(np.mean([w["vs_nearest"]["motion"] == w["truth"] for w in wins])) if wins else None,
            "phase_error_vs_truth": _f(_median(w["vs_truth"]["phase_error"] for w in wins)),
            "duty_error_vs_truth": _f(_median(w["vs_truth"]["duty_error"] for w in wins)),
            "cycle_ratio_vs_truth": _f(_median(w["vs_truth"]["cycle_ratio"] for w in wins)),
            "dof_distance_median": _f(_median(w["dof_distance_median"] for w in wins)),
            "dof_distance_p95": _f(_median(w["dof_distance_p95"] for w in wins)),
            "windows_kept": _f(np.mean([w["vs_nearest"]["phase_error"] <= thr.phase_error
                                        and w["vs_nearest"]["duty_error"] <= thr.duty_error for w in wins])) if wins else None,
        },
        "continuity": {
            "step_p99": _f(np.percentile(steps, 99), 5), "step_max": _f(steps.max(), 5),
            "accel_p99": _f(np.percentile(accels, 99), 5), "accel_max": _f(accels.max(), 5),
            "designed_step_max": _f(ctx.designed_max_step, 5), "designed_accel_max": _f(ctx.designed_max_accel, 5),
            "pops": int(sum(ms.pops.size for _, ms in runs)),
            "pops_without_limiter": None if any(ms.pops_raw is None for _, ms in runs) else int(sum(ms.pops_raw.size for _, ms in runs)),
            "pops_any_dof_rule": int(sum(ms.pops_global for _, ms in runs)),
            "pops_any_dof_rule_without_limiter": None if any(ms.pops_global_raw is None for _, ms in runs)
            else int(sum(ms.pops_global_raw for _, ms in runs)),
            "limiter_active_share": _f(sum(ms.limiter_ticks for _, ms in runs) / max(ticks, 1)),
            "skate_cyclic_median_h_per_s": _f(np.median(sk_c)) if sk_c.size else None,
            "skate_cyclic_p95_h_per_s": _f(np.percentile(sk_c, 95)) if sk_c.size else None,
            "skate_all_median_h_per_s": _f(np.median(sk_all)) if sk_all.size else None,
            "designed_skate": ctx.designed_skate,
        },
        "various": {
            "noncyclic_ticks": int(nc.sum()),
            "new_pose_share": _f(np.mean(new[nc])) if nc.any() else None,
            "designed_distance_median": _f(np.median(near[nc])) if nc.any() else None,
            "pose_spread": _f(_median(f["spread"] for f in fol)),
            "follow_share": _f(_median(f["share_following"] for f in fol)),
            "follow_median_r": _f(_median(f["median_r"] for f in fol)),
        },
        "realtime": {
            "step_ms_median": _f(np.median(step_s) * 1e3), "step_ms_p99": _f(np.percentile(step_s, 99) * 1e3),
            "step_ms_max": _f(step_s.max() * 1e3),
            "latency_enter": lat_stats([e for e in lat if e["label"] != NON_CYCLIC and not e["from_start"]]),
            "latency_enter_from_start": lat_stats([e for e in lat if e["label"] != NON_CYCLIC and e["from_start"]]),
            "latency_exit": lat_stats([e for e in lat if e["label"] == NON_CYCLIC]),
        },
        "valid": bool(all(np.all(np.isfinite(ms.perf.dofs)) and ms.inside.all() for _, ms in runs)),
    }
    if ctx.humanoid is not None:
        cos = np.concatenate([ms.cosines for _, ms in runs])
        cyc = cyc_ticks
        out["human"] = {
            "limb_cosine": _f(cos.mean()),
            "limb_cosine_cyclic": _f(cos[cyc].mean()) if cyc.any() else None,
            "limb_cosine_noncyclic": _f(cos[nc].mean()) if nc.any() else None,
            "by_segment": {name: _f(cos[:, [k for k, s in enumerate(_SEGMENT_NAMES) if s == name]].mean())
                           for name in dict.fromkeys(_SEGMENT_NAMES)},
        }
    return out


def _timeline_series(ctx: _Context, clip: LoadedClip, measured: dict[str, _Measured]) -> dict:
    """Small arrays for the plots (JSON-ready): the leg DOF under each method beside its designed
    cycle, and the class timeline."""
    g = ctx.model.graph
    any_ms = next(iter(measured.values()))
    i = ctx.leg_dof
    hy = measured.get("hybrid") or any_ms
    m0 = g.motion_names.index(hy.windows[0]["truth"]) if hy.windows else 0
    return {
        "clip": clip.spec.name,
        "fps": g.fps,
        "dof": ctx.model.table.names[i],
        "dof_values": {name: np.round(ms.perf.dofs[:, i], 5).tolist() for name, ms in measured.items()},
        "designed_cycle": np.round(ctx.cycles[m0][:, i], 5).tolist(),
        "designed_motion": g.motion_names[m0],
        "truth": [t if t is not None else "?" for t in any_ms.truth],
        "labels": {name: list(ms.perf.labels) for name, ms in measured.items() if name != "pose_only"},
        "classes": [NON_CYCLIC, *g.motion_names],
        "segments": [[a, b, s] for a, b, s in clip.segments],
        "n_ticks": any_ms.perf.n_ticks,
    }


def _footfall_series(ctx: _Context, clip: LoadedClip, measured: dict[str, _Measured], *, seconds: float = 3.0) -> dict | None:
    """Stance bars of the first gait window of the hybrid run (at most ``seconds``) under each
    method, beside the designed gait shifted to the hybrid's phase."""
    g = ctx.model.graph
    hy = measured.get("hybrid") or next(iter(measured.values()))
    if not hy.windows:
        return None
    win = hy.windows[0]
    a, b = win["start"], min(win["stop"], win["start"] + int(seconds * g.fps))
    des = ctx.designed_stance[g.motion_names.index(win["truth"])]
    ref = win["stance"][: b - a]
    tiled = np.resize(des, (b - a + des.shape[0], des.shape[1]))
    shift = int(np.argmax([np.sum(tiled[k:k + b - a] == ref) for k in range(des.shape[0])]))
    out = {"designed": tiled[shift:shift + b - a].astype(int).T.tolist()}
    for name, ms in measured.items():
        w = next((x for x in ms.windows if x["start"] == win["start"]), None)
        if w is not None:
            out[name] = w["stance"][: b - a].astype(int).T.tolist()
    return {"clip": clip.spec.name, "fps": g.fps, "feet": ctx.foot_names, "start": int(a), "stop": int(b),
            "motion": win["truth"], "stance": out}


# --------------------------------------------------------------------------------- public
def run_evaluation(
    specs: Sequence[str | Path] | None = None,
    clips: Sequence[Any] | None = None,
    *,
    data_root: str | Path | None = None,
    out_dir: str | Path | None = None,
    thresholds: Thresholds | None = None,
    without_limiter: bool = True,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Evaluate pose-only, designed-only and hybrid puppetry on the same performances and characters.

    Parameters
    ----------
    specs : spec files (default :func:`default_specs`: fox, wolf, horse, velociraptor, robot),
        trained here; an entry may also be a ``.puppet`` model file or a PuppetModel (not retrained;
        evaluated against the spec text it holds).
    clips : clip entries (default :data:`~.performances.DEFAULT_CLIPS`): paths relative to
        ``data_root``, ``demo:`` names, tables or :class:`~.performances.ClipSpec` (see
        :mod:`.performances`).
    data_root : where spec and clip paths point (default ``../shared/data``).
    out_dir : if given, :func:`~.report.write_report` writes the report there.
    thresholds : the Y/N thresholds (default :class:`Thresholds`).
    without_limiter : also run every method without the runtime's step limiter, to count the
        pops it removes (doubles the runtime cost).
    progress : called with a line of text per spec and clip.

    Returns
    -------
    dict — JSON-ready: ``specs`` (per spec: ``methods`` aggregates, ``clips`` per-clip and
    per-segment summaries, ``design`` facts, ``series`` for the plots), ``table71`` (rows x
    methods with the numbers behind each Y/N), ``thresholds``, ``clips`` (the list used),
    ``times_s``.
    """
    from .table import table71

    say = progress or (lambda _m: None)
    thr = thresholds or Thresholds()
    spec_entries = list(specs) if specs is not None else default_specs()
    entries = [parse_clip(c) for c in (clips if clips is not None else DEFAULT_CLIPS)]
    manifest = load_manifest(data_root)
    t_all = time.perf_counter()
    load_start = _load()
    cache: dict[tuple[str, float], LoadedClip] = {}
    result: dict[str, Any] = {"format": "creature-puppet/evaluation", "version": 1, "thresholds": asdict(thr),
                              "methods": list(METHODS), "clips": [], "specs": {}, "times_s": {}}
    for entry in spec_entries:
        t0 = time.perf_counter()
        say(f"{entry if not hasattr(entry, 'character') else entry.name}: design ...")
        model, spec, spec_label = _model_and_spec(entry, data_root)
        ctx = _context(spec, model, data_root)
        t_train = time.perf_counter() - t0
        fps = float(model.parameters.fps)
        per_method: dict[str, list[tuple[LoadedClip, _Measured]]] = {m: [] for m in METHODS}
        clip_out: dict[str, Any] = {}
        timeline, timeline_single, footfall = None, True, None
        for c in entries:
            key = (c.name, fps)
            if key not in cache:
                cache[key] = load_clip(c, data_root, fps=fps, manifest=manifest)
            clip = cache[key]
            measured: dict[str, _Measured] = {}
            for method in METHODS:
                perf = run_method(model, clip.motion, method)
                raw = run_method(model, clip.motion, method, max_step_factor=1e9) if without_limiter else None
                measured[method] = _measure(ctx, clip, method, perf, raw, thr)
                per_method[method].append((clip, measured[method]))
            clip_out[c.name] = {
                "files": clip.files, "ticks": clip.motion.n_frames,
                "truth": sorted({str(t) for t in measured["hybrid"].truth}),
                "methods": {m: _range_summary(ctx, ms, 0, ms.perf.n_ticks, thr) for m, ms in measured.items()},
                "segments": [{"name": s, "start": a, "stop": b,
                              "methods": {m: _range_summary(ctx, ms, a, b, thr) for m, ms in measured.items()}}
                             for a, b, s in clip.segments] if len(clip.segments) > 1 else [],
                "gesture_peaks": gesture_peaks(c.name, clip.segments, measured["hybrid"].perf.performer,
                                               {m: ms.cosines for m, ms in measured.items()}) if ctx.humanoid else {},
            }
            if timeline is None or (len(clip.segments) > 1 and timeline_single):
                timeline, timeline_single = _timeline_series(ctx, clip, measured), len(clip.segments) == 1
            if footfall is None:
                footfall = _footfall_series(ctx, clip, measured)
            say(f"  {c.name}: {clip.motion.n_frames} ticks")
        g = model.graph
        result["specs"][ctx.name] = {
            "spec": spec_label,
            "character": model.design.get("character_file", model.character.name),
            "humanoid": ctx.humanoid is not None,
            "design": {
                "motions": list(g.motion_names), "cycle_frames": g.cycle_frames.tolist(),
                "gait_speeds": {m: _f(model.facts.speed(m)) for m in model.facts.motions},
                "feet": ctx.foot_names, "body_size": _f(ctx.size),
                "footfall": {g.motion_names[m]: {"duty_factor": [_f(x, 3) for x in fp.duty_factor],
                                                 "phase_offset": [_f(x, 3) for x in fp.phase_offset]}
                             for m, fp in enumerate(ctx.footfalls)},
                "active_dofs": int(ctx.active.sum()), "mapped_dofs": int(ctx.mapped.size),
                "negligible_range_dofs": ctx.n_negligible,
                "graph_vertices": int(g.n_vertices),
            },
            "methods": {m: _aggregate(ctx, m, runs, thr) for m, runs in per_method.items()},
            "mapping_quality": model.design.get("mapping_quality"),
            "gesture_peaks": peak_summary(clip_out),
            "clips": clip_out,
            "series": {"timeline": timeline, "footfall": footfall},
        }
        result["times_s"][ctx.name] = {"train": _f(t_train, 2), "total": _f(time.perf_counter() - t0, 2)}
        say(f"  done in {time.perf_counter() - t0:.1f} s")
    result["clips"] = [{"name": c.name, "files": cache[(c.name, fps)].files if (c.name, fps) in cache else [],
                        "ticks": cache[(c.name, fps)].motion.n_frames if (c.name, fps) in cache else None}
                       for c in entries]
    result["machine"] = {"cpus": os.cpu_count(), "load_start": load_start, "load_end": _load()}
    result["table71"] = table71(result, thr)
    result["times_s"]["total"] = _f(time.perf_counter() - t_all, 2)
    if out_dir is not None:
        from .report import write_report

        write_report(result, out_dir)
    return result
