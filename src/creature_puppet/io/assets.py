"""Load what a puppet spec names: the character, its cyclic animations and the performer clips.

Paths in a spec are relative to the data root and must stay inside it (no absolute paths,
no ``..`` escape, symbolic links followed: :func:`resolve_in_root`). ``demo:NAME`` names an asset
that lives in code, not in a file: this module parses the name (``demo:LABEL?k=v&...``, the
parameters are numbers) and asks the ``embedded=`` provider (:class:`EmbeddedAssets`) for it;
io/ does not import :mod:`creature_puppet.demo` itself. :mod:`creature_puppet.assets` passes
the demo assets (``demo:creature``, ``demo:walk?seconds=6&cadence=1.1&seed=2``, ...), so
callers that accept specs with ``demo:`` names load through it.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Protocol
from urllib.parse import parse_qsl

import numpy as np

from ..core.character import Character
from ..core.design import DesignData
from ..core.errors import InputError
from ..core.motion import DofTable, PerformerMotion
from ..core.validate import MAX_DEMO_SECONDS, MAX_SPEC_FRAMES
from .boundary import reader_boundary

if TYPE_CHECKING:  # io imports core only; the spec is read by attribute
    from ..config import PuppetSpec

__all__ = [
    "DEFAULT_DATA_ROOT",
    "DEMO_PARAMETERS",
    "DEMO_SCHEME",
    "EmbeddedAssets",
    "default_data_root",
    "load_character",
    "load_design_data",
    "load_performer",
    "resolve",
    "resolve_in_root",
]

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


def resolve_in_root(name: str, data_root: str | Path | None, where: str) -> Path:
    """The file a spec path names inside the data root; InputError at the spec key ``where``
    for an absolute path or one that leaves the data root (after following links)."""
    root = Path(data_root if data_root is not None else default_data_root())
    p = Path(name)
    if "\x00" in name or p.is_absolute() or name.startswith(("/", "\\")) or (len(name) > 1 and name[1] == ":"):
        raise InputError(f"{name!r}: an absolute path; spec paths are relative to the data root ({root})", field=where)
    try:
        base = root.resolve()
        target = (base / p).resolve()
    except (OSError, RuntimeError) as err:
        raise InputError(f"{name!r} cannot be resolved: {err}", field=where) from None
    if not target.is_relative_to(base):
        raise InputError(f"{name!r} leaves the data root ({root}); spec paths must stay inside it", field=where)
    return root / p


#: Ranges of the ``demo:`` parameters.
_DEMO_RANGES: dict[str, tuple[float, float]] = {
    "seconds": (0.1, MAX_DEMO_SECONDS), "cadence": (0.1, 10.0), "seed": (0, 2**31 - 1), "height_m": (0.3, 5.0),
    "heading": (-1e3, 1e3),
}

#: The parameters a ``demo:`` name may carry (``demo:walk?seconds=6&seed=2``).
DEMO_PARAMETERS: tuple[str, ...] = ("seconds", "cadence", "seed", "height_m", "heading")


class EmbeddedAssets(Protocol):
    """Where ``demo:`` names come from (:class:`creature_puppet.assets.DemoAssets`).

    Both methods raise ValueError for an unknown label or parameter value; the loaders here
    turn that into an InputError naming the spec key.
    """

    def character(self, label: str, params: dict[str, float], *, fps: float) -> Character:
        """The character ``demo:LABEL?params``, animations sampled at ``fps``."""
        ...

    def performer(self, label: str, params: dict[str, float], *, fps: float) -> PerformerMotion:
        """The performer clip ``demo:LABEL?params`` at ``fps``."""
        ...


def _demo_params(name: str, where: str) -> tuple[str, dict[str, float]]:
    body = name[len(DEMO_SCHEME):]
    label, _, query = body.partition("?")
    params: dict[str, float] = {}
    for k, v in parse_qsl(query, keep_blank_values=True):
        if k not in DEMO_PARAMETERS:
            raise InputError(f"unknown demo parameter {k!r} in {name!r} (seconds, cadence, seed, height_m, heading)", field=where)
        try:
            params[k] = float(v)
        except ValueError:
            raise InputError(f"demo parameter {k}={v!r} is not a number", field=where) from None
        lo, hi = _DEMO_RANGES[k]
        if not (math.isfinite(params[k]) and lo <= params[k] <= hi):
            raise InputError(f"demo parameter {k}={v!r}: expected a number in [{lo:g}, {hi:g}]", field=where)
    return label, params


def _embedded(name: str, embedded: EmbeddedAssets | None, where: str) -> EmbeddedAssets:
    if embedded is None:
        raise InputError(
            f"{name!r} names an embedded asset; load it through creature_puppet.assets "
            "(creature_puppet.io.assets reads files only)",
            field=where,
        )
    return embedded


def load_character(name: str, data_root: str | Path | None = None, *, fps: float = 30.0, where: str = "character.file",
                   embedded: EmbeddedAssets | None = None) -> Character:
    """The character a spec names: ``demo:NAME`` from ``embedded``, or a glTF/GLB file."""
    if name.startswith(DEMO_SCHEME):
        label, params = _demo_params(name, where)
        provider = _embedded(name, embedded, where)
        try:
            return provider.character(label, params, fps=fps)
        except ValueError as e:
            raise InputError(str(e), field=where) from None
    path = resolve_in_root(name, data_root, where)
    if not path.is_file():
        raise InputError(f"no such file (data root: {data_root or default_data_root()})", path, field=None)
    from .gltf import read_gltf

    return read_gltf(path, fps=fps)


def load_performer(name: str, data_root: str | Path | None = None, *, fps: float = 30.0,
                   frames: tuple[int, int] | None = None, where: str = "performer",
                   embedded: EmbeddedAssets | None = None) -> PerformerMotion:
    """A performer clip a spec names (``demo:LABEL`` from ``embedded``, or a file), resampled
    to ``fps``; ``frames`` = [start, stop) in the clip's own frames, applied before resampling."""
    if name.startswith(DEMO_SCHEME):
        label, params = _demo_params(name, where)
        provider = _embedded(name, embedded, where)
        try:
            motion = provider.performer(label, params, fps=fps)
        except ValueError as e:
            raise InputError(str(e), field=where) from None
    else:
        path = resolve_in_root(name, data_root, where)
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


def load_design_data(spec: PuppetSpec, data_root: str | Path | None = None, *,
                     embedded: EmbeddedAssets | None = None) -> DesignData:
    """Load the character and clips that ``spec`` names (errors name the spec key); ``demo:``
    names come from ``embedded`` (see :mod:`creature_puppet.assets`)."""
    with reader_boundary(spec.source or "<spec>", "spec"):
        return _load_design_data(spec, data_root, embedded)


def _load_design_data(spec: PuppetSpec, data_root: str | Path | None, embedded: EmbeddedAssets | None) -> DesignData:
    fps = spec.parameters.fps
    character = load_character(spec.character, data_root, fps=fps, embedded=embedded)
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
    loaded = [0]  # performer frames so far: a spec listing a long clip many times is refused

    def load(clip, where: str) -> PerformerMotion:
        m = load_performer(clip.file, data_root, fps=fps, frames=clip.frames, where=where, embedded=embedded)
        loaded[0] += m.n_frames
        if loaded[0] > MAX_SPEC_FRAMES:
            raise InputError(f"the spec's clips add up to more than {MAX_SPEC_FRAMES} frames at {fps:g} fps",
                             spec.source or None, field=where)
        return m

    cyclic = []
    for k, c in enumerate(spec.cyclic):
        motion = character.motion(c.animation, table)
        for q, clip in enumerate(c.performer):
            cyclic.append((c, motion, load(clip, f"cyclic[{k}].performer[{q}]")))
    perf_range = tuple(load(c, f"range_of_motion.performer[{k}]") for k, c in enumerate(spec.performer_range))
    non_cyclic = tuple(load(c, f"non_cyclic.performer[{k}]") for k, c in enumerate(spec.non_cyclic))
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
