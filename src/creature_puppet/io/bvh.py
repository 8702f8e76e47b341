"""BVH (Biovision hierarchy) files: a numpy reader and writer, conversion to metres and Y up,
and reduction to the performer's 15 joints.

How a file is read
------------------
* A joint's rotation is the product of its rotation channels in the order they are listed,
  intrinsic: ``CHANNELS 3 Zrotation Yrotation Xrotation`` gives ``Rz(a) Ry(b) Rx(c)``
  (:func:`creature_puppet.core.quat.from_euler` with order ``"zyx"``). Any order, any subset.
* A **root** joint's position channels are added to its OFFSET (the Biovision rule; the iClone
  CMU files rely on it: ``OFFSET 0 105 0`` plus channel values near 0 put the ankles 6 cm above
  the floor, replacing would put them 1 m below it). Blender's importer replaces instead, so
  :func:`write_bvh` writes root OFFSETs as zero by default, which both rules read alike.
* A **non-root** joint's position channels replace its OFFSET component by component (the
  Bandai files carry 6 channels on every joint, whose position values equal the OFFSET to
  1e-5 cm; Blender does the same); a component without a channel keeps the OFFSET.
* End Sites are kept (:attr:`BvhFile.end_site_parents`, :attr:`BvhFile.end_site_offsets`), so
  read -> :func:`write_bvh` -> read is lossless.
* Malformed files raise :class:`~creature_puppet.core.errors.InputError` naming the file and line.

Units and up axis
-----------------
:meth:`BvhFile.conversion` finds how file coordinates become metres, Y up, unless ``scale=``
(metres per file unit) and ``up=`` (the file's up axis: ``"y"``, ``"z"``, ``"-z"``, ...) are given.
The unit is the one of :data:`UNIT_FACTORS` that gives the humanoid a human size (the bone chain
foot-knee-hip-torso-neck-head, see :data:`HUMAN_CHAIN_M`); the up axis is the world axis along
which the head lies above the feet in forward kinematics. The conversion rotates the whole
skeleton (offsets, every local rotation by conjugation, root translations), so the converted rest
pose is Y up too.

Reduction to the performer
--------------------------
:func:`bvh_to_performer` picks the joints with a joint map (:mod:`creature_puppet.io.jointmap`)
and returns world positions of the 15 joints in metres, Y up, grounded.
:func:`performer_to_bvh` goes the other way: a rotational 15-joint skeleton that reproduces the
positions.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Literal, overload

import numpy as np

from ..core import quat
from ..core.conventions import PERFORMER_INDEX, PERFORMER_JOINTS, PERFORMER_PARENTS
from ..core.errors import InputError
from ..core.motion import PerformerMotion, SkeletalAnimation
from ..core.skeleton import Skeleton, forward_kinematics
from .files import write_text_atomic
from .jointmap import JointMap, detect_joint_map, get_joint_map

__all__ = [
    "CHANNEL_NAMES",
    "HUMAN_CHAIN_M",
    "PERFORMER_BVH_ORDER",
    "UNIT_FACTORS",
    "UP_AXES",
    "BvhConversion",
    "BvhFile",
    "PerformerPlan",
    "bvh_to_performer",
    "parse_bvh",
    "performer_to_bvh",
    "plan_performer",
    "read_bvh",
    "write_bvh",
    "write_performer_bvh",
]

#: The channel names a BVH file may use (matched case-insensitively).
CHANNEL_NAMES: tuple[str, ...] = (
    "Xposition",
    "Yposition",
    "Zposition",
    "Xrotation",
    "Yrotation",
    "Zrotation",
)
_CHANNEL_BY_LOWER = {c.lower(): c for c in CHANNEL_NAMES}

#: Plausible file units, metres per unit. ``cmu_asf`` is the CMU ASF/AMC length unit
#: (``:units length 0.45``: 1/0.45 inch), kept by some CMU BVH conversions.
UNIT_FACTORS: dict[str, float] = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "inch": 0.0254,
    "cmu_asf": 0.0254 / 0.45,
}

#: Unit detection picks the unit whose humanoid bone chain (foot-knee-hip, hip-torso, torso-neck,
#: neck-head; mean of both sides) is nearest, by ratio, to this length in metres. It is the
#: geometric middle of the plausible range 0.7-2.0 m (children to tall adults; the shared CMU
#: rig measures 1.65 m, the Bandai rig 1.31 m), so centimetres and inches (a factor 2.54 apart)
#: are told apart for any human.
HUMAN_CHAIN_M: float = 1.2

_UP_ROTATIONS: dict[str, tuple[tuple[float, float, float], float]] = {
    # file up axis -> (axis, angle) of the rotation taking it to +Y (a proper rotation, so a
    # right-handed file stays right-handed; Z up with -Y forward becomes Y up with +Z forward)
    "y": ((1.0, 0.0, 0.0), 0.0),
    "-y": ((0.0, 0.0, 1.0), math.pi),
    "z": ((1.0, 0.0, 0.0), -math.pi / 2),
    "-z": ((1.0, 0.0, 0.0), math.pi / 2),
    "x": ((0.0, 0.0, 1.0), math.pi / 2),
    "-x": ((0.0, 0.0, 1.0), -math.pi / 2),
}
#: The up axes ``up=`` accepts (a leading ``+`` is allowed).
UP_AXES: tuple[str, ...] = tuple(_UP_ROTATIONS)


def _normalise_up(up: str) -> str:
    key = str(up).strip().lower().lstrip("+")
    if key not in _UP_ROTATIONS:
        raise ValueError(f"up: expected one of {', '.join(UP_AXES)} (optionally with '+'), got {up!r}")
    return key


# --------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True, eq=False)
class BvhFile:
    """The raw content of a BVH file, in file units and file axes.

    Attributes
    ----------
    path : str
        Where it was read from (used in error messages).
    names : tuple of str, length n_joints
        Joint names in file (depth-first) order.
    parents : ndarray of shape (n_joints,), int64
        Parent index, -1 for a ROOT; parents come first.
    offsets : ndarray of shape (n_joints, 3), float
        OFFSET of every joint, file units.
    channels : tuple of tuple of str, length n_joints
        The CHANNELS of every joint, canonical spelling (``"Zrotation"``...), in file order.
    end_site_parents : ndarray of shape (n_end_sites,), int64
        The joint each End Site belongs to.
    end_site_offsets : ndarray of shape (n_end_sites, 3), float
        OFFSET of every End Site, file units.
    frame_time : float
        Seconds per frame (``Frame Time:``).
    values : ndarray of shape (n_frames, n_channels), float
        The motion rows: positions in file units, rotations in degrees.
    joint_lines : ndarray of shape (n_joints,), int64
        Line (1-based) of each joint's ROOT/JOINT keyword.
    """

    path: str
    names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    end_site_parents: np.ndarray
    end_site_offsets: np.ndarray
    frame_time: float
    values: np.ndarray
    joint_lines: np.ndarray

    @property
    def n_joints(self) -> int:
        """Number of joints (End Sites excluded)."""
        return len(self.names)

    @property
    def n_frames(self) -> int:
        """Number of motion rows."""
        return int(self.values.shape[0])

    @property
    def n_channels(self) -> int:
        """Total number of channels (columns of :attr:`values`)."""
        return int(self.values.shape[1])

    @property
    def fps(self) -> float:
        """Frames per second, ``1 / frame_time``."""
        return 1.0 / self.frame_time

    @property
    def name(self) -> str:
        """The file name without its extension."""
        return Path(self.path).stem

    @cached_property
    def channel_starts(self) -> np.ndarray:
        """Column of each joint's first channel in :attr:`values`, shape (n_joints,), int64."""
        counts = np.array([len(c) for c in self.channels], dtype=np.int64)
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)

    @property
    def rotation_orders(self) -> tuple[str, ...]:
        """Per joint, the axis letters of its rotation channels in file order (``"zyx"``; ``""``
        for a joint without rotation channels)."""
        return tuple("".join(c[0].lower() for c in ch if c.endswith("rotation")) for ch in self.channels)

    def index(self, name: str) -> int:
        """Index of joint ``name``; InputError naming the file if absent."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InputError(f"no joint named {name!r}", self.path) from None

    @cached_property
    def _local(self) -> tuple[np.ndarray, np.ndarray]:
        n_frames, n_joints = self.n_frames, self.n_joints
        lt = np.broadcast_to(self.offsets, (n_frames, n_joints, 3)).copy()
        lr = quat.identity((n_frames, n_joints))
        starts = self.channel_starts
        groups: dict[str, tuple[list[int], list[list[int]]]] = {}
        pos_joint, pos_axis, pos_col = [], [], []
        for j, chans in enumerate(self.channels):
            rot_cols, order = [], ""
            for k, c in enumerate(chans):
                if c.endswith("rotation"):
                    rot_cols.append(int(starts[j]) + k)
                    order += c[0].lower()
                else:
                    pos_joint.append(j)
                    pos_axis.append("XYZ".index(c[0]))
                    pos_col.append(int(starts[j]) + k)
            if order:
                js, cols = groups.setdefault(order, ([], []))
                js.append(j)
                cols.append(rot_cols)
        for order, (js, cols) in groups.items():
            angles = np.radians(self.values[:, np.array(cols, dtype=np.int64)])  # (F, k, len(order))
            lr[:, np.array(js, dtype=np.int64)] = quat.from_euler(angles, order)
        if pos_joint:
            pj = np.array(pos_joint, dtype=np.int64)
            pa = np.array(pos_axis, dtype=np.int64)
            base = np.where(self.parents[pj] < 0, self.offsets[pj, pa], 0.0)
            lt[:, pj, pa] = self.values[:, np.array(pos_col, dtype=np.int64)] + base
        lr.setflags(write=False)
        lt.setflags(write=False)
        return lr, lt

    def local_transforms(self) -> tuple[np.ndarray, np.ndarray]:
        """Local rotations and translations of every joint, in file units and axes.

        Returns
        -------
        local_rotations : ndarray of shape (n_frames, n_joints, 4), wxyz (read-only)
        local_translations : ndarray of shape (n_frames, n_joints, 3), file units (read-only)
        """
        return self._local

    def global_positions(self, frames: np.ndarray | slice | None = None) -> np.ndarray:
        """World joint positions by forward kinematics, file units and axes.

        Parameters
        ----------
        frames : optional index or slice of frames (default: all).

        Returns
        -------
        ndarray of shape (n_selected_frames, n_joints, 3)
        """
        lr, lt = self._local
        if frames is not None:
            lr, lt = lr[frames], lt[frames]
        return forward_kinematics(self.parents, lr, lt)[1]

    def rest_positions(self) -> np.ndarray:
        """World positions of the zero pose (OFFSETs only), file units, shape (n_joints, 3)."""
        return forward_kinematics(self.parents, quat.identity((self.n_joints,)), self.offsets)[1]

    # ---- conversion to metres, Y up

    def conversion(
        self,
        *,
        scale: float | None = None,
        up: str | None = None,
        joint_map: JointMap | Mapping | str | os.PathLike | None = None,
    ) -> BvhConversion:
        """How this file's coordinates become metres with Y up.

        Parameters
        ----------
        scale : float, optional
            Metres per file unit; detected when None (see the module docstring).
        up : str, optional
            The file's up axis, one of :data:`UP_AXES`; detected when None.
        joint_map : optional
            The joint map that locates head, feet and limbs for the detection (default:
            :func:`~creature_puppet.io.jointmap.detect_joint_map`).
        """
        if scale is not None and not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale: must be a positive number of metres per file unit, got {scale!r}")
        up_key = None if up is None else _normalise_up(up)
        if scale is not None and up_key is not None:
            return BvhConversion(
                float(scale),
                up_key,
                _unit_name(float(scale)),
                f"scale {scale:g} m per file unit and up {up_key} as given",
            )
        return _detect_conversion(self, scale, up_key, joint_map)

    def to_skeleton_animation(
        self,
        *,
        scale: float | None = None,
        up: str | None = None,
        joint_map: JointMap | Mapping | str | os.PathLike | None = None,
    ) -> tuple[Skeleton, SkeletalAnimation]:
        """The file as a skeleton and its animation in metres, Y up (package conventions).

        The skeleton's rest pose is the file's zero pose (OFFSETs, identity rotations), rotated
        to Y up. Parameters as in :meth:`conversion`.

        Returns
        -------
        skeleton : Skeleton with n_joints joints (End Sites excluded, see :meth:`end_sites`)
        animation : SkeletalAnimation of n_frames frames at :attr:`fps`, named after the file
        """
        return self.apply_conversion(self.conversion(scale=scale, up=up, joint_map=joint_map))

    def apply_conversion(self, conversion: BvhConversion) -> tuple[Skeleton, SkeletalAnimation]:
        """:meth:`to_skeleton_animation` with a conversion already found."""
        lr, lt = self._local
        s = conversion.scale
        offsets = self.offsets * s
        lt = lt * s
        if conversion.up != "y":
            r = conversion.rotation
            offsets = quat.rotate(r, offsets)
            lt = quat.rotate(r, lt)
            lr = quat.mul(quat.mul(r, lr), quat.conjugate(r))
        else:
            lr = lr.copy()
        skeleton = Skeleton(
            names=self.names,
            parents=self.parents,
            rest_translations=offsets,
            rest_rotations=quat.identity((self.n_joints,)),
        )
        animation = SkeletalAnimation(name=self.name, fps=self.fps, local_rotations=lr, local_translations=lt)
        return skeleton, animation

    def end_sites(
        self,
        *,
        scale: float | None = None,
        up: str | None = None,
        conversion: BvhConversion | None = None,
    ) -> dict[str, np.ndarray]:
        """End Site offsets in metres, Y up, for :func:`write_bvh`'s ``end_sites=``.

        Returns
        -------
        dict of joint name -> ndarray of shape (n_sites, 3): the End Site offsets of that joint
        in its own frame (usually one site per leaf joint).
        """
        conv = conversion if conversion is not None else self.conversion(scale=scale, up=up)
        off = self.end_site_offsets * conv.scale
        if conv.up != "y":
            off = quat.rotate(conv.rotation, off)
        out: dict[str, list[np.ndarray]] = {}
        for p, o in zip(self.end_site_parents, off, strict=True):
            out.setdefault(self.names[int(p)], []).append(o)
        return {k: np.array(v) for k, v in out.items()}


@dataclass(frozen=True)
class BvhConversion:
    """How a BVH file's coordinates become metres, Y up.

    Attributes
    ----------
    scale : float — metres per file unit.
    up : str — the file's up axis (one of :data:`UP_AXES`).
    unit : str — name of ``scale`` in :data:`UNIT_FACTORS`, or ``"custom"``.
    description : str — what was chosen and why (for the command line).
    """

    scale: float
    up: str
    unit: str
    description: str

    @property
    def rotation(self) -> np.ndarray:
        """The rotation taking file axes to Y up, wxyz, shape (4,)."""
        axis, angle = _UP_ROTATIONS[self.up]
        return quat.from_axis_angle(np.array(axis), np.array(angle))

    def apply_to_points(self, points: np.ndarray) -> np.ndarray:
        """File-unit positions (..., 3) -> metres, Y up."""
        p = np.asarray(points, dtype=float) * self.scale
        return p if self.up == "y" else quat.rotate(self.rotation, p)


def _unit_name(scale: float) -> str:
    for k, v in UNIT_FACTORS.items():
        if abs(v - scale) <= 1e-9 * v:
            return k
    return "custom"


def _sample_frames(n_frames: int, n: int = 64) -> np.ndarray:
    return np.unique(np.linspace(0, max(n_frames - 1, 0), min(n_frames, n)).round().astype(np.int64))


def _detect_conversion(bvh: BvhFile, scale: float | None, up: str | None, joint_map) -> BvhConversion:
    if bvh.n_frames == 0:
        pos = bvh.rest_positions()[None]
    else:
        pos = bvh.global_positions(_sample_frames(bvh.n_frames))
    idx = None
    why = ""
    try:
        if joint_map is None:
            jm, _ = detect_joint_map(bvh.names, bvh.parents, pos[0])
        else:
            jm = get_joint_map(joint_map)
        idx = jm.indices(bvh.names)
    except InputError as err:
        why = err.message
    notes = []
    if idx is not None:
        p = pos[:, idx]
        i = PERFORMER_INDEX
        if scale is None:

            def seg(a: str, b: str) -> np.ndarray:
                return np.linalg.norm(p[:, i[a]] - p[:, i[b]], axis=-1)

            # the chain foot-knee-hip-torso-neck-head, mean of both sides (pose independent)
            legs = 0.5 * sum(
                seg(f"{s}_foot", f"{s}_knee") + seg(f"{s}_knee", f"{s}_hip") + seg(f"{s}_hip", "torso")
                for s in "lr"
            )
            chain = float(np.median(legs + seg("torso", "neck") + seg("neck", "head")))
            scale, unit = _choose_unit(chain)
            notes.append(
                f"units: {unit} (the foot-to-head bone chain measures {chain:.4g} file units = "
                f"{chain * scale:.2f} m)"
            )
        else:
            notes.append(f"scale {scale:g} m per file unit as given")
        if up is None:
            v = np.mean(p[:, i["head"]] - 0.5 * (p[:, i["l_foot"]] + p[:, i["r_foot"]]), axis=0)
            ax = int(np.argmax(np.abs(v)))
            up = ("-" if v[ax] < 0 else "") + "xyz"[ax]
            frac = abs(v[ax]) / max(float(np.linalg.norm(v)), 1e-12)
            notes.append(
                f"up: {'+' if v[ax] >= 0 else ''}{up} (the head is {abs(v[ax]) * scale:.2f} m above the feet along it "
                f"on average, {frac:.0%} of the head-feet distance)"
            )
        else:
            notes.append(f"up {up} as given")
    else:
        if scale is None:
            # the figure's largest extent, taken to be about a metre
            extent = float(np.max(np.ptp(pos, axis=1))) if pos.shape[1] > 1 else 0.0
            unit = "cm"
            if extent > 0 and np.isfinite(extent):
                unit = min(UNIT_FACTORS, key=lambda k: abs(math.log(extent * UNIT_FACTORS[k])))
            scale = UNIT_FACTORS[unit]
            notes.append(
                f"units: {unit} guessed from the figure's size, {extent:.4g} file units (no humanoid found: {why})"
            )
        else:
            notes.append(f"scale {scale:g} m per file unit as given")
        if up is None:
            up = "y"
            notes.append("up: +y, the BVH convention (no humanoid found to check it)")
        else:
            notes.append(f"up {up} as given")
    return BvhConversion(float(scale), up, _unit_name(float(scale)), "; ".join(notes))


def _choose_unit(chain_file_units: float) -> tuple[float, str]:
    if not (chain_file_units > 0 and np.isfinite(chain_file_units)):
        return 0.01, "cm"
    name = min(UNIT_FACTORS, key=lambda k: abs(math.log(chain_file_units * UNIT_FACTORS[k] / HUMAN_CHAIN_M)))
    return UNIT_FACTORS[name], name


def read_bvh(path: str | os.PathLike) -> BvhFile:
    """Read a BVH file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    BvhFile
        The raw content in file units; see :meth:`BvhFile.to_skeleton_animation` for metres, Y up.

    Raises
    ------
    InputError
        When the file cannot be read or is malformed (names the file and line).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig", errors="replace")
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", path) from None
    return parse_bvh(text, path=path)


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def parse_bvh(text: str, *, path: str | os.PathLike = "<string>") -> BvhFile:
    """Parse the text of a BVH file (see :func:`read_bvh`); ``path`` only names it in errors."""
    where = str(path)
    lines = text.splitlines()
    motion = next((k for k, line in enumerate(lines) if line.strip().upper() == "MOTION"), None)
    header_end = len(lines) if motion is None else motion

    tokens: list[tuple[str, int]] = []
    for ln, line in enumerate(lines[:header_end], 1):
        if "{" in line or "}" in line:
            line = line.replace("{", " { ").replace("}", " } ")
        tokens.extend((t, ln) for t in line.split())
    if not tokens or tokens[0][0].upper() != "HIERARCHY":
        ln = tokens[0][1] if tokens else 1
        raise InputError("not a BVH file: expected HIERARCHY at the start", where, ln)

    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float] | None] = []
    channels: list[tuple[str, ...]] = []
    joint_lines: list[int] = []
    end_parents: list[int] = []
    end_offsets: list[list[float] | None] = []
    # stack entries: (kind "joint"/"end", index, line of the keyword)
    stack: list[tuple[str, int, int]] = []
    seen_names: dict[str, int] = {}
    n_tok = len(tokens)
    i = 1
    while i < n_tok:
        tok, ln = tokens[i]
        key = tok.upper()
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and stack:
                raise InputError(
                    f"ROOT inside {stack[-1][0] == 'joint' and 'joint ' + names[stack[-1][1]] or 'an End Site'} (missing '}}'?)",
                    where,
                    ln,
                )
            if key == "JOINT" and not stack:
                raise InputError("JOINT outside any ROOT (unbalanced braces?)", where, ln)
            if stack and stack[-1][0] == "end":
                raise InputError("JOINT inside an End Site", where, ln)
            j = i + 1
            parts = []
            while j < n_tok and tokens[j][1] == ln and tokens[j][0] != "{":
                parts.append(tokens[j][0])
                j += 1
            if not parts:
                raise InputError(f"{key} without a name", where, ln)
            name = " ".join(parts)
            if j >= n_tok or tokens[j][0] != "{":
                raise InputError(
                    f"expected '{{' after {key} {name}", where, tokens[j][1] if j < n_tok else ln
                )
            if name in seen_names:
                raise InputError(
                    f"joint name {name!r} repeated (first at line {seen_names[name]})", where, ln
                )
            seen_names[name] = ln
            parents.append(stack[-1][1] if stack else -1)
            names.append(name)
            offsets.append(None)
            channels.append(())
            joint_lines.append(ln)
            stack.append(("joint", len(names) - 1, ln))
            i = j + 1
        elif key == "END":
            if i + 1 >= n_tok or tokens[i + 1][0].upper() != "SITE":
                raise InputError("expected 'End Site'", where, ln)
            if not stack or stack[-1][0] != "joint":
                raise InputError("End Site outside a joint", where, ln)
            if i + 2 >= n_tok or tokens[i + 2][0] != "{":
                raise InputError("expected '{' after End Site", where, ln)
            end_parents.append(stack[-1][1])
            end_offsets.append(None)
            stack.append(("end", len(end_parents) - 1, ln))
            i += 3
        elif key == "OFFSET":
            if not stack:
                raise InputError("OFFSET outside a joint", where, ln)
            vals = tokens[i + 1 : i + 4]
            if len(vals) < 3 or not all(_is_number(v) for v, _ in vals):
                got = " ".join(v for v, _ in vals)
                raise InputError(f"OFFSET needs 3 numbers, got {got!r}", where, ln)
            kind, k, _ = stack[-1]
            target = offsets if kind == "joint" else end_offsets
            if target[k] is not None:
                raise InputError("second OFFSET in the same block", where, ln)
            target[k] = [float(v) for v, _ in vals]
            i += 4
        elif key == "CHANNELS":
            if not stack or stack[-1][0] != "joint":
                raise InputError("CHANNELS outside a joint", where, ln)
            k = stack[-1][1]
            if channels[k]:
                raise InputError(f"second CHANNELS line for joint {names[k]}", where, ln)
            if i + 1 >= n_tok or not tokens[i + 1][0].isdigit():
                raise InputError("CHANNELS needs a count", where, ln)
            count = int(tokens[i + 1][0])
            chans = []
            for c, cln in tokens[i + 2 : i + 2 + count]:
                canon = _CHANNEL_BY_LOWER.get(c.lower())
                if canon is None:
                    if c in ("{", "}") or c.upper() in ("JOINT", "END", "OFFSET", "CHANNELS"):
                        raise InputError(
                            f"CHANNELS {count} of joint {names[k]} lists only {len(chans)} channels",
                            where,
                            ln,
                        )
                    raise InputError(f"unknown channel {c!r} (known: {', '.join(CHANNEL_NAMES)})", where, cln)
                if canon in chans:
                    raise InputError(f"channel {canon} repeated for joint {names[k]}", where, cln)
                chans.append(canon)
            if len(chans) < count:
                raise InputError(
                    f"CHANNELS {count} of joint {names[k]} lists only {len(chans)} channels", where, ln
                )
            channels[k] = tuple(chans)
            i += 2 + count
        elif tok == "}":
            if not stack:
                raise InputError("unbalanced braces: '}' closes nothing", where, ln)
            kind, k, kln = stack.pop()
            if kind == "joint" and offsets[k] is None:
                raise InputError(f"joint {names[k]} has no OFFSET", where, kln)
            if kind == "end" and end_offsets[k] is None:
                raise InputError("End Site has no OFFSET", where, kln)
            i += 1
        elif tok == "{":
            raise InputError("unexpected '{'", where, ln)
        else:
            raise InputError(f"unexpected {tok!r} in HIERARCHY", where, ln)
    if stack:
        kind, k, kln = stack[-1]
        what = f"joint {names[k]}" if kind == "joint" else "End Site"
        end = "MOTION" if motion is not None else "the end of the file"
        raise InputError(f"unbalanced braces: {what} opened here is not closed before {end}", where, kln)
    if not names:
        raise InputError("no ROOT joint in HIERARCHY", where, tokens[-1][1])
    if motion is None:
        raise InputError("no MOTION section (file truncated?)", where, len(lines))

    n_channels = sum(len(c) for c in channels)
    frames_line, n_frames, frame_time, body_start = _parse_motion_header(lines, motion, where)
    values = _parse_rows(lines, body_start, n_frames, n_channels, frames_line, where)
    return BvhFile(
        path=where,
        names=tuple(names),
        parents=np.array(parents, dtype=np.int64),
        offsets=np.array(offsets, dtype=float).reshape(-1, 3),
        channels=tuple(channels),
        end_site_parents=np.array(end_parents, dtype=np.int64),
        end_site_offsets=np.array(end_offsets, dtype=float).reshape(-1, 3),
        frame_time=frame_time,
        values=values,
        joint_lines=np.array(joint_lines, dtype=np.int64),
    )


def _parse_motion_header(lines: list[str], motion: int, where: str) -> tuple[int, int, float, int]:
    k = motion + 1
    found: dict[str, tuple[str, int]] = {}
    for label in ("frames", "frame time"):
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k >= len(lines):
            raise InputError(
                "MOTION section ends before 'Frames:'/'Frame Time:' (file truncated?)", where, len(lines)
            )
        line = lines[k]
        head, sep, rest = line.partition(":")
        if not sep or " ".join(head.split()).lower() != label:
            want = "Frames:" if label == "frames" else "Frame Time:"
            raise InputError(f"expected {want!r}, got {line.strip()[:40]!r}", where, k + 1)
        found[label] = (rest.strip(), k + 1)
        k += 1
    (frames_txt, frames_line), (time_txt, time_line) = found["frames"], found["frame time"]
    try:
        n_frames = int(frames_txt)
    except ValueError:
        raise InputError(f"Frames: needs a whole number, got {frames_txt!r}", where, frames_line) from None
    if n_frames < 0:
        raise InputError(f"Frames: must not be negative, got {n_frames}", where, frames_line)
    try:
        frame_time = float(time_txt)
    except ValueError:
        raise InputError(f"Frame Time: needs a number, got {time_txt!r}", where, time_line) from None
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise InputError(f"Frame Time: must be positive, got {time_txt}", where, time_line)
    return frames_line, n_frames, frame_time, k


def _parse_rows(
    lines: list[str], start: int, n_frames: int, n_channels: int, frames_line: int, where: str
) -> np.ndarray:
    body = lines[start:]
    values = None
    if n_channels > 0 and n_frames > 0:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # loadtxt warns on an empty body
                values = np.loadtxt(body, dtype=float, ndmin=2, comments=None)
        except ValueError:
            values = None
        if values is not None and (
            (values.size and values.shape[1] != n_channels)
            or values.shape[0] != n_frames
            or not np.all(np.isfinite(values))
        ):
            values = None
    if values is not None:
        return values
    # slow path: find what is wrong, row by row
    rows = []
    for k, line in enumerate(body):
        toks = line.split()
        if not toks:
            continue
        ln = start + k + 1
        if len(rows) >= n_frames:
            raise InputError(f"more motion rows than 'Frames: {n_frames}' (line {frames_line})", where, ln)
        if len(toks) != n_channels:
            raise InputError(
                f"motion row {len(rows) + 1} has {len(toks)} values, expected {n_channels} (the sum of the CHANNELS counts)",
                where,
                ln,
            )
        try:
            row = [float(t) for t in toks]
        except ValueError:
            bad = next(t for t in toks if not _is_number(t))
            raise InputError(f"motion row {len(rows) + 1}: not a number: {bad!r}", where, ln) from None
        if not all(math.isfinite(v) for v in row):
            raise InputError(f"motion row {len(rows) + 1}: contains NaN or infinity", where, ln)
        rows.append(row)
    if len(rows) < n_frames:
        raise InputError(
            f"'Frames: {n_frames}' but only {len(rows)} motion rows follow (file truncated?)",
            where,
            frames_line,
        )
    return np.array(rows, dtype=float).reshape(n_frames, n_channels)


# --------------------------------------------------------------------------------------------
# writing


def _check_name(name: str) -> None:
    if not name or any(c.isspace() for c in name) or "{" in name or "}" in name:
        raise ValueError(f"joint name {name!r} cannot be written to BVH (empty, whitespace or braces)")


def _world_scales(parents: np.ndarray, local_scales: np.ndarray) -> np.ndarray:
    gs = np.empty_like(local_scales)
    for j, p in enumerate(parents):
        gs[..., j, :] = local_scales[..., j, :] if p < 0 else gs[..., p, :] * local_scales[..., j, :]
    return gs


def write_bvh(
    path: str | os.PathLike,
    skeleton: Skeleton,
    animation: SkeletalAnimation,
    *,
    end_sites: Mapping[str, np.ndarray] | None = None,
    rotation_order: str | Sequence[str] = "zyx",
    position_channels: str = "auto",
    units_per_metre: float = 100.0,
    precision: int = 6,
    root_offset: str = "zero",
) -> None:
    """Write a skeleton and its animation as a BVH file (atomically: temp file, then rename).

    Parameters
    ----------
    path : str or path-like
    skeleton : Skeleton
        Joints are written depth first (children in index order), so a skeleton whose order is
        not depth first comes back reordered (names are kept).
    animation : SkeletalAnimation
        Metres, Y up. Each BVH joint rotation is the full local rotation (rest included);
        uniform scales are baked into the translations; non-uniform scales raise ValueError.
    end_sites : mapping of joint name -> ndarray of shape (3,) or (n_sites, 3), optional
        End Site offsets in metres in the joint's frame (:meth:`BvhFile.end_sites`). A leaf joint
        without an entry gets an End Site at offset zero.
    rotation_order : str or sequence of str (one per joint)
        Euler order of the rotation channels, three different letters of ``xyz``; ``"zyx"``
        writes ``Zrotation Yrotation Xrotation``.
    position_channels : {"auto", "root", "all"}
        Which joints get ``X/Y/Zposition`` channels: roots always; ``"auto"`` adds the joints
        whose translation leaves its rest value by more than the printed precision in some frame.
        A non-root joint's channels hold its translation (they replace the OFFSET).
    root_offset : {"zero", "rest"}
        ``"zero"`` writes a root's OFFSET as 0 0 0 and its full translation in the channels,
        which every reader understands alike (readers disagree on roots: Biovision and this
        module add the channels to the OFFSET, Blender's importer replaces the OFFSET by them);
        ``"rest"`` keeps the skeleton's rest translation as OFFSET and writes channels relative
        to it (read back exactly by :func:`read_bvh`, misplaced by Blender).
    units_per_metre : float
        File units per metre (100: centimetres, what most BVH tools expect).
    precision : int
        Decimals printed.
    """
    n = skeleton.n_joints
    if animation.n_joints != n:
        raise ValueError(f"animation has {animation.n_joints} joints, skeleton has {n}")
    for name in skeleton.names:
        _check_name(name)
    if root_offset not in ("zero", "rest"):
        raise ValueError(f"root_offset: expected 'zero' or 'rest', got {root_offset!r}")
    if position_channels not in ("auto", "root", "all"):
        raise ValueError(f"position_channels: expected 'auto', 'root' or 'all', got {position_channels!r}")
    if not (units_per_metre > 0):
        raise ValueError(f"units_per_metre: must be positive, got {units_per_metre}")
    orders = [rotation_order] * n if isinstance(rotation_order, str) else list(rotation_order)
    if len(orders) != n:
        raise ValueError(f"rotation_order: expected one order per joint ({n}), got {len(orders)}")
    orders = [o.lower() for o in orders]
    for o in orders:
        if len(o) != 3 or set(o) != set("xyz"):
            raise ValueError(f"rotation_order: expected three different letters of 'xyz', got {o!r}")
    parents = skeleton.parents
    lr = animation.local_rotations
    lt = animation.local_translations.copy()
    rest_t = skeleton.rest_translations.copy()
    ls = (
        animation.local_scales
        if animation.local_scales is not None
        else np.broadcast_to(skeleton.rest_scales, lt.shape)
    )
    site_scale = np.ones(n)
    if not (np.allclose(ls, 1.0, atol=1e-9) and np.allclose(skeleton.rest_scales, 1.0, atol=1e-9)):
        gs = _world_scales(parents, np.asarray(ls, dtype=float))
        rgs = _world_scales(parents, skeleton.rest_scales)
        if np.any(np.ptp(gs, axis=-1) > 1e-9 * np.abs(gs).max()) or np.any(
            np.ptp(rgs, axis=-1) > 1e-9 * np.abs(rgs).max()
        ):
            raise ValueError("BVH cannot store non-uniform scales: bake them into the skeleton first")
        child = parents >= 0
        lt[:, child] *= gs[:, parents[child], :1]
        rest_t[child] *= rgs[parents[child], :1]
        site_scale = rgs[:, 0]
    upm = float(units_per_metre)
    lt *= upm
    rest_t *= upm
    tol = 0.5 * 10.0 ** (-precision)
    has_pos = parents < 0
    if position_channels == "all":
        has_pos[:] = True
    elif position_channels == "auto" and animation.n_frames:
        has_pos |= np.max(np.abs(lt - rest_t), axis=(0, 2)) > tol

    sites: dict[int, np.ndarray] = {}
    for name, off in (end_sites or {}).items():
        if name not in skeleton.names:
            raise ValueError(f"end_sites: no joint named {name!r} in the skeleton")
        j = skeleton.index(name)
        sites[j] = np.asarray(off, dtype=float).reshape(-1, 3) * upm * site_scale[j]
    children: list[list[int]] = [[] for _ in range(n)]
    for j, p in enumerate(parents):
        if p >= 0:
            children[int(p)].append(j)
    for j in range(n):
        if not children[j] and j not in sites:
            sites[j] = np.zeros((1, 3))

    # Euler angles, grouped by order
    angles = np.empty(lr.shape[:2] + (3,))
    by_order: dict[str, list[int]] = {}
    for j, o in enumerate(orders):
        by_order.setdefault(o, []).append(j)
    for o, js in by_order.items():
        ja = np.array(js, dtype=np.int64)
        angles[:, ja] = np.degrees(quat.to_euler(lr[:, ja], o))

    fmt_num = f"%.{precision}f"
    header: list[str] = ["HIERARCHY"]
    columns: list[np.ndarray] = []
    # depth first, children in index order; End Sites after a joint's children
    stack = [(int(j), 0, False) for j in np.flatnonzero(parents < 0)[::-1]]
    while stack:
        j, depth, closing = stack.pop()
        ind = "\t" * depth
        if closing:
            for off in sites.get(j, ()):
                header += [
                    f"{ind}\tEnd Site",
                    f"{ind}\t{{",
                    f"{ind}\t\tOFFSET " + " ".join(fmt_num % v for v in off),
                    f"{ind}\t}}",
                ]
            header.append(f"{ind}}}")
            continue
        chans = [f"{a.upper()}rotation" for a in orders[j]]
        offset = np.zeros(3) if parents[j] < 0 and root_offset == "zero" else rest_t[j]
        if has_pos[j]:
            chans = ["Xposition", "Yposition", "Zposition"] + chans
            columns.append(lt[:, j] - offset if parents[j] < 0 else lt[:, j])
        columns.append(angles[:, j])
        header += [
            f"{ind}{'ROOT' if parents[j] < 0 else 'JOINT'} {skeleton.names[j]}",
            f"{ind}{{",
            f"{ind}\tOFFSET " + " ".join(fmt_num % v for v in offset),
            f"{ind}\tCHANNELS {len(chans)} " + " ".join(chans),
        ]
        stack.append((j, depth, True))
        stack.extend((c, depth + 1, False) for c in reversed(children[j]))
    values = np.concatenate(columns, axis=1) if columns else np.zeros((animation.n_frames, 0))
    values = np.where(np.abs(values) < tol, 0.0, values)  # no "-0.000000"
    header += ["MOTION", f"Frames: {animation.n_frames}", f"Frame Time: {1.0 / animation.fps:.9g}"]
    row_fmt = " ".join([fmt_num] * values.shape[1])
    text = "\n".join(header) + "\n" + "".join(row_fmt % tuple(r) + "\n" for r in values.tolist())
    write_text_atomic(Path(path), text)


# --------------------------------------------------------------------------------------------
# reduction to the performer's 15 joints


@dataclass(frozen=True, eq=False)
class PerformerPlan:
    """How a BVH file reduces to the 15 performer joints (what :func:`bvh_to_performer` does).

    Attributes
    ----------
    joint_map : JointMap — the map used.
    joints : dict of str -> str — performer joint -> BVH joint name, in PERFORMER_JOINTS order.
    indices : ndarray of shape (15,), int64 — BVH joint index of each performer joint.
    conversion : BvhConversion — units and up axis.
    description : str — human-readable account of the choices (several lines).
    """

    joint_map: JointMap
    joints: dict[str, str]
    indices: np.ndarray
    conversion: BvhConversion
    description: str

    def report(self) -> dict:
        """The choices as a JSON-ready dict: ``joint_map`` (name), ``joints`` (performer joint ->
        BVH joint), ``units``, ``scale`` (metres per file unit), ``up`` (the file's up axis) and
        ``description``."""
        return {
            "joint_map": self.joint_map.name,
            "joints": dict(self.joints),
            "units": self.conversion.unit,
            "scale": self.conversion.scale,
            "up": self.conversion.up,
            "description": self.description,
        }

    def apply(self, bvh: BvhFile) -> PerformerMotion:
        """The 15-joint world positions of ``bvh`` (metres, Y up, grounded)."""
        lr, lt = bvh.local_transforms()
        pos = forward_kinematics(bvh.parents, lr, lt)[1][:, self.indices]
        pos = self.conversion.apply_to_points(pos)
        if pos.shape[0] == 0:
            raise InputError("the file has no motion rows", bvh.path)
        return PerformerMotion(positions=pos, fps=bvh.fps, name=bvh.name).grounded()


def _as_bvh(source: BvhFile | str | os.PathLike) -> BvhFile:
    return source if isinstance(source, BvhFile) else read_bvh(source)


def plan_performer(
    source: BvhFile | str | os.PathLike,
    *,
    joint_map: JointMap | Mapping | str | os.PathLike | None = None,
    scale: float | None = None,
    up: str | None = None,
) -> PerformerPlan:
    """Choose the joint map, units and up axis that reduce a BVH file to the performer.

    Parameters
    ----------
    source : BvhFile or path
    joint_map : JointMap, mapping, built-in name or .toml/.json path, optional
        Default: :func:`~creature_puppet.io.jointmap.detect_joint_map` on the first frame.
    scale, up : see :meth:`BvhFile.conversion`.
    """
    bvh = _as_bvh(source)
    try:
        if joint_map is None:
            ref = bvh.global_positions(slice(0, 1))[0] if bvh.n_frames else bvh.rest_positions()
            jm, jm_text = detect_joint_map(bvh.names, bvh.parents, ref)
        else:
            jm = get_joint_map(joint_map)
            jm_text = f"joint map {jm.name!r}" + (f" from {jm.source}" if jm.source else "")
        joints = jm.resolve(bvh.names)
    except InputError as err:
        if err.path is not None:
            raise
        raise InputError(err.message, bvh.path) from None
    conv = bvh.conversion(scale=scale, up=up, joint_map=jm)
    idx = np.array([bvh.names.index(joints[k]) for k in PERFORMER_JOINTS], dtype=np.int64)
    text = f"{bvh.path}: {bvh.n_joints} joints, {bvh.n_frames} frames at {bvh.fps:.5g} fps\n{jm_text}\n{conv.description}"
    if joint_map is not None:
        text += "\n" + ", ".join(f"{k}={joints[k]}" for k in PERFORMER_JOINTS)
    return PerformerPlan(joint_map=jm, joints=joints, indices=idx, conversion=conv, description=text)


@overload
def bvh_to_performer(
    source: BvhFile | str | os.PathLike,
    *,
    joint_map: JointMap | Mapping | str | os.PathLike | None = ...,
    scale: float | None = ...,
    up: str | None = ...,
    return_report: Literal[False] = ...,
) -> PerformerMotion: ...


@overload
def bvh_to_performer(
    source: BvhFile | str | os.PathLike,
    *,
    joint_map: JointMap | Mapping | str | os.PathLike | None = ...,
    scale: float | None = ...,
    up: str | None = ...,
    return_report: Literal[True],
) -> tuple[PerformerMotion, dict]: ...


def bvh_to_performer(
    source: BvhFile | str | os.PathLike,
    *,
    joint_map: JointMap | Mapping | str | os.PathLike | None = None,
    scale: float | None = None,
    up: str | None = None,
    return_report: bool = False,
) -> PerformerMotion | tuple[PerformerMotion, dict]:
    """A BVH file as the performer's 15 joints.

    Parameters
    ----------
    source : BvhFile or path
    joint_map, scale, up : see :func:`plan_performer`.
    return_report : bool
        Also return :meth:`PerformerPlan.report` (what was chosen, for the command line).

    Returns
    -------
    PerformerMotion
        positions of shape (n_frames, 15, 3): world positions in metres, Y up, grounded
        (:meth:`PerformerMotion.grounded`); fps and name from the file.
    report : dict, only with ``return_report=True``
    """
    bvh = _as_bvh(source)
    plan = plan_performer(bvh, joint_map=joint_map, scale=scale, up=up)
    motion = plan.apply(bvh)
    return (motion, plan.report()) if return_report else motion


#: Joint order of :func:`performer_to_bvh` skeletons (parents first).
PERFORMER_BVH_ORDER: tuple[str, ...] = (
    "torso",
    "neck",
    "head",
    "l_shoulder",
    "l_elbow",
    "l_hand",
    "r_shoulder",
    "r_elbow",
    "r_hand",
    "l_hip",
    "l_knee",
    "l_foot",
    "r_hip",
    "r_knee",
    "r_foot",
)
_PARENT: dict[str, str | None] = {
    n: None if p < 0 else PERFORMER_JOINTS[p]
    for n, p in zip(PERFORMER_JOINTS, PERFORMER_PARENTS, strict=True)
}
# rest direction of each limb bone (child -> its rest offset direction); T-pose facing +Z, left at +X
_LIMB_DIRECTIONS = {
    "l_elbow": (1.0, 0.0, 0.0),
    "l_hand": (1.0, 0.0, 0.0),
    "r_elbow": (-1.0, 0.0, 0.0),
    "r_hand": (-1.0, 0.0, 0.0),
    "l_knee": (0.0, -1.0, 0.0),
    "l_foot": (0.0, -1.0, 0.0),
    "r_knee": (0.0, -1.0, 0.0),
    "r_foot": (0.0, -1.0, 0.0),
}


def _two_vector_frame(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """World rotations (..., 4) taking +Y to ``primary`` and +X into the plane of ``secondary``."""
    y = primary / np.maximum(np.linalg.norm(primary, axis=-1, keepdims=True), 1e-12)
    x = secondary - np.sum(secondary * y, axis=-1, keepdims=True) * y
    nx = np.linalg.norm(x, axis=-1, keepdims=True)
    # degenerate (secondary along primary): fall back to any perpendicular
    alt = np.cross(y, np.array([0.0, 0.0, 1.0]))
    alt = np.where(
        np.linalg.norm(alt, axis=-1, keepdims=True) < 1e-6, np.cross(y, np.array([1.0, 0.0, 0.0])), alt
    )
    x = np.where(nx < 1e-9, alt, x)
    x = x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-12)
    z = np.cross(x, y)
    return quat.from_matrix(np.stack([x, y, z], axis=-1))


def performer_to_bvh(
    motion: PerformerMotion, *, rigid_tol_m: float = 1e-6
) -> tuple[Skeleton, SkeletalAnimation]:
    """Turn 15-joint positions into a rotational skeleton and animation that reproduce them.

    The skeleton (joint names = performer joint names, order :data:`PERFORMER_BVH_ORDER`) stands
    in a T-pose facing +Z, left at +X: neck and head straight above the torso, arms along +-X,
    legs along -Y, each bone as long as its median length over the clip; the hips (children of
    the torso) and shoulders (children of the neck) sit at their median offset in the parent's
    frame. Torso and neck, which have three children, take their world rotation from two
    vectors (up = towards neck / head, side = right-to-left hip / shoulder line); every other
    joint the shortest rotation, relative to its parent, that points its rest bone along the
    observed one; end joints (head, hands, feet) keep their parent's rotation.

    A joint whose offset from its parent does not stay within ``rigid_tol_m`` of the rest offset
    (the hips and shoulders of real data, whose parent-relative position moves with the spine
    and clavicles; any bone that stretches) gets its observed offset as animated translation, so
    positions are reproduced exactly; rigid bones are purely rotational.

    Returns
    -------
    skeleton : Skeleton of 15 joints
    animation : SkeletalAnimation of motion.n_frames frames at motion.fps
    """
    p = motion.positions
    n_frames = p.shape[0]
    order = PERFORMER_BVH_ORDER
    k = {n: i for i, n in enumerate(order)}
    P = {n: p[:, PERFORMER_INDEX[n]] for n in order}
    G: dict[str, np.ndarray] = {}
    G["torso"] = _two_vector_frame(P["neck"] - P["torso"], P["l_hip"] - P["r_hip"])
    G["neck"] = _two_vector_frame(P["head"] - P["neck"], P["l_shoulder"] - P["r_shoulder"])
    G["head"] = G["neck"]
    for chain in (
        ("l_shoulder", "l_elbow", "l_hand"),
        ("r_shoulder", "r_elbow", "r_hand"),
        ("l_hip", "l_knee", "l_foot"),
        ("r_hip", "r_knee", "r_foot"),
    ):
        for a, b in zip(chain[:-1], chain[1:], strict=True):
            parent = G[_PARENT[a]]
            d = quat.rotate(quat.conjugate(parent), P[b] - P[a])
            G[a] = quat.mul(parent, quat.between(np.broadcast_to(_LIMB_DIRECTIONS[b], d.shape), d))
        G[chain[-1]] = G[chain[-2]]

    lr = np.empty((n_frames, len(order), 4))
    lt = np.empty((n_frames, len(order), 3))
    rest = np.zeros((len(order), 3))
    lr[:, 0] = G["torso"]
    lt[:, 0] = P["torso"]
    rest[0] = [0.0, float(np.median(P["torso"][:, 1])), 0.0]
    for name in order[1:]:
        par = _PARENT[name]
        j = k[name]
        inv = quat.conjugate(G[par])
        lr[:, j] = quat.mul(inv, G[name])
        local = quat.rotate(inv, P[name] - P[par])
        if name in ("neck", "head"):
            rest[j] = [0.0, float(np.median(np.linalg.norm(local, axis=-1))), 0.0]
        elif name in _LIMB_DIRECTIONS:
            rest[j] = np.array(_LIMB_DIRECTIONS[name]) * float(np.median(np.linalg.norm(local, axis=-1)))
        else:
            rest[j] = np.median(local, axis=0)
        if np.max(np.linalg.norm(local - rest[j], axis=-1)) > rigid_tol_m:
            lt[:, j] = local
        else:
            lt[:, j] = rest[j]
    lr = quat.unroll(lr, axis=0)
    skeleton = Skeleton(
        names=order,
        parents=np.array([-1 if _PARENT[n] is None else k[_PARENT[n]] for n in order], dtype=np.int64),
        rest_translations=rest,
        rest_rotations=quat.identity((len(order),)),
    )
    animation = SkeletalAnimation(name=motion.name, fps=motion.fps, local_rotations=lr, local_translations=lt)
    return skeleton, animation


def write_performer_bvh(
    path: str | os.PathLike,
    motion: PerformerMotion,
    *,
    rotation_order: str = "zyx",
    units_per_metre: float = 100.0,
    precision: int = 6,
) -> None:
    """Write a performer motion as a BVH file (:func:`performer_to_bvh`, then :func:`write_bvh`).

    The file reads back with :func:`bvh_to_performer` (built-in joint map ``"openni"``).
    """
    skeleton, animation = performer_to_bvh(motion)
    write_bvh(
        path,
        skeleton,
        animation,
        rotation_order=rotation_order,
        units_per_metre=units_per_metre,
        precision=precision,
    )
