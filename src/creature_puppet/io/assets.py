"""Load what a puppet spec names: the character, its cyclic animations and the performer clips.

Paths in a spec are relative to the data root unless absolute. ``demo:NAME`` names the
embedded procedural assets: ``demo:creature`` (the demo character) and ``demo:LABEL`` for a
procedural performer clip (``walk``, ``run``, ``stand``, ``raise_arm``, ``wave``, ...), with
optional parameters ``demo:walk?seconds=6&cadence=1.1&seed=2``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import parse_qsl

import numpy as np

from ..config import CyclicPair, PuppetSpec
from ..core.character import Character
from ..core.errors import InputError
from ..core.motion import CharacterMotion, DofTable, PerformerMotion

DEMO_SCHEME = "demo:"
#: Where real data is looked for when no data root is given.
DEFAULT_DATA_ROOT = Path("..") / "shared" / "data"


def default_data_root() -> Path:
    """``$CREATURE_PUPPET_DATA`` if set, else ``../shared/data``."""
    env = os.environ.get("CREATURE_PUPPET_DATA")
    return Path(env) if env else DEFAULT_DATA_ROOT


def resolve(name: str, data_root: str | Path | None) -> Path:
    """The file a spec path names (absolute, or relative to the data root)."""
    p = Path(name)
    if p.is_absolute():
        return p
    return Path(data_root if data_root is not None else default_data_root()) / p


def _demo_params(name: str, where: str) -> tuple[str, dict[str, float]]:
    body = name[len(DEMO_SCHEME):]
    label, _, query = body.partition("?")
    params: dict[str, float] = {}
    for k, v in parse_qsl(query, keep_blank_values=True):
        if k not in ("seconds", "cadence", "seed", "height_m", "heading"):
            raise InputError(f"unknown demo parameter {k!r} in {name!r} (seconds, cadence, seed, height_m, heading)", field=where)
        try:
            params[k] = float(v)
        except ValueError:
            raise InputError(f"demo parameter {k}={v!r} is not a number", field=where) from None
    return label, params


def load_character(name: str, data_root: str | Path | None = None, *, fps: float = 30.0, where: str = "character.file") -> Character:
    """The character a spec names (``demo:creature`` or a glTF/GLB file)."""
    if name.startswith(DEMO_SCHEME):
        label, _ = _demo_params(name, where)
        if label != "creature":
            raise InputError(f"unknown demo character {name!r} (there is demo:creature)", field=where)
        from ..demo import demo_character

        return demo_character(fps=fps)
    path = resolve(name, data_root)
    if not path.is_file():
        raise InputError(f"no such file (data root: {data_root or default_data_root()})", path, field=None)
    from .gltf import read_gltf

    return read_gltf(path, fps=fps)


def load_performer(name: str, data_root: str | Path | None = None, *, fps: float = 30.0,
                   frames: tuple[int, int] | None = None, where: str = "performer") -> PerformerMotion:
    """A performer clip a spec names, resampled to ``fps``; ``frames`` = [start, stop) in the
    file's own frames, applied before resampling."""
    if name.startswith(DEMO_SCHEME):
        label, params = _demo_params(name, where)
        from ..demo import demo_performer_clip

        seconds = params.pop("seconds", 6.0)
        seed = int(params.pop("seed", 0))
        if "heading" in params:
            params["heading_rad"] = params.pop("heading")
        try:
            motion = demo_performer_clip(label, seconds, fps=fps, seed=seed, **params)
        except ValueError as e:
            raise InputError(str(e), field=where) from None
    else:
        path = resolve(name, data_root)
        if not path.is_file():
            raise InputError(f"no such file (data root: {data_root or default_data_root()})", path)
        from .performer import read_performer

        motion = read_performer(path)
    if frames is not None:
        if frames[1] > motion.n_frames:
            raise InputError(f"frames {list(frames)} past the clip's {motion.n_frames} frames", field=where)
        motion = motion.slice(*frames)
    if abs(motion.fps - fps) > 1e-9:
        motion = motion.resample(fps)
    return motion


@dataclass(frozen=True, eq=False)
class DesignData:
    """A spec with everything it names loaded, at the spec's internal rate.

    Attributes
    ----------
    spec : PuppetSpec
    character : Character
    table : DofTable — DOFs with ranges (from the range animations, plus the margin).
    range_dofs : ndarray of shape (n_frames, n_dofs) — the character's range-of-motion data
        (the range animations and the cyclic ones).
    cyclic : tuple of (CyclicPair, CharacterMotion, PerformerMotion)
    performer_range : tuple of PerformerMotion — the performer's range-of-motion clips.
    non_cyclic : tuple of PerformerMotion — clips of the background class.
    """

    spec: PuppetSpec
    character: Character
    table: DofTable
    range_dofs: np.ndarray
    cyclic: tuple[tuple[CyclicPair, CharacterMotion, PerformerMotion], ...]
    performer_range: tuple[PerformerMotion, ...]
    non_cyclic: tuple[PerformerMotion, ...]


def load_design_data(spec: PuppetSpec, data_root: str | Path | None = None) -> DesignData:
    """Load the character and clips that ``spec`` names (errors name the spec key)."""
    fps = spec.parameters.fps
    character = load_character(spec.character, data_root, fps=fps)
    try:
        range_names = list(spec.character_range_animations) or list(character.animations)
        for c in spec.cyclic:
            character.animation(c.animation)
        for n in range_names:
            character.animation(n)
    except ValueError as e:
        raise InputError(str(e), spec.source) from None
    if not range_names:
        raise InputError("the character has no animations to take ranges from", spec.source, field="character.file")
    # ranges cover the range animations and the cyclic ones (the graph plays those unclamped);
    # a DOF is active when it moves in one of them (the designed animations: one that moves only
    # in, say, a Death animation has no range to map into)
    names = list(dict.fromkeys(range_names + [c.animation for c in spec.cyclic]))
    every = character.dof_table(margin=spec.range_margin)
    table = character.dof_table(names, margin=spec.range_margin)
    if table.names != every.names:  # translated joints differ: use the full set of DOFs
        table = DofTable.for_skeleton(
            character.skeleton, [character.animation(n) for n in names], margin=spec.range_margin,
            translated_joints=sorted({int(j) for j in every.joints[every.is_translation]}),
        )
    range_dofs = np.concatenate([character.motion(n, table).dofs for n in names])
    cyclic = []
    for k, c in enumerate(spec.cyclic):
        motion = character.motion(c.animation, table)
        for q, clip in enumerate(c.performer):
            perf = load_performer(clip.file, data_root, fps=fps, frames=clip.frames, where=f"cyclic[{k}].performer[{q}]")
            cyclic.append((c, motion, perf))
    perf_range = tuple(
        load_performer(c.file, data_root, fps=fps, frames=c.frames, where=f"range_of_motion.performer[{k}]")
        for k, c in enumerate(spec.performer_range)
    )
    non_cyclic = tuple(
        load_performer(c.file, data_root, fps=fps, frames=c.frames, where=f"non_cyclic.performer[{k}]")
        for k, c in enumerate(spec.non_cyclic)
    )
    if not perf_range:
        # lacking a range-of-motion recording, the pool of non-cyclic clips stands in (SPEC)
        perf_range = non_cyclic
    return DesignData(
        spec=spec,
        character=character,
        table=table,
        range_dofs=range_dofs,
        cyclic=tuple(cyclic),
        performer_range=perf_range,
        non_cyclic=non_cyclic,
    )
