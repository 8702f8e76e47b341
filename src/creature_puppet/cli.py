"""The ``creature-puppet`` command: a thin wrapper over the library.

Every command has ``--help``. Bad input prints one line, ``creature-puppet: error: FILE: what``,
and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import __version__
from .core.errors import InputError
from .core.validate import fps_flag, height_flag, int_flag, output_flag, scale_flag, up_flag

EXIT_BAD_INPUT = 2


def _add_performer_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("BVH performer options")
    g.add_argument(
        "--joint-map",
        metavar="NAME|FILE",
        help="joint map to the 15 performer joints: a built-in name (cmu_ccbase, bandai, cgspeed, mixamo) "
        "or a TOML/JSON file {openni_joint = 'BvhJoint'}; default: detect",
    )
    g.add_argument("--scale", type=scale_flag, metavar="M_PER_UNIT", help="metres per file unit (default: detect)")
    g.add_argument("--up", type=up_flag, metavar="AXIS", help="the file's up axis: y, z, -y, ... (default: detect)")


# ---------------------------------------------------------------- info
def _info_gltf(path: Path) -> dict:
    from .io.gltf import gltf_summary

    return gltf_summary(path)


def _info_bvh(path: Path, args: argparse.Namespace) -> dict:
    from .io.bvh import bvh_to_performer, read_bvh

    bvh = read_bvh(path)
    motion, report = bvh_to_performer(bvh, joint_map=args.joint_map, scale=args.scale, up=args.up, return_report=True)
    return {
        "file": str(path),
        "kind": "bvh",
        "joints": len(bvh.names),
        "root": bvh.names[0],
        "frames": bvh.n_frames,
        "fps": round(1.0 / bvh.frame_time, 3),
        "duration_s": round(bvh.n_frames * bvh.frame_time, 3),
        "units": report["units"],
        "metres_per_unit": report["scale"],
        "up_axis": report["up"],
        "joint_map": report["joint_map"],
        "performer_joints": report["joints"],
        "standing_height_m": round(motion.standing_height(), 3),
        "upright_height_m": round(motion.upright_height(), 3),
    }


def _info_performer(path: Path) -> dict:
    from .io.performer import read_performer

    m = read_performer(path)
    return {
        "file": str(path),
        "kind": "performer",
        "joints": 15,
        "frames": m.n_frames,
        "fps": m.fps,
        "duration_s": round(m.duration_s, 3),
        "standing_height_m": round(m.standing_height(), 3),
    }


def _print_info(info: dict) -> None:
    anims = info.pop("animations", None)
    for k, v in info.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            v = "; ".join(", ".join(f"{a}={b}" for a, b in item.items() if b is not None) for item in v)
        elif isinstance(v, dict):
            v = ", ".join(f"{a}={b}" for a, b in v.items())
        print(f"{k:>18}: {v}")
    if anims is not None:
        print(f"{'animations':>18}: {len(anims)}")
        for a in anims:
            err = a["loop_rot_err_deg"]
            loop = "closed loop" if err < 1.0 else f"not closed: last key {err:.1f} deg from the first"
            print(f"{'':>18}  {a['name']:<34} {a['duration_s']:7.3f} s  {a['n_channels']:3d} channels  {loop}")


def _info_model(path: Path) -> dict:
    from .model import load_model

    m = load_model(path)
    times = m.design.get("times", {})
    return {
        "file": str(path),
        "kind": "puppet model",
        "name": m.name,
        "character": m.design.get("character_file", m.character.name),
        "joints": m.character.skeleton.n_joints,
        "dofs": m.table.n_dofs,
        "active_dofs": int(m.table.active.sum()),
        "cyclic_motions": ", ".join(f"{k} <- {v}" for k, v in m.cyclic.items()),
        "pose_mapping": type(m.mapping).__name__,
        "internal_fps": m.parameters.fps,
        "design_time_s": {k: round(v, 3) for k, v in times.items()},
        "file_size_bytes": path.stat().st_size,
    }


def cmd_info(args: argparse.Namespace) -> int:
    path = Path(args.file)
    if not path.is_file():
        raise InputError("no such file", path)
    suffix = path.suffix.lower()
    if suffix == ".puppet":
        info = _info_model(path)
    elif suffix in (".glb", ".gltf"):
        info = _info_gltf(path)
    elif suffix == ".bvh":
        info = _info_bvh(path, args)
    elif suffix in (".json", ".csv"):
        info = _info_performer(path)
    else:
        raise InputError(f"unknown file type {suffix!r} (expected .glb, .gltf, .bvh, .json, .csv or .puppet)", path)
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        _print_info(dict(info))
    return 0


# ---------------------------------------------------------------- convert
def cmd_convert(args: argparse.Namespace) -> int:
    src, dst = Path(args.input), Path(args.output)
    if not src.is_file():
        raise InputError("no such file", src)
    s_in, s_out = src.suffix.lower(), dst.suffix.lower()
    if s_in in (".glb", ".gltf"):
        if s_out != ".bvh":
            raise InputError("a glTF animation converts to .bvh", dst)
        from .io.bvh import write_bvh
        from .io.gltf import read_gltf

        fps = args.fps or 30.0
        character = read_gltf(src, fps=fps)
        if not character.animations:
            raise InputError("has no animations", src)
        anim = character.animation(args.animation) if args.animation else next(iter(character.animations.values()))
        write_bvh(dst, character.skeleton, anim)
        print(f"wrote {dst}: animation {anim.name!r}, {anim.n_frames} frames at {anim.fps:g} fps, "
              f"{character.skeleton.n_joints} joints")
        return 0
    if s_in not in (".bvh", ".json", ".csv"):
        raise InputError(f"cannot convert {s_in!r} files (expected .bvh, .json, .csv, .glb, .gltf)", src)
    if s_out not in (".json", ".csv", ".bvh"):
        raise InputError(f"cannot write {s_out!r} (expected .json, .csv or .bvh)", dst)
    from .io.performer import read_performer, write_performer

    motion = read_performer(src, fps=args.fps, joint_map=args.joint_map, scale=args.scale, up=args.up)
    write_performer(dst, motion)
    print(f"wrote {dst}: 15-joint performer, {motion.n_frames} frames at {motion.fps:g} fps, "
          f"standing height {motion.standing_height():.2f} m")
    return 0


# ---------------------------------------------------------------- run
def _write_run_outputs(model, perf, args) -> list[str]:
    from .outputs.export import write_bvh_performance, write_glb_performance, write_preview, write_report

    written = []
    write_glb_performance(args.output, model, perf)
    written.append(f"{args.output}  (the creature with the puppeted animation 'puppet' and its designed cycles)")
    if args.bvh:
        write_bvh_performance(args.bvh, model, perf)
        written.append(f"{args.bvh}  (the puppeted animation as BVH)")
    if args.report:
        write_report(args.report, model, perf)
        written.append(f"{args.report}  (per frame: class, graph vertex, DOF sources, step time)")
    if args.preview:
        n = write_preview(args.preview, model, perf)
        written.append(f"{args.preview}  (side-by-side preview, {n} frames)")
    return written


def _summary(perf) -> str:
    import numpy as np

    labels, counts = np.unique(np.array(perf.labels), return_counts=True)
    share = ", ".join(f"{lab} {c / perf.n_ticks:.0%}" for lab, c in zip(labels, counts, strict=True))
    return (f"{perf.n_ticks} frames at {perf.fps:g} fps: {share}; step median {np.median(perf.step_s) * 1e3:.3f} ms, "
            f"p99 {np.percentile(perf.step_s, 99) * 1e3:.3f} ms")


def cmd_run(args: argparse.Namespace) -> int:
    from .io.performer import read_performer
    from .model import load_model
    from .runtime import run_performance

    model = load_model(args.model)
    motion = read_performer(args.input, joint_map=args.joint_map, scale=args.scale, up=args.up)
    perf = run_performance(model, motion, performer_height_m=args.height)
    print(f"{args.input}: " + _summary(perf))
    for line in _write_run_outputs(model, perf, args):
        print(f"wrote {line}")
    return 0


# ---------------------------------------------------------------- demo
def cmd_demo(args: argparse.Namespace) -> int:
    from .demo import DEMO_SPEC, demo_performer
    from .io.performer import write_performer
    from .model import save_model
    from .runtime import run_performance
    from .train import train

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
    print("  " + _summary(perf))
    ns = argparse.Namespace(output=out / "demo_puppet.glb", bvh=out / "demo_puppet.bvh", report=out / "demo_report.json",
                            preview=out / "demo_preview.gif")
    print(f"wrote {model_path}  (the trained model)")
    print(f"wrote {perf_path}  (the performer)")
    for line in _write_run_outputs(model, perf, ns):
        print(f"wrote {line}")
    print(f"Open {ns.output} in Blender (File > Import > glTF 2.0) or any glTF viewer, or look at {ns.preview}.")
    return 0


# ---------------------------------------------------------------- inspect a model
def cmd_graph(args: argparse.Namespace) -> int:
    from .graph import graph_to_json
    from .graph.plot import plot_motion_graph
    from .model import load_model

    model = load_model(args.model)
    if model.graph is None:
        raise InputError("has no motion graph", args.model)
    if args.json:
        print(json.dumps(graph_to_json(model.graph), indent=1))
    if args.output:
        plot_motion_graph(model.graph, args.output, title=model.name)
        print(f"wrote {args.output}", file=sys.stderr if args.json else sys.stdout)
    if not args.json and not args.output:
        raise InputError("nothing to do: give -o GRAPH.png and/or --json", args.model)
    return 0


def cmd_classify(args: argparse.Namespace) -> int:
    import numpy as np

    from .classify.evaluation import classify_clip
    from .io.performer import read_performer
    from .model import load_model

    model = load_model(args.model)
    if model.classifier is None:
        raise InputError("has no motion classifier", args.model)
    motion = read_performer(args.clip, fps=model.parameters.fps, joint_map=args.joint_map, scale=args.scale, up=args.up)
    labels, proba = classify_clip(model.classifier, motion, unit_frames=model.parameters.unit_frames, return_proba=True)
    L = model.parameters.unit_frames
    classes = [str(c) for c in model.classifier.classes_]
    symbols = {c: (c[0].upper() if c != "non_cyclic" else ".") for c in classes}
    print(f"{args.clip}: {len(labels)} units of {L} frames at {model.parameters.fps:g} fps "
          f"(legend: " + ", ".join(f"{v} {k}" for k, v in symbols.items()) + ")")
    print("timeline: " + "".join(symbols[str(x)] for x in labels))
    if args.verbose:
        for k, (lab, pr) in enumerate(zip(labels, proba, strict=True)):
            t = k * L / model.parameters.fps
            print(f"  unit {k:4d}  {t:7.2f} s  {lab:<12} " + "  ".join(f"{c} {p:.2f}" for c, p in zip(classes, pr, strict=True)))
    values, counts = np.unique(labels.astype(str), return_counts=True)
    print("units per class: " + ", ".join(f"{v} {c}" for v, c in zip(values, counts, strict=True)))
    return 0


def _format_evaluation(title: str, ev) -> str:
    from .classify import NON_CYCLIC

    return "\n".join([
        title,
        ev.format(),
        f"cyclic accuracy {ev.cyclic_accuracy():.3f}  (units of the cyclic clips labelled with their motion)",
        f"non-cyclic accuracy {ev.recall(NON_CYCLIC):.3f}  (units of the non-cyclic clips labelled {NON_CYCLIC})",
    ])


def cmd_classify_eval(args: argparse.Namespace) -> int:
    from .assets import default_data_root, load_design_data
    from .classify import evaluate_classifier, heldout_clips, leave_clips_out, leave_one_subject_out
    from .config import load_spec

    data_root = Path(args.data_root) if args.data_root else default_data_root()
    if not (data_root / "MANIFEST.json").is_file():
        raise InputError("no MANIFEST.json: not the shared data folder (give --data-root)", data_root)
    groups = [g.strip() for g in args.groups.split(",") if g.strip()] if args.groups else None
    protocols = ("spec", "clips", "loso") if args.protocol == "all" else (args.protocol,)
    if groups is not None and len(protocols) != 1 or args.protocol == "spec" and groups is not None:
        raise InputError("names the folds of one protocol: give --protocol clips or loso with it", field="--groups")
    if args.folds is not None and "clips" not in protocols:
        raise InputError("applies to the clips protocol only", field="--folds")
    if args.folds is not None and (args.folds < 0 or args.folds == 1):
        raise InputError(f"expected 0 (one fold per clip) or at least 2, got {args.folds}", field="--folds")
    if args.window_stride is not None and args.window_stride < 1:
        raise InputError(f"must be a positive integer, got {args.window_stride}", field="--window-stride")
    spec = load_spec(args.spec)
    design = load_design_data(spec, data_root)
    results: dict = {}
    text = []
    if "spec" in protocols:
        labelled, _ = heldout_clips(data_root, spec)
        ev = evaluate_classifier(design, labelled, data_root=data_root)
        r = ev.report
        results["spec"] = {**ev.to_dict(), "report": {k: r[k] for k in ("n_samples", "C", "gamma_factor", "fit_time_s")}}
        text.append(_format_evaluation(
            f"protocol spec: trained on the spec's clips only ({r['n_samples']} windows, C {r['C']:g}, gamma_factor "
            f"{r['gamma_factor']:g}, fit {r['fit_time_s']:.1f} s), tested on the {len(ev.clips)} other labelled clips", ev))
    progress = None if args.json else (lambda m: print("  " + m, file=sys.stderr))
    stride = {} if args.window_stride is None else {"window_stride": args.window_stride}
    for name in ("clips", "loso"):
        if name not in protocols:
            continue
        try:
            if name == "clips":
                folds = {} if args.folds is None else {"n_folds": args.folds}
                ev = leave_clips_out(design, data_root=data_root, groups=groups, progress=progress, **folds, **stride)
            else:
                ev = leave_one_subject_out(design, data_root=data_root, groups=groups, progress=progress, **stride)
        except ValueError as e:
            raise InputError(str(e), args.spec) from None
        r = ev.report
        results[name] = {**ev.to_dict(), "report": r}
        w = max(len(f["group"]) for f in r["folds"])
        fold_lines = [f"  {f['group']:<{w}} {f['n_test_clips']:4d} clips {f['n_test_units']:5d} units  trained on "
                      f"{f['n_train_samples']:5d} windows of {f['n_train_clips']:3d} clips  fit {f['fit_time_s']:5.1f} s  "
                      f"cyclic {f['cyclic_accuracy']:.3f}  non-cyclic {f['non_cyclic_accuracy']:.3f}" for f in r["folds"]]
        t = r["tuning"]
        how = (f"C {t['C']:g}, gamma_factor {t['gamma_factor']:g} from the design's cross-validation"
               if t["tune"] == "design" else f"C and gamma cross-validated in each fold ({t['tune']})")
        what = ("clip folds: the labelled clips dealt into folds by class" if name == "clips"
                else "loso: leave one subject group out")
        text.append(_format_evaluation(
            f"protocol {what} ({len(r['folds'])} folds, {len(ev.clips)} clips; training "
            f"windows of the other clips one every {r['window_stride']} frames; {how}; {r['total_time_s']:.0f} s)", ev)
            + "\nper fold (test group):\n" + "\n".join(fold_lines))
    if args.json:
        from .io.files import plain_json

        print(json.dumps(plain_json(results), indent=1))
    else:
        print("\n\n".join(text))
    return 0


# ---------------------------------------------------------------- features
def cmd_features(args: argparse.Namespace) -> int:
    import numpy as np

    from .features.pose import PoseFeatureSpec, pose_features
    from .io.files import atomic_write
    from .io.performer import read_performer

    src = Path(args.file)
    motion = read_performer(src, fps=args.fps, joint_map=args.joint_map, scale=args.scale, up=args.up)
    spec = PoseFeatureSpec()
    X = pose_features(motion.positions, motion.fps, spec, height_m=motion.upright_height())
    families: dict[str, int] = {}
    for name in spec.names:
        fam = name.split("(")[0] if "(" in name else name.split(".")[1]
        families[fam] = families.get(fam, 0) + 1
    print(f"{src}: {motion.n_frames} frames at {motion.fps:g} fps, standing height {motion.standing_height():.2f} m")
    print(f"{X.shape[1]} features = 15 markers x {spec.marker_width}")
    for fam, n in families.items():
        print(f"  {fam:<14} {n:5d}")
    out = Path(args.output) if args.output else src.with_suffix(".features.npz")
    with atomic_write(out, "wb") as f:
        np.savez_compressed(f, X=X.astype(np.float32), names=np.array(spec.names), fps=np.array(motion.fps))
    print(f"wrote {out}: X {X.shape} float32 and the column names")
    return 0


# ---------------------------------------------------------------- design
def cmd_suggest_tags(args: argparse.Namespace) -> int:
    from .assets import load_design_data
    from .config import load_spec
    from .mapping.tags import format_tags, suggest_tags

    spec = load_spec(args.spec)
    design = load_design_data(spec, args.data_root)
    text = format_tags(suggest_tags(design, n_markers=args.markers))
    header = f"# suggested by creature-puppet suggest-tags {args.spec}: review before use\n"
    if args.output:
        from .io.files import atomic_write

        with atomic_write(args.output) as f:
            f.write(header + text)
        print(f"wrote {args.output}")
    else:
        print(header + text, end="")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from .model import save_model
    from .train import train

    out = Path(args.output) if args.output else Path(Path(args.spec).stem + ".puppet")
    model = train(args.spec, data_root=args.data_root, progress=lambda m: print(m, file=sys.stderr))
    save_model(out, model)
    times = model.design["times"]
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB) in {times['total_s']:.2f} s")
    return 0


def cmd_explain_mapping(args: argparse.Namespace) -> int:
    import fnmatch

    from .features.pose import PoseFeatureSpec
    from .model import load_model

    model = load_model(args.model)
    mapping = model.mapping
    names = PoseFeatureSpec().names
    table = model.table
    diags = getattr(mapping, "diagnostics", None)
    if not diags:
        print(f"{args.model}: pose mapping {type(mapping).__name__}; per-DOF diagnostics exist for the feature mapping only")
        return 0
    print(f"{args.model}: feature mapping, {len(diags)} of {table.n_dofs} DOFs mapped, "
          f"{mapping.A.nnz} non-zeros in A, {mapping.used_features.size} feature columns read")
    print(f"{'DOF':<28} {'feature':<44} {'sign':>4} {'beta':>6} {'E':>7} {'E_MM':>7} {'E_AO':>6} {'E_SD':>6} {'E_ST':>7}")
    for i in sorted(diags):
        if args.dof and not fnmatch.fnmatchcase(table.names[i], args.dof):
            continue
        d = diags[i]
        order = [int(k) for k in (-d.beta).argsort()]
        shown = [k for k in order if d.beta[k] > 1e-6] or order[:1]
        for r, k in enumerate(shown[: args.top]):
            label = table.names[i] if r == 0 else ""
            print(f"{label:<28} {names[d.features[k]]:<44} {'+' if d.sign[k] > 0 else '-':>4} {d.beta[k]:6.3f} "
                  f"{d.e_total[k]:7.3f} {d.e_mm[k]:7.4f} {d.e_ao[k]:6.3f} {d.e_sd[k]:6.3f} {d.e_st[k]:7.4f}")
        print(f"{'':<28} ({d.n_candidates} candidates scored, {len(d.features)} kept"
              f"{', cyclic DOF' if d.cyclic else ''})")
    return 0


# ---------------------------------------------------------------- eval
def cmd_eval(args: argparse.Namespace) -> int:
    from .evaluation import format_table71, run_evaluation, write_report

    result = run_evaluation(args.spec or None, args.clip or None, data_root=args.data_root,
                            out_dir=None, progress=lambda m: print(m, file=sys.stderr))
    if args.out:
        files = write_report(result, args.out)
        for f in files:
            print(f"wrote {f}", file=sys.stderr)
    if args.json:
        from .io.files import plain_json

        print(json.dumps(plain_json(result), indent=1, allow_nan=False))
    else:
        print(format_table71(result))
    return 0


# ---------------------------------------------------------------- bench
def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import format_bench, run_bench

    result = run_bench(args.spec, input_clip=args.input, data_root=args.data_root, repeats=args.repeat)
    print(json.dumps(result, indent=1) if args.json else format_bench(result))
    return 0


# ---------------------------------------------------------------- main
def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``creature-puppet`` command."""
    parser = argparse.ArgumentParser(
        prog="creature-puppet",
        description="Online motion puppetry: a performer's body motion drives a non-human 3-D character "
        "that keeps its own gait.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser(
        "info",
        help="describe a BVH, glTF/GLB or performer file",
        description="Describe a file: joints, frames, fps, duration; for glTF the animations with durations "
        "and whether each loops; for BVH the detected units, up axis, joint map and standing height.",
    )
    p.add_argument("file", help="a .bvh, .glb, .gltf, or performer .json/.csv file")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    _add_performer_options(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser(
        "convert",
        help="convert between BVH, 15-joint performer JSON/CSV, and glTF animation -> BVH",
        description="Convert IN to OUT by their suffixes: BVH -> 15-joint performer .json/.csv/.bvh; "
        "performer .json/.csv -> .bvh/.json/.csv; a glTF animation -> .bvh (with --animation).",
    )
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT")
    p.add_argument("--fps", type=fps_flag, help="resample to this rate (glTF: sampling rate, default 30)")
    p.add_argument("--animation", metavar="NAME", help="glTF input: the animation to convert (default: the first)")
    _add_performer_options(p)
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser(
        "features",
        help="compute the performer pose features of a clip (Table 3.1) and write them as npz",
        description="Compute the 2,805 pose features (15 markers x 187) of a performer clip, print the count "
        "per family and write the matrix with its column names to an npz file for inspection.",
    )
    p.add_argument("file", help="a performer clip: .bvh, .json or .csv")
    p.add_argument("-o", "--output", metavar="OUT.npz", help="output file (default: FILE.features.npz)")
    p.add_argument("--fps", type=fps_flag, default=30.0, help="internal rate to resample to (default 30)")
    _add_performer_options(p)
    p.set_defaults(func=cmd_features)

    def add_data_root(q: argparse.ArgumentParser) -> None:
        q.add_argument("--data-root", metavar="DIR", default=None,
                       help="folder the spec's relative paths point into (default: $CREATURE_PUPPET_DATA "
                       "or ../shared/data)")

    p = sub.add_parser(
        "suggest-tags",
        help="propose DOF tags (character joints -> performer markers) for a spec",
        description="For each joint group of the spec's character, propose the performer markers whose "
        "motion (phase-aligned correlation over the paired cyclic clips) and place (in a reared-up "
        "body frame) best match it; prints a [tags] table for the designer to review.",
    )
    p.add_argument("spec", help="puppet spec (TOML)")
    p.add_argument("-o", "--output", metavar="FILE", help="write the table to FILE instead of printing it")
    p.add_argument("--markers", type=int_flag(1, 15), default=2, help="markers per group (default 2)")
    add_data_root(p)
    p.set_defaults(func=cmd_suggest_tags)

    p = sub.add_parser(
        "train",
        help="run the design phase of a spec and write the model file",
        description="Run the design phase (pose mapping, motion classifier, motion graph) of a "
        "puppet spec and write one .puppet model file (JSON + npz in a zip, never a pickle).",
    )
    p.add_argument("spec", help="puppet spec (TOML)")
    p.add_argument("-o", "--output", metavar="NAME.puppet", help="output model (default: SPEC-name.puppet)")
    add_data_root(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser(
        "explain-mapping",
        help="print the pose mapping of a model as a table: chosen features, their E terms and beta",
        description="For every mapped DOF of a model, print the chosen performer features, the sign of "
        "their pairing, their QP weight beta and their error terms E, E_MM, E_AO, E_SD, E_ST.",
    )
    p.add_argument("model", help="a .puppet model file")
    p.add_argument("--dof", metavar="GLOB", help="only DOFs whose name matches GLOB (e.g. 'b_Head*')")
    p.add_argument("--top", type=int_flag(1, 1000), default=3, help="features shown per DOF (default 3)")
    p.set_defaults(func=cmd_explain_mapping)

    p = sub.add_parser(
        "run",
        help="puppet a recorded performance with a model and write the creature's animation",
        description="Stream a recorded performance (BVH, or a 15-joint performer .json/.csv) through the "
        "runtime frame by frame and write the creature with its puppeted animation (.glb), optionally as "
        "BVH, a per-frame JSON report and a side-by-side preview (.gif or .png).",
    )
    p.add_argument("model", help="a .puppet model file (creature-puppet train)")
    p.add_argument("input", help="the performance: .bvh, .json or .csv")
    p.add_argument("-o", "--output", required=True, type=output_flag(".glb"), metavar="OUT.glb", help="the creature with the puppeted animation")
    p.add_argument("--bvh", type=output_flag(".bvh"), metavar="OUT.bvh", help="also write the animation as BVH")
    p.add_argument("--report", type=output_flag(".json"), metavar="OUT.json", help="per frame: class, graph vertex, DOF sources, step time")
    p.add_argument("--preview", type=output_flag(".gif", ".png"), metavar="OUT.gif|OUT.png", help="side-by-side preview of performer and creature")
    p.add_argument("--height", type=height_flag, metavar="M", help="the performer's upright head height over the feet "
                   "(default: from the clip's leg length)")
    _add_performer_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "graph",
        help="draw or dump the motion graph of a model",
        description="Draw a model's motion graph as the thesis's figure 5.3 does (vertices coloured by motion, "
        "synthetic transition vertices marked, frame counts shown) and/or dump it as JSON.",
    )
    p.add_argument("model", help="a .puppet model file")
    p.add_argument("-o", "--output", metavar="GRAPH.png", help="write the figure")
    p.add_argument("--json", action="store_true", help="print the graph as JSON")
    p.set_defaults(func=cmd_graph)

    p = sub.add_parser(
        "classify",
        help="print the recognised motion of each unit of a clip as a timeline",
        description="Classify each motion unit (L frames at the internal rate) of a performer clip with a "
        "model's classifier and print the labels as a timeline.",
    )
    p.add_argument("model", help="a .puppet model file")
    p.add_argument("clip", help="a performer clip: .bvh, .json or .csv")
    p.add_argument("-v", "--verbose", action="store_true", help="one line per unit with the class probabilities")
    _add_performer_options(p)
    p.set_defaults(func=cmd_classify)

    p = sub.add_parser(
        "classify-eval",
        help="measure the motion classifier of a spec on the labelled real clips of the shared data",
        description="Train the motion classifier of a spec and print, over the non-overlapping units of the "
        "labelled clips of the shared data (MANIFEST labels: walk, run, dash -> run, gestures -> non_cyclic), "
        "the confusion matrix (rows truth, columns predicted) with recalls, the cyclic accuracy and the "
        "non-cyclic accuracy. Protocol spec: trained on the spec's clips only, tested on every other labelled "
        "clip. Protocol clips: the labelled clips (the spec's included) dealt into folds, stratified by class; "
        "each fold is tested on a classifier trained on the spec's clips and the other folds' clips (new takes "
        "of known performers). Protocol loso: leave one subject group out (CMU subjects, Bandai-Namco "
        "datasets), trained alike (new performers). Protocol all: the three, in that order.",
    )
    p.add_argument("spec", help="puppet spec (TOML)")
    p.add_argument("--protocol", choices=("spec", "clips", "loso", "all"), default="all",
                   help="evaluation protocol (default all)")
    p.add_argument("--folds", type=int_flag(0, 10_000), metavar="K",
                   help="clips: number of folds (default 10, creature_puppet.classify.evaluation.CLIP_FOLDS); "
                   "0: one fold per clip (leave one clip out, one fit per clip)")
    p.add_argument("--groups", metavar="G1,G2", help="clips or loso: test only these folds (e.g. clips-1,clips-2 "
                   "or cmu-subject-5,cmu-subject-7; default every fold)")
    p.add_argument("--window-stride", type=int_flag(1, 1_000_000), metavar="N",
                   help="clips and loso: training windows of the clips other than the spec's, one every N frames "
                   "(default 10, creature_puppet.classify.evaluation.LOSO_WINDOW_STRIDE); larger is faster")
    p.add_argument("--json", action="store_true", help="print JSON (with every clip's unit labels)")
    add_data_root(p)
    p.set_defaults(func=cmd_classify_eval)

    p = sub.add_parser(
        "eval",
        help="the thesis's Table 7.1 with measured numbers: pose-only, designed-only and hybrid",
        description="Run three methods (pose-only: every DOF from the pose mapping, as Seol et al. 2013; "
        "designed-only: the designed cycles through the graph, as Rhodin et al. 2014; hybrid: the full method) "
        "on the same real performances and characters, measure recognition, gait pattern, continuity, new "
        "poses, real time and human-to-human agreement, and print Table 7.1 with the numbers behind each Y/N.",
    )
    p.add_argument("--spec", action="append", metavar="SPEC",
                   help="a spec or .puppet model (repeatable; default: the example specs)")
    p.add_argument("--clip", action="append", metavar="CLIP",
                   help="a performer clip, relative to the data root (repeatable; default: a fixed cross-subject list)")
    p.add_argument("--out", metavar="DIR", help="write report.md, report.json and the plots to DIR")
    p.add_argument("--json", action="store_true", help="print the whole result as JSON")
    add_data_root(p)
    p.set_defaults(func=cmd_eval)

    from .bench import DEFAULT_INPUT, DEFAULT_SPEC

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

    p = sub.add_parser(
        "demo",
        help="train the embedded demo creature and puppet the demo performance (make demo)",
        description="Train the procedural demo creature from its embedded spec, run the procedural demo "
        "performance (walk, run, stand, walk with a raised arm, bend the knees) through the runtime, and write "
        "the model, the creature's animation (.glb, .bvh), the per-frame report and a preview GIF to OUT.",
    )
    p.add_argument("--out", default="out/demo", metavar="DIR", help="output folder (default: out/demo)")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``creature-puppet`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as e:
        print(f"creature-puppet: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"creature-puppet: error: {e.filename}: {e.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
