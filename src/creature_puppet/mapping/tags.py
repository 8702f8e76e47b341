"""DOF tag suggestion (beyond the thesis, which leaves tagging to the designer).

The character's joints are split into groups (chains between branch points: a leg, the tail,
the neck and head). For every group and performer marker two scores in [0, 1] are combined:

* **motion**: over the paired cyclic clips, the best absolute correlation between the group's
  moving DOFs and the marker's torso-relative position, phase-aligned up to one cyclic shift per
  group and clip (the character's and the performer's cycles start at unrelated events);
* **place**: how near the group's tip is to the marker once both bodies are brought to one
  frame: the character reared up onto its hind end if its body is horizontal (its forward
  axis becomes up, so front legs meet arms and hind legs meet legs), then both scaled to a unit
  box; markers on the other side of the body (left/right) score zero.

The suggestion is the best two markers of each group, written in spec syntax for the
designer to review.
"""

from __future__ import annotations

import fnmatch
import os
from dataclasses import dataclass

import numpy as np

from ..core import quat
from ..core.conventions import PERFORMER_INDEX, PERFORMER_JOINTS
from ..core.motion import heading_from_positions
from ..core.skeleton import Skeleton, joint_chains
from ..design import DesignData
from ..features.cycles import performer_cycle
from .design import character_cycle


def joint_groups(skeleton: Skeleton) -> list[list[int]]:
    """The character's joint groups: its chains (see :func:`creature_puppet.core.skeleton.joint_chains`)."""
    return joint_chains(skeleton.parents)


def group_pattern(names: tuple[str, ...], group: list[int]) -> str:
    """A glob that matches exactly the group's joints (a common prefix and ``*``), or the
    single joint's name."""
    members = [names[j] for j in group]
    if len(members) == 1:
        return members[0]
    prefix = os.path.commonprefix(members)
    while prefix:
        pattern = prefix + "*"
        if sorted(n for n in names if fnmatch.fnmatchcase(n, pattern)) == sorted(members):
            return pattern
        prefix = prefix[:-1]
    return "|".join(members)


def _unit_box(p: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    ref = p if ref is None else ref
    lo, hi = ref.min(0), ref.max(0)
    return (p - (lo + hi) / 2) / np.maximum((hi - lo) / 2, 1e-9)


def reared_positions(skeleton: Skeleton) -> np.ndarray:
    """Rest joint positions in a unit box, reared up (forward -> up) if the body is horizontal.

    The box spans from the rearmost supporting tip (a leaf joint near the ground: a hind foot)
    to the frontmost joint (the head), so a long tail does not push the hind legs up to the
    height of a human's hands.
    """
    p = skeleton.rest_global_positions()
    ext = np.ptp(p, axis=0)
    if ext[2] <= ext[1]:
        return _unit_box(p)
    leaves = np.setdiff1d(np.arange(skeleton.n_joints), skeleton.parents[skeleton.parents >= 0])
    low = leaves[p[leaves, 1] <= p[:, 1].min() + 0.15 * ext[1]]
    # rotate -90 degrees about X: +Z (forward) -> +Y (up), +Y (up) -> -Z
    r = np.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1)
    ref = r.copy()
    if low.size:
        keep = r[:, 1] >= r[low, 1].min() - 1e-9
        ref = r[keep]
    return _unit_box(r, ref)


def _side(x: float, tol: float = 0.15) -> int:
    return 0 if abs(x) < tol else (1 if x > 0 else -1)


@dataclass(frozen=True)
class TagSuggestion:
    """Suggested markers for one joint group.

    Attributes
    ----------
    pattern : str — spec syntax for the group's joints.
    joints : tuple of str
    markers : tuple of str — the suggestion, best first.
    scores : dict of str -> (combined, motion, place) for every marker.
    """

    pattern: str
    joints: tuple[str, ...]
    markers: tuple[str, ...]
    scores: dict[str, tuple[float, float, float]]


def suggest_tags(design: DesignData, *, n_markers: int = 2, motion_weight: float = 0.3) -> list[TagSuggestion]:
    """Suggest performer markers for every joint group of the design's character."""
    sk = design.character.skeleton
    table = design.table
    K = design.spec.parameters.phase_samples
    groups = joint_groups(sk)
    span = np.maximum(design.range_dofs.max(0) - design.range_dofs.min(0), 1e-12)

    # motion scores, per group and marker, averaged over the cyclic clips
    motion = np.zeros((len(groups), len(PERFORMER_JOINTS)))
    n_clips = 0
    for pair, char_motion, perf in design.cyclic:
        cyc = performer_cycle(perf)
        p = perf.positions
        rel = p - p[:, PERFORMER_INDEX["torso"]][:, None]
        rel = quat.rotate(quat.from_yaw(-heading_from_positions(p))[:, None, :], rel)
        Xc = cyc.fold(rel, K)  # (K, 15, 3)
        Yc, _ = character_cycle(design, pair, char_motion, K)  # (K, D)
        moving = table.active & (np.ptp(Yc, axis=0) > 0.02 * span)
        Xs = (Xc - Xc.mean(0)) / np.maximum(Xc.std(0), 1e-9)
        Ys = (Yc - Yc.mean(0)) / np.maximum(Yc.std(0), 1e-9)
        shifted = np.stack([np.roll(Xs, -s, axis=0) for s in range(K)])  # (K shifts, K, 15, 3)
        corr = np.abs(np.einsum("skmc,kd->smcd", shifted, Ys) / K).max(axis=2)  # (shifts, 15, D)
        for g, joints in enumerate(groups):
            dofs = np.flatnonzero(moving & np.isin(table.joints, joints))
            if dofs.size == 0:
                continue
            motion[g] += corr[:, :, dofs].mean(axis=2).max(axis=0)
        n_clips += 1
    if n_clips:
        motion /= n_clips

    # place scores
    char_p = reared_positions(sk)
    perf_rest = np.median(np.concatenate([perf.positions for _, _, perf in design.cyclic]), axis=0) if design.cyclic else None
    if perf_rest is None:
        raise ValueError("tag suggestion needs at least one cyclic clip")
    perf_rest = quat.rotate(quat.from_yaw(-heading_from_positions(perf_rest[None]))[0], perf_rest)
    perf_p = _unit_box(perf_rest)
    out = []
    for g, joints in enumerate(groups):
        where = char_p[joints].mean(axis=0)
        # side and height matter; depth (the character's former up axis) much less
        d = np.linalg.norm((perf_p - where) * np.array([1.0, 1.0, 0.3]), axis=1)
        place = np.exp(-(d**2) / 0.5)
        side = _side(where[0])
        for m, _name in enumerate(PERFORMER_JOINTS):
            if side != 0 and _side(perf_p[m, 0]) == -side:
                place[m] = 0.0
        has_motion = motion[g].max() > 0
        w = motion_weight if has_motion else 0.0
        combined = w * motion[g] + (1 - w) * place
        order = np.argsort(-combined)
        scores = {PERFORMER_JOINTS[m]: (float(combined[m]), float(motion[g, m]), float(place[m])) for m in range(15)}
        out.append(
            TagSuggestion(
                pattern=group_pattern(sk.names, joints),
                joints=tuple(sk.names[j] for j in joints),
                markers=tuple(PERFORMER_JOINTS[m] for m in order[:n_markers]),
                scores=scores,
            )
        )
    return out


def format_tags(suggestions: list[TagSuggestion]) -> str:
    """The suggestions as a ``[tags]`` table of a spec, with the scores as comments."""
    lines = ["[tags]"]
    for s in suggestions:
        best = ", ".join(f"{m} {s.scores[m][0]:.2f} (motion {s.scores[m][1]:.2f}, place {s.scores[m][2]:.2f})" for m in s.markers)
        markers = ", ".join(f'"{m}"' for m in s.markers)
        patterns = s.joints if "|" in s.pattern else (s.pattern,)
        for k, pattern in enumerate(patterns):
            lines.append(f'"{pattern}" = [{markers}]' + (f"  # {best}" if k == 0 else ""))
    return "\n".join(lines) + "\n"
