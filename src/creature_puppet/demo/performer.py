"""A procedural 15-joint demo performer, generated in code (no files).

The performer is forward kinematics over a small human skeleton with rigid bones (every
parent-child distance is constant) driven by joint-angle channels: a pelvis frame (the torso
joint, turned by the heading), a chest frame (spine lean, side bend, twist) carrying the neck,
head and shoulders, and two-segment arms and legs (shoulder/hip: flexion, abduction, twist;
elbow/knee: flexion). Positions are metres, Y up, facing +Z at heading 0, the performer's left at +X.

Conventions of the demo:

* ``height_m`` is the head joint's height above the foot joints when standing upright. All
  bones scale with it. (The performer calibration estimates height from the leg length, with
  the proportions of real mocap rigs: 1.45 m for this performer at 1.7 m.)
* The foot joints are ankles: a planted foot joint is at ``ankle_height(height_m)``
  (0.08 m at 1.7 m) above the ground plane y = 0, never below it.
* The performer moves in place, as in front of a sensor: the torso joint stays above the
  origin (x = z = 0) and only moves up and down; planted feet do not slide.
* Script segments are ``(label, seconds)``; frame ``k`` (time ``k / fps``) carries the label of
  the segment whose time span holds it. Neighbouring segments cross-fade over ``blend_s``
  (0.3 s) centred on their boundary, so nothing jumps. Rhythmic motions (walk, run, wave) keep
  one time base across segments, so a walk flows into a walk with a raised arm without a skip.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..core.conventions import DEFAULT_FPS, PERFORMER_JOINTS, REFERENCE_HEIGHT_M
from ..core.motion import PerformerMotion

__all__ = [
    "DEFAULT_SCRIPT",
    "PERFORMER_LABELS",
    "RUN_STEPS_PER_S",
    "WALK_STEPS_PER_S",
    "ankle_height",
    "demo_performer",
    "demo_performer_clip",
]

#: Steps per second of the walk at cadence 1 (a stride, two steps, takes 1 / 0.9 s).
WALK_STEPS_PER_S: float = 1.8
#: Steps per second of the run at cadence 1.
RUN_STEPS_PER_S: float = 2.8
#: Every label a script may use.
PERFORMER_LABELS: tuple[str, ...] = (
    "walk",
    "run",
    "stand",
    "raise_arm",
    "raise_left_arm",
    "raise_both_arms",
    "walk_raise_arm",
    "bend_knees",
    "wave",
)
#: The script of :func:`demo_performer` when none is given: (label, seconds).
DEFAULT_SCRIPT: tuple[tuple[str, float], ...] = (
    ("walk", 4.0),
    ("run", 3.0),
    ("stand", 2.0),
    ("walk_raise_arm", 3.0),
    ("bend_knees", 2.0),
    ("stand", 1.0),
)

# Bone lengths as fractions of the standing height (head joint above the foot joints); the
# vertical chain shin + thigh + hip drop + spine + neck/head sums to 1.
_SHIN = 0.2625
_THIGH = 0.2625
_HIP_DROP = 0.10  # torso joint above the hip joints
_HIP_HALF_WIDTH = 0.055
_SPINE = 0.24  # torso joint to neck joint
_NECK_HEAD = 0.135  # neck joint to head joint
_SHOULDER_HALF_WIDTH = 0.105
_SHOULDER_DROP = 0.03  # shoulders below the neck joint
_UPPER_ARM = 0.17
_FOREARM = 0.16  # elbow to hand joint
_ANKLE_HEIGHT = 0.08 / REFERENCE_HEIGHT_M  # foot (ankle) joint above the ground
_GRAVITY = 9.81

# the angle channels (radians) every motion generator may set; missing ones are 0
_CHANNELS: tuple[str, ...] = (
    "spine_pitch",  # chest lean forward (+)
    "spine_roll",  # chest side bend toward the performer's left (+)
    "spine_yaw",  # chest twist toward the left (+)
    "head_pitch",  # head nod forward (+)
    "head_yaw",  # head turn toward the left (+)
    *(f"{s}_{c}" for s in "lr" for c in ("sh_flex", "sh_abd", "sh_twist", "elbow")),
    *(f"{s}_{c}" for s in "lr" for c in ("hip_base", "hip_lift", "knee_base", "knee_lift", "hip_abd")),
    "hop",  # extra height of the torso during a flight phase, metres
)
# channels that the seeded noise perturbs (upper body only, so planted feet stay exact)
_NOISY: tuple[str, ...] = (
    "spine_pitch",
    "spine_roll",
    "spine_yaw",
    "head_pitch",
    "head_yaw",
    "l_sh_flex",
    "r_sh_flex",
    "l_sh_abd",
    "r_sh_abd",
    "l_elbow",
    "r_elbow",
)

_Channels = dict[str, np.ndarray]


def ankle_height(height_m: float = REFERENCE_HEIGHT_M) -> float:
    """Height (metres) of a planted foot joint of the demo performer of standing height ``height_m``."""
    return _ANKLE_HEIGHT * height_m


# ---------------------------------------------------------------------------------------------
# motion generators: (t global seconds, tau seconds into the segment, segment length, cadence)


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


#: Seconds an arm takes to go up (and down) in the raise and wave motions.
_RAISE_S = 0.6


def _envelope(tau: np.ndarray, dur: float) -> np.ndarray:
    """0 -> 1 over the first ``_RAISE_S`` of a segment, 1 while it lasts, 1 -> 0 over its last
    ``_RAISE_S``; a segment shorter than twice that only gets part of the way."""
    return _smoothstep(tau / _RAISE_S) * _smoothstep((dur - tau) / _RAISE_S)


def _lift(psi: np.ndarray, stance: float) -> np.ndarray:
    """Swing bump sin^2(pi s) over the swing part ``[stance, 1)`` of a leg's phase, 0 in stance."""
    s = np.clip((psi % 1.0 - stance) / (1.0 - stance), 0.0, 1.0)
    return np.sin(np.pi * s) ** 2


def _stand(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    two_pi = 2.0 * np.pi
    c: _Channels = {
        "spine_pitch": 0.01 + 0.01 * np.sin(two_pi * 0.27 * t),  # breathing
        "spine_roll": 0.015 * np.sin(two_pi * 0.19 * t),  # slight sway
        "spine_yaw": 0.01 * np.sin(two_pi * 0.13 * t + 1.0),
        "head_yaw": 0.05 * np.sin(two_pi * 0.11 * t),
        "head_pitch": 0.02 * np.sin(two_pi * 0.07 * t),
    }
    for s in "lr":
        c[f"{s}_sh_abd"] = np.full_like(t, 0.1)
        c[f"{s}_sh_flex"] = 0.03 * np.sin(two_pi * 0.19 * t + (0.0 if s == "l" else 2.0))
        c[f"{s}_elbow"] = np.full_like(t, 0.12)
        c[f"{s}_knee_base"] = np.full_like(t, 0.03)
        c[f"{s}_hip_base"] = np.full_like(t, 0.015)
    return c


def _walk(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    """Walking in place: each leg 60 % of the stride on the ground, arms swing opposite."""
    two_pi = 2.0 * np.pi
    phi = 0.5 * WALK_STEPS_PER_S * cadence * t  # strides
    c = _stand(t, tau, dur, cadence)
    for s, offset in (("l", 0.0), ("r", 0.5)):
        lift = _lift(phi + offset, 0.6)  # the left leg is highest at phi = 0.8, the right at 0.3
        c[f"{s}_hip_lift"] = 0.55 * lift
        c[f"{s}_knee_lift"] = 1.0 * lift
        c[f"{s}_knee_base"] = np.full_like(t, 0.06)
        c[f"{s}_hip_base"] = np.full_like(t, 0.03)
        # an arm is forward while the opposite knee is up
        swing = np.cos(two_pi * (phi - (0.3 if s == "l" else 0.8)))
        c[f"{s}_sh_flex"] = 0.3 * swing
        c[f"{s}_elbow"] = 0.25 + 0.1 * swing
        c[f"{s}_sh_abd"] = np.full_like(t, 0.08)
    c["spine_yaw"] = -0.04 * np.cos(two_pi * (phi - 0.3))  # shoulders follow the arms
    c["spine_roll"] = 0.02 * np.sin(two_pi * (phi - 0.05))
    c["spine_pitch"] = np.full_like(t, 0.03)
    c["head_pitch"] = 0.02 * np.cos(2.0 * two_pi * phi)
    c["head_yaw"] = np.zeros_like(t)  # strictly periodic at the stride
    return c


def _run(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    """Running in place: high knees, each leg 35 % of the stride on the ground, two flight phases."""
    two_pi = 2.0 * np.pi
    rate = 0.5 * RUN_STEPS_PER_S * cadence  # strides per second
    phi = rate * t
    stance = 0.35
    c = _stand(t, tau, dur, cadence)
    for s, offset in (("l", 0.0), ("r", 0.5)):
        lift = _lift(phi + offset, stance)
        c[f"{s}_hip_lift"] = 1.0 * lift
        c[f"{s}_knee_lift"] = 1.5 * lift
        c[f"{s}_knee_base"] = np.full_like(t, 0.16)
        c[f"{s}_hip_base"] = np.full_like(t, 0.08)
        swing = np.cos(two_pi * (phi - (0.175 if s == "l" else 0.675)))
        c[f"{s}_sh_flex"] = 0.2 + 0.55 * swing
        c[f"{s}_elbow"] = 1.4 + 0.15 * swing
        c[f"{s}_sh_abd"] = np.full_like(t, 0.12)
    # flight while both feet are up: phi mod 0.5 in [stance, 0.5)
    flight = 0.5 - stance
    u = np.clip(((phi % 0.5) - stance) / flight, 0.0, 1.0)
    t_flight = flight / rate
    c["hop"] = (_GRAVITY * t_flight**2 / 8.0) * 4.0 * u * (1.0 - u)
    c["spine_pitch"] = np.full_like(t, 0.1)
    c["spine_yaw"] = -0.08 * np.cos(two_pi * (phi - 0.175))
    c["spine_roll"] = 0.02 * np.sin(two_pi * phi)
    c["head_pitch"] = -0.05 + 0.02 * np.cos(2.0 * two_pi * phi)
    c["head_yaw"] = np.zeros_like(t)
    return c


def _raise(c: _Channels, side: str, env: np.ndarray) -> _Channels:
    """Blend arm ``side`` of ``c`` toward straight up by ``env`` (0..1)."""
    up = {"sh_flex": 2.85, "sh_abd": 0.2, "sh_twist": 0.0, "elbow": 0.05}
    for k, v in up.items():
        key = f"{side}_{k}"
        base = c.get(key, np.zeros_like(env))
        c[key] = base * (1.0 - env) + v * env
    return c


def _raise_arm(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    return _raise(_stand(t, tau, dur, cadence), "r", _envelope(tau, dur))


def _raise_left_arm(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    return _raise(_stand(t, tau, dur, cadence), "l", _envelope(tau, dur))


def _raise_both_arms(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    env = _envelope(tau, dur)
    return _raise(_raise(_stand(t, tau, dur, cadence), "l", env), "r", env)


def _walk_raise_arm(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    c = _raise(_walk(t, tau, dur, cadence), "r", _envelope(tau, dur))
    c["spine_yaw"] = c["spine_yaw"] * 0.5
    return c


def _bend_knees(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    """Squats that fit the segment (about one per 2 s / cadence): feet stay flat and in place
    (knee flexion is twice the hip flexion, and thigh and shin are equally long)."""
    n_squats = max(1, round(dur * cadence / 2.0))
    squat_s = dur / n_squats
    # full depth (0.9 rad of hip flexion) unless the squat is too quick for it: <= 1.5 rad/s
    amplitude = min(0.9, 1.5 * squat_s / np.pi)
    depth = np.sin(np.pi * np.clip(tau, 0.0, dur) / squat_s) ** 2
    c = _stand(t, tau, dur, cadence)
    hip = 0.015 + amplitude * depth
    for s in "lr":
        c[f"{s}_hip_base"] = hip
        c[f"{s}_knee_base"] = 2.0 * hip
        c[f"{s}_sh_flex"] = 1.3 / 0.9 * amplitude * depth  # arms forward for balance
        c[f"{s}_elbow"] = 0.12 + 0.2 / 0.9 * amplitude * depth
    c["spine_pitch"] = 0.01 + 0.55 / 0.9 * amplitude * depth
    c["head_pitch"] = -0.35 / 0.9 * amplitude * depth  # keeps looking ahead
    return c


def _wave(t: np.ndarray, tau: np.ndarray, dur: float, cadence: float) -> _Channels:
    """The right arm out to the side, forearm up, waving from the elbow (1.5 waves/s)."""
    env = _envelope(tau, dur)
    c = _stand(t, tau, dur, cadence)
    wave = np.sin(2.0 * np.pi * 1.5 * cadence * t)
    target = {"sh_abd": 1.45, "sh_flex": 0.15, "sh_twist": np.pi / 2, "elbow": 1.5 + 0.35 * wave}
    for k, v in target.items():
        key = f"r_{k}"
        base = c.get(key, np.zeros_like(t))
        c[key] = base * (1.0 - env) + v * env
    c["head_yaw"] = c["head_yaw"] * (1.0 - env) - 0.3 * env  # looks toward the hand
    return c


_GENERATORS: dict[str, Callable[[np.ndarray, np.ndarray, float, float], _Channels]] = {
    "walk": _walk,
    "run": _run,
    "stand": _stand,
    "raise_arm": _raise_arm,
    "raise_left_arm": _raise_left_arm,
    "raise_both_arms": _raise_both_arms,
    "walk_raise_arm": _walk_raise_arm,
    "bend_knees": _bend_knees,
    "wave": _wave,
}
assert tuple(_GENERATORS) == PERFORMER_LABELS


# ---------------------------------------------------------------------------------------------
# forward kinematics


def _rx(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _ry(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rz(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _apply(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", r, np.broadcast_to(v, r.shape[:-1]))


def _fk(c: _Channels, height_m: float, heading_rad: float, *, lifted: bool = True) -> dict[str, np.ndarray]:
    """World positions (n, 3) of the 15 joints, torso joint at the origin.

    ``lifted=False`` leaves out the swing lift of the legs (the pose a planted leg would have).
    """
    h = height_m
    n = c["hop"].shape[0]
    pelvis = _ry(np.full(n, heading_rad))
    chest = pelvis @ _ry(c["spine_yaw"]) @ _rx(c["spine_pitch"]) @ _rz(-c["spine_roll"])
    p: dict[str, np.ndarray] = {"torso": np.zeros((n, 3))}
    p["neck"] = _apply(chest, np.array([0.0, _SPINE * h, 0.0]))
    head = chest @ _ry(c["head_yaw"]) @ _rx(c["head_pitch"])
    p["head"] = p["neck"] + _apply(head, np.array([0.0, _NECK_HEAD * h, 0.0]))
    for s, sign in (("l", 1.0), ("r", -1.0)):
        sh = p["neck"] + _apply(chest, np.array([sign * _SHOULDER_HALF_WIDTH * h, -_SHOULDER_DROP * h, 0.0]))
        upper = (
            chest @ _rz(sign * c[f"{s}_sh_abd"]) @ _rx(-c[f"{s}_sh_flex"]) @ _ry(sign * c[f"{s}_sh_twist"])
        )
        elbow = sh + _apply(upper, np.array([0.0, -_UPPER_ARM * h, 0.0]))
        fore = upper @ _rx(-c[f"{s}_elbow"])
        p[f"{s}_shoulder"] = sh
        p[f"{s}_elbow"] = elbow
        p[f"{s}_hand"] = elbow + _apply(fore, np.array([0.0, -_FOREARM * h, 0.0]))
        hip_flex = c[f"{s}_hip_base"] + (c[f"{s}_hip_lift"] if lifted else 0.0)
        knee_flex = c[f"{s}_knee_base"] + (c[f"{s}_knee_lift"] if lifted else 0.0)
        hip = _apply(pelvis, np.array([sign * _HIP_HALF_WIDTH * h, -_HIP_DROP * h, 0.0]))
        thigh = pelvis @ _rz(sign * c[f"{s}_hip_abd"]) @ _rx(-hip_flex)
        knee = hip + _apply(thigh, np.array([0.0, -_THIGH * h, 0.0]))
        shin = thigh @ _rx(knee_flex)
        p[f"{s}_hip"] = hip
        p[f"{s}_knee"] = knee
        p[f"{s}_foot"] = knee + _apply(shin, np.array([0.0, -_SHIN * h, 0.0]))
    return p


# ---------------------------------------------------------------------------------------------


def _smooth_noise(rng: np.random.Generator, t: np.ndarray, std: float) -> np.ndarray:
    """A smooth random signal of standard deviation ``std``: three sinusoids of 0.15-0.8 Hz."""
    freq = rng.uniform(0.15, 0.8, size=3)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=3)
    return std * np.sqrt(2.0 / 3.0) * np.sin(2.0 * np.pi * freq * t[:, None] + phase).sum(axis=1)


def _check_script(script: Sequence[tuple[str, float]]) -> list[tuple[str, float]]:
    out = []
    for i, item in enumerate(script):
        try:
            label, seconds = item
        except (TypeError, ValueError):
            raise ValueError(f"script[{i}]: expected a (label, seconds) pair, got {item!r}") from None
        if label not in _GENERATORS:
            raise ValueError(f"script[{i}]: unknown label {label!r}; known: {', '.join(PERFORMER_LABELS)}")
        seconds = float(seconds)
        if not (np.isfinite(seconds) and seconds > 0):
            raise ValueError(f"script[{i}]: seconds must be a positive number, got {seconds!r}")
        out.append((label, seconds))
    if not out:
        raise ValueError("script: needs at least one (label, seconds) segment")
    return out


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a positive number, got {value!r}")
    return value


def demo_performer(
    script: Sequence[tuple[str, float]] | None = None,
    *,
    fps: float = DEFAULT_FPS,
    seed: int = 0,
    height_m: float = REFERENCE_HEIGHT_M,
    cadence: float = 1.0,
    heading_rad: float = 0.0,
    noise_rad: float = 0.01,
    blend_s: float = 0.3,
) -> PerformerMotion:
    """A procedural performer acting out ``script``, with a label per frame.

    Parameters
    ----------
    script : sequence of (str, float), optional
        Segments ``(label, seconds)``; labels from :data:`PERFORMER_LABELS`. Default
        :data:`DEFAULT_SCRIPT` (walk 4 s, run 3 s, stand 2 s, walk_raise_arm 3 s, bend_knees 2 s,
        stand 1 s).
    fps : float
        Frame rate; frame ``k`` is at ``k / fps`` seconds.
    seed : int
        Seed of the small smooth noise on the upper body (spine, head, arms).
    height_m : float
        Standing height, head joint above the foot joints (see the module notes); bones scale with it.
    cadence : float
        Multiplies the rate of the rhythmic motions: walk (1.8 steps/s at 1), run (2.8 steps/s),
        the wave, and the number of squats of ``bend_knees`` (one per 2 s at 1).
    heading_rad : float
        Facing angle about +Y (0 faces +Z, pi/2 faces +X); ``PerformerMotion.heading()`` returns it.
    noise_rad : float
        Standard deviation of the upper-body angle noise, radians (0 for none).
    blend_s : float
        Length of the cross-fade between segments, centred on each boundary.

    Returns
    -------
    PerformerMotion
        ``positions`` of shape (n_frames, 15, 3), n_frames = round(total seconds * fps),
        ``name`` ``"demo_performer"``, ``labels`` one per frame.
    """
    segments = _check_script(DEFAULT_SCRIPT if script is None else script)
    fps = _positive("fps", fps)
    height_m = _positive("height_m", height_m)
    cadence = _positive("cadence", cadence)
    if not (np.isfinite(blend_s) and blend_s >= 0):
        raise ValueError(f"blend_s: must be >= 0, got {blend_s!r}")
    if not (np.isfinite(noise_rad) and noise_rad >= 0):
        raise ValueError(f"noise_rad: must be >= 0, got {noise_rad!r}")
    ends = np.cumsum([sec for _, sec in segments])
    starts = ends - np.array([sec for _, sec in segments])
    bounds = np.round(np.concatenate([[0.0], ends]) * fps).astype(np.int64)
    n_frames = int(bounds[-1])
    if n_frames < 1:
        raise ValueError(f"script: {ends[-1]} s at {fps} fps is less than one frame")
    t = np.arange(n_frames) / fps
    # partition of unity: segment i fades in around its start and out around its end
    half = 0.5 * blend_s

    def rise(edge: float) -> np.ndarray:
        if half == 0:
            return (t >= edge).astype(float)
        return _smoothstep((t - (edge - half)) / blend_s)

    channels = {k: np.zeros(n_frames) for k in _CHANNELS}
    for i, (label, seconds) in enumerate(segments):
        w_in = np.ones(n_frames) if i == 0 else rise(starts[i])
        w_out = np.zeros(n_frames) if i == len(segments) - 1 else rise(ends[i])
        w = w_in - w_out
        if not np.any(w > 0):
            continue
        gen = _GENERATORS[label](t, t - starts[i], seconds, cadence)
        for k, v in gen.items():
            channels[k] += w * v
    rng = np.random.default_rng(seed)
    if noise_rad > 0:
        for k in _NOISY:
            channels[k] = channels[k] + _smooth_noise(rng, t, noise_rad)
    pos = _fk(channels, height_m, heading_rad)
    planted = _fk(channels, height_m, heading_rad, lifted=False)
    # the lower planted-pose foot stands on the ground; a flight phase adds its hop
    support = np.minimum(planted["l_foot"][:, 1], planted["r_foot"][:, 1])
    lift = ankle_height(height_m) - support + channels["hop"]
    out = np.stack([pos[name] for name in PERFORMER_JOINTS], axis=1)
    out[:, :, 1] += lift[:, None]
    labels = tuple(label for i, (label, _) in enumerate(segments) for _ in range(bounds[i + 1] - bounds[i]))
    return PerformerMotion(positions=out, fps=fps, name="demo_performer", labels=labels)


def demo_performer_clip(
    label: str,
    seconds: float,
    *,
    fps: float = DEFAULT_FPS,
    cadence: float = 1.0,
    seed: int = 0,
    height_m: float = REFERENCE_HEIGHT_M,
    heading_rad: float = 0.0,
    noise_rad: float = 0.01,
) -> PerformerMotion:
    """One motion ``label`` for ``seconds``: the performer clip a designer pairs with a creature
    cycle (``"walk"`` with the creature's walk, ``"run"`` with its gallop). Same parameters as
    :func:`demo_performer`; ``name`` is ``"demo_performer:<label>"``."""
    m = demo_performer(
        [(label, seconds)],
        fps=fps,
        seed=seed,
        height_m=height_m,
        cadence=cadence,
        heading_rad=heading_rad,
        noise_rad=noise_rad,
    )
    return PerformerMotion(positions=m.positions, fps=m.fps, name=f"demo_performer:{label}", labels=m.labels)
