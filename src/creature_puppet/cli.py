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

EXIT_BAD_INPUT = 2


def _add_performer_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("BVH performer options")
    g.add_argument(
        "--joint-map",
        metavar="NAME|FILE",
        help="joint map to the 15 performer joints: a built-in name (cmu_ccbase, bandai, cgspeed, mixamo) "
        "or a TOML/JSON file {openni_joint = 'BvhJoint'}; default: detect",
    )
    g.add_argument("--scale", type=float, metavar="M_PER_UNIT", help="metres per file unit (default: detect)")
    g.add_argument("--up", metavar="AXIS", help="the file's up axis: y, z, -y, ... (default: detect)")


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
        "standing_height_m": round(motion.standing_height(), 3),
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
        print(f"{k:>18}: {v}")
    if anims is not None:
        print(f"{'animations':>18}: {len(anims)}")
        for a in anims:
            loop = "closed loop" if a["loop_rot_err_deg"] < 1.0 else f"open ({a['loop_rot_err_deg']:.1f} deg first->last)"
            print(f"{'':>18}  {a['name']:<32} {a['duration_s']:7.3f} s  {a['channels']:3d} channels  {loop}")


def cmd_info(args: argparse.Namespace) -> int:
    path = Path(args.file)
    if not path.is_file():
        raise InputError("no such file", path)
    suffix = path.suffix.lower()
    if suffix in (".glb", ".gltf"):
        info = _info_gltf(path)
    elif suffix == ".bvh":
        info = _info_bvh(path, args)
    elif suffix in (".json", ".csv"):
        info = _info_performer(path)
    else:
        raise InputError(f"unknown file type {suffix!r} (expected .glb, .gltf, .bvh, .json or .csv)", path)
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


# ---------------------------------------------------------------- demo
def cmd_demo(args: argparse.Namespace) -> int:
    from .demo import demo_character, demo_performer
    from .io.gltf import write_glb
    from .io.performer import write_performer

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    character = demo_character(fps=30.0)
    performer = demo_performer(fps=30.0)
    glb = out / "demo_creature.glb"
    write_glb(glb, character)
    perf = out / "demo_performer.json"
    write_performer(perf, performer)
    bvh = out / "demo_performer.bvh"
    write_performer(bvh, performer)
    print(f"demo creature: {character.skeleton.n_joints} joints, "
          f"{sum(m.n_vertices for m in character.meshes)} vertices, animations: "
          + ", ".join(f"{a.name} ({a.duration_s:.2f} s)" for a in character.animations.values()))
    print(f"demo performer: {performer.n_frames} frames at {performer.fps:g} fps "
          f"({', '.join(dict.fromkeys(performer.labels or ()))})")
    print(f"wrote {glb}")
    print(f"wrote {perf}")
    print(f"wrote {bvh}")
    print(f"open {glb} in Blender (File > Import > glTF 2.0) or any glTF viewer to see the creature's cycles.")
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
    p.add_argument("--fps", type=float, help="resample to this rate (glTF: sampling rate, default 30)")
    p.add_argument("--animation", metavar="NAME", help="glTF input: the animation to convert (default: the first)")
    _add_performer_options(p)
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser(
        "demo",
        help="write the embedded demo creature and performer",
        description="Generate the procedural demo creature (skinned, with walk, gallop and range-of-motion "
        "animations) and the procedural performer, and write them to OUT.",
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
