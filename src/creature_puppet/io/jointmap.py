"""Joint maps: which joint of a source skeleton (BVH, ...) stands for each of the 15 performer
joints (``conventions.PERFORMER_JOINTS``).

A :class:`JointMap` lists, per performer joint, candidate source names in order of preference.
Built-in maps (:data:`BUILTIN_JOINT_MAPS`) cover the shared data (``cmu_ccbase``: the iClone
CC_Base CMU conversion; ``bandai``: the Bandai-Namco research set), the CGSpeed/MotionBuilder CMU
release (``cgspeed``), Mixamo (``mixamo``, any ``prefix:`` namespace stripped) and our own
performer BVH files (``openni``). :func:`detect_joint_map` picks the built-in map whose joints
all exist, or else finds the joints of an unknown humanoid from name patterns and the hierarchy.
User maps are TOML or JSON files ``{head = "Head", neck = "Neck", ...}`` (:func:`load_joint_map`).

This module is pure: names, parent indices and positions in, a map out; no file formats
besides the user map file.
"""

from __future__ import annotations

import json
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.conventions import PERFORMER_JOINTS
from ..core.errors import InputError

__all__ = [
    "BUILTIN_JOINT_MAPS",
    "DETECTION_ORDER",
    "TORSO_FRACTION",
    "JointMap",
    "detect_joint_map",
    "find_humanoid_joints",
    "get_joint_map",
    "load_joint_map",
]


def _strip_namespace(name: str) -> str:
    return re.split(r"[:|]", name)[-1]


@dataclass(frozen=True, eq=False)
class JointMap:
    """Candidate source joint names for each performer joint.

    Attributes
    ----------
    name : str — e.g. ``"cmu_ccbase"``, ``"detected"``, or the user file's stem.
    candidates : dict of str -> tuple of str — for each of the 15 performer joints (keys in
        PERFORMER_JOINTS order), source joint names in order of preference.
    strip_namespace : bool — also match source names after removing a ``prefix:`` namespace.
    source : str or None — the file the map came from.
    key_lines : dict of str -> int — line of each key in that file (for error messages).
    """

    name: str
    candidates: Mapping[str, tuple[str, ...]]
    strip_namespace: bool = False
    source: str | None = None
    key_lines: Mapping[str, int] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        cands = {}
        unknown = [k for k in self.candidates if k not in PERFORMER_JOINTS]
        if unknown:
            raise InputError(
                f"joint map {self.name!r}: unknown performer joint {unknown[0]!r} (expected: {', '.join(PERFORMER_JOINTS)})",
                self.source,
                self.key_lines.get(unknown[0]),
            )
        missing = [k for k in PERFORMER_JOINTS if k not in self.candidates]
        if missing:
            raise InputError(
                f"joint map {self.name!r} does not say which joint is {', '.join(missing)}",
                self.source,
            )
        for k in PERFORMER_JOINTS:
            v = self.candidates[k]
            v = (v,) if isinstance(v, str) else tuple(v)
            if not v or not all(isinstance(x, str) and x for x in v):
                raise InputError(
                    f"{k}: expected a joint name or a list of joint names, got {self.candidates[k]!r}",
                    self.source,
                    self.key_lines.get(k),
                )
            cands[k] = v
        object.__setattr__(self, "candidates", cands)

    def find(self, names: Sequence[str]) -> tuple[dict[str, str], list[str]]:
        """The first candidate present for each performer joint.

        Returns
        -------
        found : dict of performer joint -> source name
        missing : list of performer joints with no candidate in ``names``
        """
        exact = set(names)
        stripped: dict[str, str] = {}
        if self.strip_namespace:
            for n in names:
                stripped.setdefault(_strip_namespace(n), n)
        found, missing = {}, []
        for k in PERFORMER_JOINTS:
            for c in self.candidates[k]:
                if c in exact:
                    found[k] = c
                    break
                if self.strip_namespace and _strip_namespace(c) in stripped:
                    found[k] = stripped[_strip_namespace(c)]
                    break
            else:
                missing.append(k)
        return found, missing

    def matches(self, names: Sequence[str]) -> bool:
        """Whether every performer joint has a candidate in ``names``."""
        return not self.find(names)[1]

    def resolve(self, names: Sequence[str]) -> dict[str, str]:
        """Performer joint -> source joint name; InputError naming what is missing."""
        found, missing = self.find(names)
        if missing:
            detail = "; ".join(f"{k}: none of {', '.join(self.candidates[k])}" for k in missing)
            raise InputError(
                f"joint map {self.name!r}: the skeleton has no joint for {', '.join(missing)} ({detail})",
                self.source,
                self.key_lines.get(missing[0]),
            )
        return found

    def indices(self, names: Sequence[str]) -> np.ndarray:
        """Source joint index of each performer joint, shape (15,), int64, PERFORMER_JOINTS order."""
        found = self.resolve(names)
        pos = {n: i for i, n in enumerate(names)}
        return np.array([pos[found[k]] for k in PERFORMER_JOINTS], dtype=np.int64)


def _make(
    name: str,
    middle: dict[str, Sequence[str]],
    left: dict[str, Sequence[str]],
    lr: tuple[str, str],
    *,
    strip: bool = False,
) -> JointMap:
    """Build a map from middle joints and left-side templates (``{}`` replaced by the side word)."""
    c: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in middle.items()}
    for part, templates in left.items():
        c[f"l_{part}"] = tuple(t.format(lr[0]) for t in templates)
        c[f"r_{part}"] = tuple(t.format(lr[1]) for t in templates)
    return JointMap(name=name, candidates={k: c[k] for k in PERFORMER_JOINTS}, strip_namespace=strip)


#: The built-in joint maps by name.
BUILTIN_JOINT_MAPS: dict[str, JointMap] = {
    "cmu_ccbase": _make(
        "cmu_ccbase",
        {
            "head": ["CC_Base_Head"],
            "neck": ["CC_Base_NeckTwist01"],
            "torso": ["CC_Base_Spine01", "CC_Base_Waist"],
        },
        {
            "shoulder": ["CC_Base_{}_Upperarm"],
            "elbow": ["CC_Base_{}_Forearm"],
            "hand": ["CC_Base_{}_Hand"],
            "hip": ["CC_Base_{}_Thigh"],
            "knee": ["CC_Base_{}_Calf"],
            "foot": ["CC_Base_{}_Foot"],
        },
        ("L", "R"),
    ),
    "bandai": _make(
        "bandai",
        {"head": ["Head"], "neck": ["Neck"], "torso": ["Spine", "Chest"]},
        {
            "shoulder": ["UpperArm_{}"],
            "elbow": ["LowerArm_{}"],
            "hand": ["Hand_{}"],
            "hip": ["UpperLeg_{}"],
            "knee": ["LowerLeg_{}"],
            "foot": ["Foot_{}"],
        },
        ("L", "R"),
    ),
    "openni": JointMap(name="openni", candidates={k: (k,) for k in PERFORMER_JOINTS}),
    "cgspeed": _make(
        "cgspeed",
        {"head": ["Head"], "neck": ["Neck"], "torso": ["Spine", "Spine1", "Chest"]},
        {
            "shoulder": ["{}Arm", "{}Shoulder"],
            "elbow": ["{}ForeArm", "{}Elbow"],
            "hand": ["{}Hand", "{}Wrist"],
            "hip": ["{}UpLeg", "{}Hip"],
            "knee": ["{}Leg", "{}Knee"],
            "foot": ["{}Foot", "{}Ankle"],
        },
        ("Left", "Right"),
    ),
    "mixamo": _make(
        "mixamo",
        {
            "head": ["mixamorig:Head"],
            "neck": ["mixamorig:Neck"],
            "torso": ["mixamorig:Spine1", "mixamorig:Spine"],
        },
        {
            "shoulder": ["mixamorig:{}Arm"],
            "elbow": ["mixamorig:{}ForeArm"],
            "hand": ["mixamorig:{}Hand"],
            "hip": ["mixamorig:{}UpLeg"],
            "knee": ["mixamorig:{}Leg"],
            "foot": ["mixamorig:{}Foot"],
        },
        ("Left", "Right"),
        strip=True,
    ),
}

#: The order in which :func:`detect_joint_map` tries the built-in maps (``mixamo`` moves before
#: ``cgspeed`` when a name carries a ``prefix:`` namespace, since both name the same joints).
DETECTION_ORDER: tuple[str, ...] = ("cmu_ccbase", "bandai", "openni", "cgspeed", "mixamo")

_PERFORMER_SET = frozenset(PERFORMER_JOINTS)

#: Where the performer's torso joint sits between the hip centre (0) and the neck (1): Kinect v1
#: puts its Spine joint at 0.29 (median of the shared MSRC-12 recording); the suggested CC_Base
#: (Spine01, 0.25) and Bandai (Spine, 0.41) joints bracket it. :func:`find_humanoid_joints`
#: takes the spine joint nearest this point.
TORSO_FRACTION: float = 0.3


def _line_of_key(text: str, key: str) -> int | None:
    pat = re.compile(r'^\s*["\']?' + re.escape(key) + r'["\']?\s*[=:]')
    for ln, line in enumerate(text.splitlines(), 1):
        if pat.search(line):
            return ln
    return None


def load_joint_map(path: str | os.PathLike) -> JointMap:
    """Read a user joint map: a TOML or JSON table ``performer joint -> source joint name``.

    A value may also be a list of candidate names (first present wins). All 15 performer joints
    (``head, neck, torso, l_shoulder, ...``) must be given; any other key is an error.

    Raises
    ------
    InputError
        Naming the file, and the line and key, for syntax errors, unknown or missing keys and
        values that are not names.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as err:
        raise InputError(f"cannot read the joint map: {err.strerror or err}", path) from None
    suffix = path.suffix.lower()
    if suffix == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            m = re.search(r"line (\d+)", str(err))
            raise InputError(f"not valid TOML: {err}", path, int(m.group(1)) if m else None) from None
    elif suffix == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise InputError(f"not valid JSON: {err.msg}", path, err.lineno) from None
    else:
        raise InputError("a joint map file must end in .toml or .json", path)
    if not isinstance(data, dict):
        raise InputError("a joint map must be a table of performer joint = source joint name", path)
    lines = {str(k): ln for k in data if (ln := _line_of_key(text, str(k))) is not None}
    for k, v in data.items():
        if k not in _PERFORMER_SET:
            raise InputError(
                f"unknown performer joint {k!r} (expected: {', '.join(PERFORMER_JOINTS)})",
                path,
                lines.get(k),
                field=k,
            )
        ok = (isinstance(v, str) and v) or (
            isinstance(v, list) and v and all(isinstance(x, str) and x for x in v)
        )
        if not ok:
            raise InputError(
                f"expected a joint name or a list of names, got {v!r}", path, lines.get(k), field=k
            )
    missing = [k for k in PERFORMER_JOINTS if k not in data]
    if missing:
        raise InputError(f"missing performer joint(s): {', '.join(missing)}", path)
    return JointMap(
        name=path.stem,
        candidates={k: data[k] for k in PERFORMER_JOINTS},
        source=str(path),
        key_lines=lines,
    )


def get_joint_map(spec: JointMap | Mapping | str | os.PathLike) -> JointMap:
    """A joint map from a JointMap, a mapping ``performer joint -> name(s)``, a built-in map's
    name (:data:`BUILTIN_JOINT_MAPS`) or a .toml/.json file path."""
    if isinstance(spec, JointMap):
        return spec
    if isinstance(spec, Mapping):
        return JointMap(name="custom", candidates=dict(spec))
    if isinstance(spec, str) and spec in BUILTIN_JOINT_MAPS:
        return BUILTIN_JOINT_MAPS[spec]
    p = Path(spec)
    if p.suffix.lower() in (".toml", ".json") or p.exists():
        return load_joint_map(p)
    raise InputError(
        f"unknown joint map {str(spec)!r}: built-in maps are {', '.join(BUILTIN_JOINT_MAPS)}, "
        "or give a .toml / .json file"
    )


# --------------------------------------------------------------------------------------------
# detection


def detect_joint_map(
    names: Sequence[str], parents: np.ndarray, rest_positions: np.ndarray | None = None
) -> tuple[JointMap, str]:
    """The joint map for a skeleton: a built-in map whose joints all exist, else one found by
    :func:`find_humanoid_joints`.

    Parameters
    ----------
    names : sequence of str, length n_joints
    parents : ndarray of shape (n_joints,), int — -1 for roots, parents first.
    rest_positions : ndarray of shape (n_joints, 3), optional
        World positions of one representative pose (any units and axes; a standing frame is
        best, BVH zero poses are often not humanoid). Used to choose the torso joint, to tell
        left from right when names do not, and to check the sides.

    Returns
    -------
    joint_map : JointMap
    description : str — one line saying which map was chosen and why (for the command line).

    Raises
    ------
    InputError
        When no humanoid is found; the message lists what is missing.
    """
    names = list(names)
    parents = np.asarray(parents, dtype=np.int64)
    order = list(DETECTION_ORDER)
    if any(":" in n for n in names):
        order.remove("mixamo")
        order.insert(order.index("cgspeed"), "mixamo")
    misses = []
    for key in order:
        jm = BUILTIN_JOINT_MAPS[key]
        found, missing = jm.find(names)
        if not missing:
            text = f"joint map {key!r} (built-in; all 15 joints found): " + ", ".join(
                f"{k}={found[k]}" for k in PERFORMER_JOINTS
            )
            if rest_positions is not None:
                idx = np.array([names.index(found[k]) for k in PERFORMER_JOINTS])
                note = _side_check(parents, np.asarray(rest_positions, dtype=float), idx)
                if note:
                    text += "; " + note
            return jm, text
        misses.append(f"{key}: no {missing[0]}" + (f" (+{len(missing) - 1})" if len(missing) > 1 else ""))
    found_idx, notes = find_humanoid_joints(names, parents, rest_positions)
    jm = JointMap(name="detected", candidates={k: (names[found_idx[k]],) for k in PERFORMER_JOINTS})
    text = (
        f"no built-in joint map fits ({'; '.join(misses)}); found the joints from names and the hierarchy: "
        + ", ".join(f"{k}={names[found_idx[k]]}" for k in PERFORMER_JOINTS)
    )
    if notes:
        text += "; " + "; ".join(notes)
    return jm, text


# --- name analysis for unknown humanoids

_WORDS = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")
_LEFT = {"left", "l", "lft"}
_RIGHT = {"right", "r", "rt", "rgt"}
_AUX = {
    "twist",
    "roll",
    "share",
    "helper",
    "adj",
    "aux",
    "corrective",
    "nub",
    "end",
    "dummy",
    "null",
    "ik",
    "pole",
    "target",
}
# (class, substrings of the side-free lower-case name) in order: the first class that matches wins
_CLASSES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("clavicle", ("clavicle", "collar", "clav", "scapula")),
    ("head", ("head", "skull")),
    ("neck", ("neck",)),
    ("spine", ("spine", "chest", "torso", "waist", "abdomen", "abdom", "belly", "thorax", "trunk", "back")),
    ("toe", ("toe", "ball")),
    ("finger", ("thumb", "index", "middle", "ring", "pinky", "pinkie", "finger", "carpal")),
    ("elbow", ("forearm", "lowerarm", "elbow", "radius", "ulna")),
    ("shoulder", ("upperarm", "uparm", "shoulder", "shldr", "humerus", "arm")),
    ("hand", ("wrist", "hand", "palm")),
    ("hip", ("thigh", "upleg", "upperleg", "femur", "hip")),
    ("knee", ("calf", "knee", "shin", "lowerleg", "tibia", "leg")),
    ("foot", ("ankle", "foot")),
)


def _analyse(name: str) -> tuple[str | None, str | None, bool]:
    """(side "l"/"r"/None, class or None, auxiliary bone?) of a joint name."""
    words = [w.lower() for w in _WORDS.findall(_strip_namespace(name))]
    side = set()
    rest = []
    for w in words:
        if w in _LEFT:
            side.add("l")
        elif w in _RIGHT:
            side.add("r")
        elif w.startswith("left") and len(w) > 4:
            side.add("l")
            rest.append(w[4:])
        elif w.startswith("right") and len(w) > 5:
            side.add("r")
            rest.append(w[5:])
        else:
            rest.append(w)
    s = side.pop() if len(side) == 1 else None
    core = "".join(rest)
    cls = next((c for c, pats in _CLASSES if any(p in core for p in pats)), None)
    aux = any(w in _AUX for w in rest) or any(a in core for a in ("twist", "share", "roll"))
    return s, cls, aux


def find_humanoid_joints(
    names: Sequence[str], parents: np.ndarray, rest_positions: np.ndarray | None = None
) -> tuple[dict[str, int], list[str]]:
    """Find the 15 performer joints of an unknown humanoid skeleton.

    Names are split into words (``CC_Base_L_Thigh``, ``LeftUpLeg``, ``thigh.L``, ``lShldr``,
    ``mixamorig:LeftArm``); a word ``left``/``l`` or ``right``/``r`` (or a ``left``/``right``
    prefix) gives the side, the rest a body part (thigh/upleg/hip, calf/knee/shin/leg, foot/ankle,
    upperarm/arm/shoulder, forearm/lowerarm/elbow, hand/wrist, head, neck, spine/chest/torso...;
    twist, roll and share bones are used only when nothing else fits). The hierarchy then decides:
    a foot is the shallowest foot joint below a knee joint below a hip joint of the same side; the
    knee is the shallowest knee joint above the foot, the hip the deepest hip joint above the knee
    (so CGSpeed's ``LHipJoint`` and ``LeftShoulder`` collar bones lose to ``LeftUpLeg`` and
    ``LeftArm``); arms likewise (hand, elbow, shoulder); the head is the shallowest head joint
    below a neck joint, the neck the shallowest neck joint above it, and the torso the spine joint
    above the neck nearest the point :data:`TORSO_FRACTION` of the way from the hip centre to the
    neck in ``rest_positions`` (the middle spine joint without positions).

    When names carry no side, two unsided chains are told apart by position: the left one lies
    towards ``up x forward``, with forward from the feet to the toes (or +Z, a rest pose facing
    +Z as in the package conventions, when there are no toes).

    Returns
    -------
    joints : dict of performer joint -> joint index
    notes : list of str — how sides were decided and any warning.

    Raises
    ------
    InputError
        Listing the performer joints that were not found.
    """
    names = list(names)
    parents = np.asarray(parents, dtype=np.int64)
    n = len(names)
    info = [_analyse(nm) for nm in names]
    depth = np.zeros(n, dtype=np.int64)
    for j in range(n):
        depth[j] = 0 if parents[j] < 0 else depth[parents[j]] + 1

    def ancestors(j: int) -> list[int]:
        out = []
        p = int(parents[j])
        while p >= 0:
            out.append(p)
            p = int(parents[p])
        return out

    def of(cls: str, side: str | None, among=None) -> list[int]:
        pool = range(n) if among is None else among
        return [j for j in pool if info[j][1] == cls and info[j][0] == side]

    def pick(cands: list[int], shallow: bool) -> int | None:
        if not cands:
            return None
        return min(cands, key=lambda j: (info[j][2], depth[j] if shallow else -depth[j], j))

    def chain(side: str | None, end: str, mid: str, top: str) -> list[tuple[int, int, int]]:
        out = []
        for e in sorted(of(end, side), key=lambda j: (info[j][2], depth[j], j)):
            m = pick(of(mid, side, ancestors(e)), shallow=True)
            if m is None:
                continue
            t = pick(of(top, side, ancestors(m)), shallow=False)
            if t is None:
                continue
            out.append((t, m, e))
        # keep one chain per top joint (the first found: shallowest end)
        seen, uniq = set(), []
        for c in out:
            if c[0] not in seen and not (set(c) & {x for u in uniq for x in u}):
                seen.add(c[0])
                uniq.append(c)
        return uniq

    found: dict[str, int] = {}
    notes: list[str] = []
    limbs = (("leg", "foot", "knee", "hip"), ("arm", "hand", "elbow", "shoulder"))
    unsided: dict[str, list[tuple[int, int, int]]] = {}
    for limb, end, mid, top in limbs:
        for s in ("l", "r"):
            c = chain(s, end, mid, top)
            if c:
                found[f"{s}_{top}"], found[f"{s}_{mid}"], found[f"{s}_{end}"] = c[0]
        if f"l_{top}" not in found and f"r_{top}" not in found:
            unsided[limb] = chain(None, end, mid, top)
    heads = [h for h in of("head", None) if of("neck", None, ancestors(h))]
    head = pick(heads, shallow=True)
    if head is not None:
        found["head"] = head
        found["neck"] = min(of("neck", None, ancestors(head)), key=lambda j: (depth[j], j))

    pos = None if rest_positions is None else np.asarray(rest_positions, dtype=float)
    if pos is not None and pos.shape != (n, 3):
        raise ValueError(f"rest_positions: expected shape ({n}, 3), got {pos.shape}")

    def frame_dirs(feet: list[int]) -> tuple[np.ndarray, np.ndarray] | None:
        if pos is None or "head" not in found or not feet:
            return None
        up = pos[found["head"]] - pos[feet].mean(axis=0)
        up /= max(np.linalg.norm(up), 1e-12)
        toes = [c for f in feet for c in np.flatnonzero(parents == f)]
        fwd = pos[toes].mean(axis=0) - pos[feet].mean(axis=0) if toes else np.array([0.0, 0.0, 1.0])
        fwd = fwd - np.dot(fwd, up) * up
        if np.linalg.norm(fwd) < 1e-9 * max(float(np.linalg.norm(pos[found["head"]] - pos[feet[0]])), 1e-12):
            # up is +-Z: a Z-up rest pose faces -Y (Blender's convention)
            fwd = np.array([0.0, -1.0, 0.0])
            fwd = fwd - np.dot(fwd, up) * up
        fwd /= max(np.linalg.norm(fwd), 1e-12)
        return up, fwd

    feet_now = [found[k] for k in ("l_foot", "r_foot") if k in found] or [
        c[2] for c in unsided.get("leg", [])
    ]
    dirs = frame_dirs(feet_now)
    for limb, end, mid, top in limbs:
        cands = unsided.get(limb, [])
        if len(cands) >= 2 and dirs is not None:
            up, fwd = dirs
            left = np.cross(up, fwd)
            a, b = cands[0], cands[1]
            la = float(np.dot(pos[list(a)].mean(axis=0) - pos[list(b)].mean(axis=0), left))
            lch, rch = (a, b) if la > 0 else (b, a)
            found[f"l_{top}"], found[f"l_{mid}"], found[f"l_{end}"] = lch
            found[f"r_{top}"], found[f"r_{mid}"], found[f"r_{end}"] = rch
            notes.append(f"{limb} sides told by position (names carry no side)")

    if "neck" in found and "l_hip" in found and "r_hip" in found:
        spine = [a for a in ancestors(found["neck"]) if info[a][1] == "spine" and info[a][0] is None]
        if not spine:
            hips_anc = set(ancestors(found["l_hip"])) & set(ancestors(found["r_hip"]))
            spine = [a for a in ancestors(found["neck"]) if a in hips_anc] or ancestors(found["neck"])
        if spine:
            if pos is not None:
                hip_c = 0.5 * (pos[found["l_hip"]] + pos[found["r_hip"]])
                mid_pt = hip_c + TORSO_FRACTION * (pos[found["neck"]] - hip_c)
                found["torso"] = min(spine, key=lambda j: (float(np.linalg.norm(pos[j] - mid_pt)), j))
            else:
                ordered = sorted(spine, key=lambda j: depth[j])
                found["torso"] = ordered[len(ordered) // 2]
    missing = [k for k in PERFORMER_JOINTS if k not in found]
    if missing:
        raise InputError(
            f"could not find the performer joints {', '.join(missing)} in this skeleton "
            "(no built-in joint map fits and the names are not recognised): give a joint map file"
        )
    if pos is not None:
        note = _side_check(parents, pos, np.array([found[k] for k in PERFORMER_JOINTS]))
        if note:
            notes.append(note)
    return found, notes


def _side_check(parents: np.ndarray, pos: np.ndarray, idx: np.ndarray) -> str:
    """A warning when the joints mapped to the left lie on the body's right (mirrored data), judged
    with forward = feet -> toes; empty when fine or when it cannot be judged."""
    k = {name: i for i, name in enumerate(PERFORMER_JOINTS)}
    p = pos[idx]
    feet = [int(idx[k["l_foot"]]), int(idx[k["r_foot"]])]
    toes = [int(c) for f in feet for c in np.flatnonzero(parents == f)]
    if not toes:
        return ""
    up = p[k["head"]] - 0.5 * (p[k["l_foot"]] + p[k["r_foot"]])
    up /= max(np.linalg.norm(up), 1e-12)
    fwd = pos[toes].mean(axis=0) - pos[feet].mean(axis=0)
    fwd -= np.dot(fwd, up) * up
    if np.linalg.norm(fwd) < 1e-6 * max(np.linalg.norm(p[k["head"]] - p[k["l_foot"]]), 1e-12):
        return ""
    left = np.cross(up, fwd / np.linalg.norm(fwd))
    # hips and shoulders: the joints that stay lateral whatever the limbs do
    lat = p[k["l_hip"]] + p[k["l_shoulder"]] - p[k["r_hip"]] - p[k["r_shoulder"]]
    side = float(np.dot(lat, left))
    if side < 0:
        return "WARNING: the joints mapped to the left lie on the body's right (judged from the toes): mirrored data or a wrong map?"
    return ""
