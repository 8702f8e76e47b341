"""A procedural four-legged demo creature with its gaits, generated in code (no files).

The creature is a fox-sized quadruped (shoulder height about 0.5 m) with a three-joint spine,
a two-joint neck and a head, a four-joint tail and four legs of three segments each
(hip/shoulder ``upper``, knee/elbow ``lower``, hock/wrist ``ankle``) ending in a ``foot`` (paw)
joint. Every rest rotation is the identity, so a joint's local rotation is its rotation relative
to rest. Its rest pose is the neutral stance: feet on the ground under the hips and shoulders.

Animations (closed loops repeat their first frame as the last one):

``walk``
    lateral-sequence four-beat walk, duty factor 0.7, touchdowns LH 0, LF 0.25, RH 0.5, RF 0.75.
``gallop``
    rotary gallop, duty factor 0.35, touchdowns LH 0, RH 0.1, RF 0.5, LF 0.6.
``range_of_motion``
    calisthenics (not a cycle; starts and ends at rest, 9.6 s): the root translation, then each
    joint group (spine with the root's rotation, neck and head, tail, each leg) in turn sweeps
    each axis 0 -> max -> 0 -> min -> 0 in 0.4 s, through a range that covers what the gaits use
    with a 25 % margin (and at least 0.15-0.35 rad), so DOF ranges taken from it hold the gaits.

The cycles are **in place**: the root's forward coordinate (z) stays at its rest value; only its
height bobs and it sways sideways. A stance foot moves backward along the ground at the constant
speed ``stride_m / period_s``, so a runtime that moves the creature forward along its facing at
that speed (:attr:`GaitFacts.speed_m_s`) shows planted, non-sliding feet. The known answers of each
gait are in :func:`demo_gaits`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import quat
from ..core.character import Character, SkinnedMesh
from ..core.conventions import DEFAULT_FPS
from ..core.motion import SkeletalAnimation
from ..core.skeleton import Skeleton, global_matrices

__all__ = [
    "CREATURE_NAME",
    "FOOT_CONTACT_HEIGHT_M",
    "FOOTFALL_LABELS",
    "GaitFacts",
    "demo_character",
    "demo_gaits",
]

#: Name of the demo character.
CREATURE_NAME: str = "demo_creature"
#: Height (metres) of a planted foot (paw) joint above the ground: the paw's radius, so the skin
#: touches y = 0.
FOOT_CONTACT_HEIGHT_M: float = 0.025
#: Footfall labels in the order of :attr:`GaitFacts.feet`: left hind, left fore, right hind, right fore.
FOOTFALL_LABELS: tuple[str, ...] = ("LH", "LF", "RH", "RF")

_LEG_OF_LABEL = {"LH": "hind_left", "LF": "front_left", "RH": "hind_right", "RF": "front_right"}
_LEG_PARTS = ("upper", "lower", "ankle", "foot")
_FORWARD = np.array([0.0, 0.0, 1.0])
_HINGE_REST = np.array([1.0, 0.0, 0.0])
#: Seconds per segment of the range-of-motion animation (one axis of one joint group).
_ROM_SEGMENT_S = 0.4


@dataclass(frozen=True)
class GaitFacts:
    """The known answers of one demo gait.

    Attributes
    ----------
    name : str — the animation name (``"walk"``, ``"gallop"``).
    period_s : float — cycle length, seconds; ``period_s * fps`` frames per cycle.
    n_cycle_frames : int — frames per cycle; the animation has ``n_cycle_frames + 1`` frames,
        the last repeating the first.
    duty_factor : float — fraction of the cycle each foot is on the ground.
    feet : tuple of str, length 4 — foot joint names, order LH, LF, RH, RF (:data:`FOOTFALL_LABELS`).
    phase_offsets : tuple of float, length 4 — touchdown time of each foot of ``feet`` as a
        fraction of the cycle after the animation's start (LH touches down at 0).
    stride_m : float — distance the body would travel in one cycle (metres); the cycle itself
        is in place.
    swing_height_m : tuple of float, length 4 — highest lift of each foot above its contact height.
    contact_height_m : float — height of a planted foot joint, :data:`FOOT_CONTACT_HEIGHT_M`.
    """

    name: str
    period_s: float
    n_cycle_frames: int
    duty_factor: float
    feet: tuple[str, ...]
    phase_offsets: tuple[float, ...]
    stride_m: float
    swing_height_m: tuple[float, ...]
    contact_height_m: float = FOOT_CONTACT_HEIGHT_M

    @property
    def speed_m_s(self) -> float:
        """Forward speed at which the feet do not slide: ``stride_m / period_s``."""
        return self.stride_m / self.period_s

    @property
    def stance_length_m(self) -> float:
        """How far a stance foot moves backward relative to the body: ``stride_m * duty_factor``."""
        return self.stride_m * self.duty_factor

    def phase_of(self, foot: str) -> float:
        """Touchdown phase of ``foot`` (a joint name or a label such as ``"LF"``)."""
        if foot in FOOTFALL_LABELS:
            return self.phase_offsets[FOOTFALL_LABELS.index(foot)]
        if foot in self.feet:
            return self.phase_offsets[self.feet.index(foot)]
        raise ValueError(f"no foot {foot!r}; feet are {self.feet} or labels {FOOTFALL_LABELS}")


@dataclass(frozen=True)
class _GaitDesign:
    """Nominal parameters of a gait (the body-motion amplitudes are in :func:`_body_channels`)."""

    name: str
    period_s: float
    duty_factor: float
    phases: tuple[float, float, float, float]  # LH, LF, RH, RF
    stride_m: float
    swing_height_hind_m: float
    swing_height_front_m: float


_WALK = _GaitDesign("walk", 1.2, 0.7, (0.0, 0.25, 0.5, 0.75), 0.6, 0.06, 0.07)
_GALLOP = _GaitDesign("gallop", 0.6, 0.35, (0.0, 0.6, 0.1, 0.5), 1.2, 0.10, 0.12)
_GAITS = (_WALK, _GALLOP)

# ---------------------------------------------------------------------------------------------
# skeleton

# name, parent, rest world position (metres)
_BODY: tuple[tuple[str, str | None, tuple[float, float, float]], ...] = (
    ("root", None, (0.0, 0.52, -0.26)),
    ("spine_1", "root", (0.0, 0.535, -0.11)),
    ("spine_2", "spine_1", (0.0, 0.54, 0.04)),
    ("spine_3", "spine_2", (0.0, 0.53, 0.19)),
    ("neck_1", "spine_3", (0.0, 0.58, 0.29)),
    ("neck_2", "neck_1", (0.0, 0.66, 0.35)),
    ("head", "neck_2", (0.0, 0.73, 0.40)),
    ("tail_1", "root", (0.0, 0.55, -0.36)),
    ("tail_2", "tail_1", (0.0, 0.53, -0.48)),
    ("tail_3", "tail_2", (0.0, 0.50, -0.60)),
    ("tail_4", "tail_3", (0.0, 0.46, -0.71)),
)


@dataclass(frozen=True)
class _LegSpec:
    label: str  # LH, LF, RH, RF
    name: str  # e.g. "hind_left"
    parent: str  # body joint the upper joint hangs from
    attach: tuple[float, float, float]  # upper joint offset from the parent's rest position
    lengths: tuple[float, float, float]  # upper->lower, lower->ankle, ankle->foot
    alpha_stance: float  # tilt (radians) of the ankle segment from vertical; ankle behind foot if > 0
    alpha_swing: float  # added tilt at mid-swing
    curl_swing: float  # paw pitch (toes down) at mid-swing
    knee_forward: bool  # hind knee points forward, front elbow backward

    def joint(self, part: str) -> str:
        return f"leg_{self.name}_{part}"


def _leg_specs() -> tuple[_LegSpec, ...]:
    out = []
    for side, sx in (("left", 1.0), ("right", -1.0)):  # the creature's left is +X (it faces +Z)
        out.append(
            _LegSpec(
                label="LF" if side == "left" else "RF",
                name=f"front_{side}",
                parent="spine_3",
                attach=(0.075 * sx, -0.09, 0.03),
                lengths=(0.16, 0.30, 0.08),
                alpha_stance=0.2,
                alpha_swing=-1.3,
                curl_swing=1.2,
                knee_forward=False,
            )
        )
    for side, sx in (("left", 1.0), ("right", -1.0)):
        out.append(
            _LegSpec(
                label="LH" if side == "left" else "RH",
                name=f"hind_{side}",
                parent="root",
                attach=(0.075 * sx, -0.05, 0.0),
                lengths=(0.23, 0.23, 0.12),
                alpha_stance=0.35,
                alpha_swing=0.3,
                curl_swing=0.6,
                knee_forward=True,
            )
        )
    return tuple(out)


_LEGS = _leg_specs()


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _leg_ik(
    spec: _LegSpec, hip: np.ndarray, foot: np.ndarray, alpha: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knee and ankle positions (..., 3) and the leg-plane normal (..., 3) that put the foot joint
    at ``foot`` with the ankle segment tilted by ``alpha`` (...,) in the plane of hip, foot and +Z."""
    l1, l2, l3 = spec.lengths
    n = _normalize(np.cross(_FORWARD, foot - hip))
    up = np.cross(_FORWARD, n)
    m = np.cos(alpha)[..., None] * up - np.sin(alpha)[..., None] * _FORWARD
    ankle = foot + l3 * m
    a = ankle - hip
    dist = np.linalg.norm(a, axis=-1, keepdims=True)
    reach = (dist / (l1 + l2)).max()
    if reach > 0.97 or dist.min() < abs(l1 - l2) + 1e-3:
        raise AssertionError(f"leg {spec.name}: foot path out of reach ({reach:.3f} of full extension)")
    a_hat = a / dist
    bend = np.cross(a_hat, n) if spec.knee_forward else np.cross(n, a_hat)
    x = (l1 * l1 - l2 * l2 + dist * dist) / (2.0 * dist)
    y = np.sqrt(np.maximum(l1 * l1 - x * x, 0.0))
    knee = hip + x * a_hat + y * bend
    return knee, ankle, n


def _frame_rotation(d: np.ndarray, n: np.ndarray, d0: np.ndarray, n0: np.ndarray) -> np.ndarray:
    """World rotation (..., 4) taking the rest bone direction ``d0`` to ``d`` and the rest hinge
    axis ``n0`` to ``n`` (both pairs orthogonal)."""
    n = _normalize(n)
    d = _normalize(d - np.sum(d * n, axis=-1, keepdims=True) * n)
    m = np.stack([d, n, np.cross(d, n)], axis=-1)
    m0 = np.stack([d0, n0, np.cross(d0, n0)], axis=-1)
    return quat.from_matrix(m @ np.swapaxes(m0, -1, -2))


def _paw_direction(n: np.ndarray, curl: np.ndarray) -> np.ndarray:
    """Toe direction: +Z pitched toes-down by ``curl`` about the leg-plane normal ``n``."""
    up = np.cross(_FORWARD, n)
    return np.cos(curl)[..., None] * _FORWARD - np.sin(curl)[..., None] * up


@dataclass(frozen=True)
class _Rig:
    skeleton: Skeleton
    rest_world: np.ndarray  # (n_joints, 3)
    rest_feet: dict[str, np.ndarray]  # label -> rest foot joint position (3,)


def _build_rig() -> _Rig:
    names: list[str] = []
    parents: list[int] = []
    world: list[np.ndarray] = []
    for name, parent, pos in _BODY:
        names.append(name)
        parents.append(-1 if parent is None else names.index(parent))
        world.append(np.array(pos, dtype=float))
    rest_feet = {}
    for spec in _LEGS:
        hip = world[names.index(spec.parent)] + np.array(spec.attach)
        # the foot sits where the ankle is straight under the hip at rest
        foot = np.array([hip[0], FOOT_CONTACT_HEIGHT_M, hip[2] + spec.lengths[2] * np.sin(spec.alpha_stance)])
        knee, ankle, _ = _leg_ik(spec, hip, foot, np.array(spec.alpha_stance))
        rest_feet[spec.label] = foot
        for part, pos in zip(_LEG_PARTS, (hip, knee, ankle, foot), strict=True):
            names.append(spec.joint(part))
            parents.append(names.index(spec.parent) if part == "upper" else len(names) - 2)
            world.append(pos)
    world_arr = np.array(world)
    par = np.array(parents, dtype=np.int64)
    local = world_arr.copy()
    local[par >= 0] -= world_arr[par[par >= 0]]
    skeleton = Skeleton(
        names=tuple(names),
        parents=par,
        rest_translations=local,
        rest_rotations=quat.identity((len(names),)),
    )
    return _Rig(skeleton=skeleton, rest_world=world_arr, rest_feet=rest_feet)


# ---------------------------------------------------------------------------------------------
# gaits


def _n_cycle_frames(design: _GaitDesign, fps: float) -> int:
    return max(4, round(design.period_s * fps))


def demo_gaits(*, fps: float = DEFAULT_FPS) -> dict[str, GaitFacts]:
    """The known answers of the demo creature's gaits sampled at ``fps``.

    At 30 fps (and any rate where ``period * fps`` is whole) the periods are the nominal
    1.2 s (walk) and 0.6 s (gallop); at other rates the period is rounded to whole frames and the
    stride kept, so ``speed_m_s`` changes slightly.

    Returns
    -------
    dict of str -> GaitFacts, keys ``"walk"`` and ``"gallop"``.
    """
    _check_fps(fps)
    out = {}
    for g in _GAITS:
        n = _n_cycle_frames(g, fps)
        out[g.name] = GaitFacts(
            name=g.name,
            period_s=n / fps,
            n_cycle_frames=n,
            duty_factor=g.duty_factor,
            feet=tuple(f"leg_{_LEG_OF_LABEL[label]}_foot" for label in FOOTFALL_LABELS),
            phase_offsets=g.phases,
            stride_m=g.stride_m,
            swing_height_m=(
                g.swing_height_hind_m,
                g.swing_height_front_m,
                g.swing_height_hind_m,
                g.swing_height_front_m,
            ),
        )
    return out


def _check_fps(fps: float) -> None:
    if not (isinstance(fps, int | float) and np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps: must be a positive number, got {fps!r}")


def _hermite(p0: float, p1: float, m0: float, m1: float, s: np.ndarray) -> np.ndarray:
    s2, s3 = s * s, s * s * s
    return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1


def _foot_path(
    facts: GaitFacts, label: str, rest_foot: np.ndarray, phase: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Foot target (n, 3) and swing progress weight sin(pi s) (n,) (0 in stance) for one foot.

    Stance: on the ground, moving backward at ``stride / period`` over ``stride * duty``, centred
    on the rest foot. Swing: forward along a Hermite curve whose end tangents carry a quarter of
    the ground speed, lifted by ``swing_height * sin(pi s)``.
    """
    i = FOOTFALL_LABELS.index(label)
    duty = facts.duty_factor
    length = facts.stance_length_m
    u = (phase - facts.phase_offsets[i]) % 1.0
    stance = u < duty
    s_st = u / duty
    s_sw = np.clip((u - duty) / (1.0 - duty), 0.0, 1.0)
    z0 = rest_foot[2]
    back, front = z0 - 0.5 * length, z0 + 0.5 * length
    tangent = -0.25 * facts.stride_m * (1.0 - duty)
    z = np.where(stance, front - length * s_st, _hermite(back, front, tangent, tangent, s_sw))
    bump = np.where(stance, 0.0, np.sin(np.pi * s_sw))
    y = rest_foot[1] + facts.swing_height_m[i] * bump
    x = np.full_like(z, rest_foot[0])
    return np.stack([x, y, z], axis=-1), bump


def _euler(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """``R_y(yaw) R_x(pitch) R_z(roll)`` as quaternions (..., 4); pitch > 0 lowers the +Z end."""
    return quat.from_euler(np.stack(np.broadcast_arrays(yaw, pitch, roll), axis=-1), "yxz")


def _body_channels(name: str, p: np.ndarray, rig: _Rig) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations (n, n_joints, 4) of the body joints (legs identity) and the root's
    translation (n, 3) for gait ``name`` at cycle phases ``p`` (n,)."""
    sk = rig.skeleton
    n = p.shape[0]
    two_pi = 2.0 * np.pi
    zero = np.zeros(n)
    rot = quat.identity((n, sk.n_joints))
    root_t = np.broadcast_to(sk.rest_translations[0], (n, 3)).copy()
    j = sk.index
    if name == "walk":
        root_t[:, 1] += -0.008 * np.cos(2 * two_pi * p)  # bob: twice per cycle
        root_t[:, 0] += 0.008 * np.sin(two_pi * p)  # sideways sway toward the stance side
        rot[:, j("root")] = _euler(
            0.025 * np.sin(two_pi * p + 0.5), 0.015 * np.sin(2 * two_pi * p), 0.02 * np.sin(two_pi * p)
        )
        for k in range(1, 4):
            rot[:, j(f"spine_{k}")] = _euler(
                0.03 * np.sin(two_pi * p - 0.4 * k), zero, 0.01 * np.sin(two_pi * p - 0.4 * k)
            )
        nod = 0.05 * np.sin(2 * two_pi * p + 0.6)  # the head nods with each fore step
        rot[:, j("neck_1")] = _euler(-0.02 * np.sin(two_pi * p), 0.6 * nod, zero)
        rot[:, j("neck_2")] = _euler(zero, 0.4 * nod, zero)
        rot[:, j("head")] = _euler(zero, nod, zero)
        for k in range(1, 5):
            rot[:, j(f"tail_{k}")] = _euler(
                0.12 * (1 + 0.4 * k) * np.sin(two_pi * p - 0.7 * k),
                0.03 * np.sin(2 * two_pi * p - 0.5 * k),
                zero,
            )
    elif name == "gallop":
        root_t[:, 1] += -0.02 * np.cos(2 * two_pi * (p - 0.225))  # low at mid hind and mid fore stance
        root_t[:, 0] += 0.005 * np.sin(two_pi * p)
        # rocking: nose up while the hind legs push, nose down over the fore stance
        rot[:, j("root")] = _euler(
            0.02 * np.sin(two_pi * p), 0.07 * np.cos(two_pi * (p - 0.725)), 0.015 * np.sin(two_pi * p)
        )
        flex = 0.1 * np.sin(two_pi * p + 0.8)  # the back gathers and extends
        rot[:, j("spine_1")] = _euler(zero, flex, zero)
        rot[:, j("spine_2")] = _euler(zero, 0.3 * flex, zero)
        rot[:, j("spine_3")] = _euler(zero, -1.3 * flex, zero)
        nod = 0.1 * np.sin(two_pi * p - 1.0)
        rot[:, j("neck_1")] = _euler(zero, nod, zero)
        rot[:, j("neck_2")] = _euler(zero, 0.5 * nod, zero)
        rot[:, j("head")] = _euler(zero, -0.8 * nod, zero)  # the head stays steadier than the neck
        for k in range(1, 5):
            rot[:, j(f"tail_{k}")] = _euler(
                0.05 * np.sin(two_pi * p - 0.6 * k), 0.2 * np.sin(two_pi * p - 0.7 * k), zero
            )
    else:  # pragma: no cover - internal
        raise AssertionError(name)
    return rot, root_t


def _gait_animation(rig: _Rig, facts: GaitFacts, fps: float) -> SkeletalAnimation:
    sk = rig.skeleton
    n = facts.n_cycle_frames
    p = np.arange(n) / n
    rot, root_t = _body_channels(facts.name, p, rig)
    trans = np.broadcast_to(sk.rest_translations, (n, sk.n_joints, 3)).copy()
    trans[:, 0] = root_t
    # body first: the legs' upper joints hang from root / spine_3 at fixed offsets
    g_rot, g_pos = sk.forward_kinematics(rot, trans)
    for spec in _LEGS:
        ids = [sk.index(spec.joint(part)) for part in _LEG_PARTS]
        parent = sk.index(spec.parent)
        hip = g_pos[:, ids[0]]
        foot, bump = _foot_path(facts, spec.label, rig.rest_feet[spec.label], p)
        alpha = spec.alpha_stance + spec.alpha_swing * bump
        knee, ankle, normal = _leg_ik(spec, hip, foot, alpha)
        rw = rig.rest_world
        rest_dirs = [_normalize(rw[ids[k + 1]] - rw[ids[k]]) for k in range(3)]
        world_q = [
            _frame_rotation(knee - hip, normal, rest_dirs[0], _HINGE_REST),
            _frame_rotation(ankle - knee, normal, rest_dirs[1], _HINGE_REST),
            _frame_rotation(foot - ankle, normal, rest_dirs[2], _HINGE_REST),
            _frame_rotation(_paw_direction(normal, spec.curl_swing * bump), normal, _FORWARD, _HINGE_REST),
        ]
        parent_q = g_rot[:, parent]
        for k, jid in enumerate(ids):
            rot[:, jid] = quat.mul(quat.conjugate(parent_q), world_q[k])
            parent_q = world_q[k]
    rot = quat.unroll(rot, axis=0)
    # closed loop: the last frame repeats the first exactly
    rot = np.concatenate([rot, rot[:1]], axis=0)
    trans = np.concatenate([trans, trans[:1]], axis=0)
    return SkeletalAnimation(name=facts.name, fps=fps, local_rotations=rot, local_translations=trans)


# ---------------------------------------------------------------------------------------------
# range of motion

# group name, joints, axes (0 x, 1 y, 2 z), minimum half-range (radians)
_ROM_GROUPS: tuple[tuple[str, tuple[str, ...], tuple[int, ...], float], ...] = (
    ("spine", ("root", "spine_1", "spine_2", "spine_3"), (0, 1, 2), 0.15),
    ("neck_head", ("neck_1", "neck_2", "head"), (0, 1, 2), 0.3),
    ("tail", ("tail_1", "tail_2", "tail_3", "tail_4"), (1, 0, 2), 0.35),
    *((f"leg_{s.name}", tuple(s.joint(part) for part in _LEG_PARTS), (0, 2, 1), 0.15) for s in _LEGS),
)
# minimum range of the root translation per axis (metres): (low, high)
_ROM_ROOT_T = ((-0.05, 0.05), (-0.08, 0.04), (-0.05, 0.05))
_ROM_MARGIN = 1.25


def _sweep(u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """0 -> hi -> 0 -> lo -> 0 over u in [0, 1] with zero velocity at the ends and extremes."""
    u = u[:, None]
    bump = 0.5 * (1.0 - np.cos(4.0 * np.pi * u))
    return np.where(u < 0.5, hi * bump, lo * bump)


def _range_of_motion(rig: _Rig, gaits: list[SkeletalAnimation], fps: float) -> SkeletalAnimation:
    sk = rig.skeleton
    rv = np.concatenate([quat.to_rotvec(a.local_rotations) for a in gaits])  # rest is the identity
    dt = np.concatenate([a.local_translations[:, 0] - sk.rest_translations[0] for a in gaits])
    seg_n = max(4, round(_ROM_SEGMENT_S * fps))
    u = np.arange(seg_n) / seg_n
    rot_frames, trans_frames = [], []
    rest_t = sk.rest_translations
    for axis in (1, 0, 2):  # root translation: up/down, sideways, forward/back
        lo = min(_ROM_MARGIN * dt[:, axis].min(), _ROM_ROOT_T[axis][0])
        hi = max(_ROM_MARGIN * dt[:, axis].max(), _ROM_ROOT_T[axis][1])
        t = np.broadcast_to(rest_t, (seg_n, sk.n_joints, 3)).copy()
        t[:, 0, axis] += _sweep(u, np.array([lo]), np.array([hi]))[:, 0]
        rot_frames.append(quat.identity((seg_n, sk.n_joints)))
        trans_frames.append(t)
    for _group, joints, axes, min_amp in _ROM_GROUPS:
        ids = np.array([sk.index(name) for name in joints])
        for axis in axes:
            lo = np.minimum(_ROM_MARGIN * rv[:, ids, axis].min(axis=0), -min_amp)
            hi = np.maximum(_ROM_MARGIN * rv[:, ids, axis].max(axis=0), min_amp)
            r = np.zeros((seg_n, sk.n_joints, 3))
            r[:, ids, axis] = _sweep(u, lo, hi)
            rot_frames.append(quat.from_rotvec(r))
            trans_frames.append(np.broadcast_to(rest_t, (seg_n, sk.n_joints, 3)).copy())
    rot = np.concatenate(rot_frames + [quat.identity((1, sk.n_joints))])
    trans = np.concatenate(trans_frames + [rest_t[None]])
    return SkeletalAnimation(name="range_of_motion", fps=fps, local_rotations=rot, local_translations=trans)


# ---------------------------------------------------------------------------------------------
# skin

# owner joint, end (a joint name, or an offset from the owner's rest position), start and end radius
_BONES: tuple[tuple[str, str | tuple[float, float, float], float, float], ...] = (
    ("root", "spine_1", 0.11, 0.115),
    ("spine_1", "spine_2", 0.115, 0.12),
    ("spine_2", "spine_3", 0.12, 0.115),
    ("spine_3", "neck_1", 0.115, 0.08),
    ("neck_1", "neck_2", 0.075, 0.065),
    ("neck_2", "head", 0.065, 0.07),
    ("head", (0.0, -0.03, 0.17), 0.075, 0.03),
    ("tail_1", "tail_2", 0.045, 0.04),
    ("tail_2", "tail_3", 0.04, 0.032),
    ("tail_3", "tail_4", 0.032, 0.024),
    ("tail_4", (0.0, -0.03, -0.11), 0.024, 0.012),
    *(
        bone
        for s in _LEGS
        for bone in (
            (s.joint("upper"), s.joint("lower"), 0.055 if s.knee_forward else 0.045, 0.038),
            (s.joint("lower"), s.joint("ankle"), 0.034, 0.027),
            (s.joint("ankle"), s.joint("foot"), 0.025, 0.022),
            (s.joint("foot"), (0.0, 0.0, 0.055), FOOT_CONTACT_HEIGHT_M, 0.02),
        )
    ),
)
_MESH_SIDES = 8
_MESH_RINGS = 4
_BLEND_ZONE = 0.35
#: Base colour of the demo creature, linear RGBA (a fox orange).
_BASE_COLOR = (0.75, 0.33, 0.1, 1.0)


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _capsule(
    start: np.ndarray, end: np.ndarray, r0: float, r1: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A low-poly capsule from ``start`` to ``end``: vertices (v, 3), faces (f, 3) counter-clockwise
    seen from outside, and each vertex's position along the bone (v,) in [0, 1]."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    d = axis / length
    ref = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = _normalize(np.cross(ref, d))
    w = np.cross(d, u)
    profile = [(-r0 * np.cos(b), r0 * np.sin(b)) for b in (np.pi / 6, np.pi / 3)]
    profile += [(t * length, r0 + (r1 - r0) * t) for t in np.linspace(0.0, 1.0, _MESH_RINGS)]
    profile += [(length + r1 * np.cos(b), r1 * np.sin(b)) for b in (np.pi / 3, np.pi / 6)]
    theta = 2.0 * np.pi * np.arange(_MESH_SIDES) / _MESH_SIDES
    ring_dirs = np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * w
    verts = [start - r0 * d]
    along = [-r0]
    for t, r in profile:
        verts.extend(start + t * d + r * ring_dirs)
        along.extend([t] * _MESH_SIDES)
    verts.append(end + r1 * d)
    along.append(length + r1)
    n_rings = len(profile)
    last = 1 + n_rings * _MESH_SIDES

    def vid(i: int, j: int) -> int:
        return 1 + i * _MESH_SIDES + (j % _MESH_SIDES)

    faces = []
    for j in range(_MESH_SIDES):
        faces.append((0, vid(0, j + 1), vid(0, j)))
        for i in range(n_rings - 1):
            faces.append((vid(i, j), vid(i, j + 1), vid(i + 1, j)))
            faces.append((vid(i, j + 1), vid(i + 1, j + 1), vid(i + 1, j)))
        faces.append((vid(n_rings - 1, j), vid(n_rings - 1, j + 1), last))
    s = np.clip(np.array(along) / length, 0.0, 1.0)
    return np.array(verts), np.array(faces, dtype=np.int64), s


def _vertex_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = positions[faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # area-weighted
    vn = np.zeros_like(positions)
    for k in range(3):
        np.add.at(vn, faces[:, k], fn)
    return _normalize(vn)


def _build_mesh(rig: _Rig) -> SkinnedMesh:
    sk = rig.skeleton
    rw = rig.rest_world
    owners_of_start = {}  # joint -> the bone that starts there
    for owner, _end, _r0, _r1 in _BONES:
        owners_of_start[owner] = sk.index(owner)
    pos_parts, face_parts, joint_parts, weight_parts = [], [], [], []
    offset = 0
    for owner, end, r0, r1 in _BONES:
        j = sk.index(owner)
        start = rw[j]
        if isinstance(end, str):
            end_pos = rw[sk.index(end)]
            nxt = owners_of_start.get(end)
        else:
            end_pos = start + np.array(end)
            nxt = None
        prv = int(sk.parents[j]) if sk.parents[j] >= 0 else None
        verts, faces, s = _capsule(start, end_pos, r0, r1)
        w_prev = 0.5 * (1.0 - _smoothstep(s / _BLEND_ZONE)) if prv is not None else np.zeros_like(s)
        w_next = (
            0.5 * _smoothstep((s - (1.0 - _BLEND_ZONE)) / _BLEND_ZONE)
            if nxt is not None
            else np.zeros_like(s)
        )
        weights = np.stack([1.0 - w_prev - w_next, w_prev, w_next, np.zeros_like(s)], axis=-1)
        joints = np.tile(
            np.array([j, prv if prv is not None else 0, nxt if nxt is not None else 0, 0]), (len(s), 1)
        )
        pos_parts.append(verts)
        face_parts.append(faces + offset)
        joint_parts.append(joints)
        weight_parts.append(weights)
        offset += len(verts)
    positions = np.concatenate(pos_parts)
    faces = np.concatenate(face_parts)
    rest_m = global_matrices(sk.parents, sk.rest_rotations, sk.rest_translations, sk.rest_scales)
    return SkinnedMesh(
        name="body",
        positions=positions,
        faces=faces,
        joints=np.concatenate(joint_parts),
        weights=np.concatenate(weight_parts),
        inverse_bind_matrices=np.linalg.inv(rest_m),
        normals=_vertex_normals(positions, faces),
        base_color=np.array(_BASE_COLOR),
    )


# ---------------------------------------------------------------------------------------------


def demo_character(*, fps: float = DEFAULT_FPS) -> Character:
    """The procedural demo creature with its skin and its animations.

    Parameters
    ----------
    fps : float
        Sampling rate of the animations. At 30 fps the walk cycle has 36 frames (1.2 s) and
        the gallop 18 (0.6 s); elsewhere the periods round to whole frames (see :func:`demo_gaits`).

    Returns
    -------
    Character
        ``name`` ``"demo_creature"``; a skeleton of 27 joints (``root``, ``spine_1..3``,
        ``neck_1..2``, ``head``, ``tail_1..4``, and ``leg_{front,hind}_{left,right}_{upper,lower,
        ankle,foot}``) with identity rest rotations; one skinned mesh ``"body"`` (a capsule per
        bone, four influences, vertex normals); animations ``"walk"``, ``"gallop"`` (closed,
        in-place loops, ``n_cycle_frames + 1`` frames) and ``"range_of_motion"``.
    """
    _check_fps(fps)
    rig = _build_rig()
    facts = demo_gaits(fps=fps)
    gaits = [_gait_animation(rig, facts[g.name], float(fps)) for g in _GAITS]
    rom = _range_of_motion(rig, gaits, float(fps))
    animations = {a.name: a for a in (*gaits, rom)}
    return Character(
        name=CREATURE_NAME, skeleton=rig.skeleton, meshes=(_build_mesh(rig),), animations=animations
    )
