"""The model container: a zip holding ``model.json`` (metadata) and ``arrays.npz`` (named
arrays), versioned, never a pickle; plus array (de)serialisation of characters.

Layout of a ``.puppet`` file::

    model.json   {"format": "creature-puppet/model", "version": 2, ...}
    arrays.npz   numpy arrays by name, loaded with allow_pickle=False
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ..core.character import Character, SkinnedMesh
from ..core.errors import InputError
from ..core.motion import SkeletalAnimation
from ..core.skeleton import Skeleton
from .files import atomic_write

MODEL_FORMAT = "creature-puppet/model"
#: 2: typed model facts (``facts`` in model.json, ``facts/*`` arrays).
MODEL_VERSION = 2


def write_archive(path: str | Path, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Write a model container atomically (a failed write leaves no file)."""
    meta = {"format": MODEL_FORMAT, "version": MODEL_VERSION, **meta}
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    with atomic_write(path, "wb") as f, zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("model.json", json.dumps(meta, indent=1, sort_keys=False))
        z.writestr("arrays.npz", buf.getvalue())


def read_archive(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read a model container; InputError naming the file and what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise InputError("no such file", path)
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            for need in ("model.json", "arrays.npz"):
                if need not in names:
                    raise InputError(f"not a creature-puppet model: {need} missing", path)
            meta = json.loads(z.read("model.json"))
            data = z.read("arrays.npz")
    except zipfile.BadZipFile:
        raise InputError("not a creature-puppet model (not a zip container)", path) from None
    except json.JSONDecodeError as e:
        raise InputError(f"model.json is not valid JSON: {e.msg}", path, line=e.lineno) from None
    if meta.get("format") != MODEL_FORMAT:
        raise InputError(f"not a creature-puppet model (format {meta.get('format')!r})", path, field="format")
    if meta.get("version") != MODEL_VERSION:
        raise InputError(f"model version {meta.get('version')!r}; this creature-puppet reads version {MODEL_VERSION} "
                         "(train the model again)", path, field="version")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except ValueError as e:
        raise InputError(f"arrays.npz: {e}", path) from None
    return meta, arrays


def require(arrays: dict[str, np.ndarray], key: str, source: str = "model") -> np.ndarray:
    """``arrays[key]`` or an InputError naming the missing key."""
    if key not in arrays:
        raise InputError(f"missing array {key!r}", source)
    return arrays[key]


def character_to_arrays(character: Character, animations: list[str] | None = None) -> tuple[dict, dict[str, np.ndarray]]:
    """A character (skeleton, meshes, the named animations) as JSON metadata and arrays."""
    sk = character.skeleton
    arrays: dict[str, np.ndarray] = {
        "character/parents": sk.parents,
        "character/rest_translations": sk.rest_translations,
        "character/rest_rotations": sk.rest_rotations,
        "character/rest_scales": sk.rest_scales,
    }
    meshes = []
    for k, m in enumerate(character.meshes):
        p = f"character/mesh{k}/"
        arrays[p + "positions"] = m.positions.astype(np.float32)
        arrays[p + "faces"] = m.faces.astype(np.int32)
        arrays[p + "joints"] = m.joints.astype(np.int32)
        arrays[p + "weights"] = m.weights.astype(np.float32)
        arrays[p + "inverse_bind_matrices"] = m.inverse_bind_matrices
        arrays[p + "base_color"] = m.base_color
        if m.normals is not None:
            arrays[p + "normals"] = m.normals.astype(np.float32)
        if m.uvs is not None:
            arrays[p + "uvs"] = m.uvs.astype(np.float32)
        if m.texture_png is not None:
            arrays[p + "texture"] = np.frombuffer(m.texture_png, dtype=np.uint8)
        meshes.append({"name": m.name, "texture_mime": m.texture_mime})
    names = list(character.animations) if animations is None else animations
    anims = []
    for k, n in enumerate(names):
        a = character.animations[n]
        p = f"character/anim{k}/"
        arrays[p + "local_rotations"] = a.local_rotations
        arrays[p + "local_translations"] = a.local_translations
        if a.local_scales is not None:
            arrays[p + "local_scales"] = a.local_scales
        anims.append({"name": n, "fps": a.fps, "source_duration_s": a.source_duration_s})
    meta = {"name": character.name, "joints": list(sk.names), "meshes": meshes, "animations": anims}
    return meta, arrays


def character_from_arrays(meta: dict, arrays: dict[str, np.ndarray], source: str = "model") -> Character:
    """Inverse of :func:`character_to_arrays`."""
    try:
        sk = Skeleton(
            names=tuple(meta["joints"]),
            parents=require(arrays, "character/parents", source),
            rest_translations=require(arrays, "character/rest_translations", source),
            rest_rotations=require(arrays, "character/rest_rotations", source),
            rest_scales=require(arrays, "character/rest_scales", source),
        )
        meshes = []
        for k, m in enumerate(meta["meshes"]):
            p = f"character/mesh{k}/"
            tex = arrays.get(p + "texture")
            meshes.append(
                SkinnedMesh(
                    name=m["name"],
                    positions=require(arrays, p + "positions", source).astype(float),
                    faces=require(arrays, p + "faces", source),
                    joints=require(arrays, p + "joints", source),
                    weights=require(arrays, p + "weights", source).astype(float),
                    inverse_bind_matrices=require(arrays, p + "inverse_bind_matrices", source),
                    normals=None if p + "normals" not in arrays else arrays[p + "normals"].astype(float),
                    uvs=None if p + "uvs" not in arrays else arrays[p + "uvs"].astype(float),
                    base_color=require(arrays, p + "base_color", source),
                    texture_png=None if tex is None else tex.tobytes(),
                    texture_mime=m.get("texture_mime", "image/png"),
                )
            )
        anims = {}
        for k, a in enumerate(meta["animations"]):
            p = f"character/anim{k}/"
            anims[a["name"]] = SkeletalAnimation(
                name=a["name"],
                fps=a["fps"],
                local_rotations=require(arrays, p + "local_rotations", source),
                local_translations=require(arrays, p + "local_translations", source),
                local_scales=arrays.get(p + "local_scales"),
                source_duration_s=a.get("source_duration_s"),
            )
        return Character(name=meta["name"], skeleton=sk, meshes=tuple(meshes), animations=anims)
    except (KeyError, TypeError) as e:
        raise InputError(f"character metadata lacks {e}", source, field="character") from None
    except ValueError as e:
        raise InputError(str(e), source, field="character") from None


def dof_table_to_arrays(table) -> tuple[dict, dict[str, np.ndarray]]:
    """A DofTable as metadata (names) and arrays."""
    arrays = {
        "dofs/joints": table.joints,
        "dofs/components": table.components,
        "dofs/is_translation": table.is_translation,
        "dofs/lower": table.lower,
        "dofs/upper": table.upper,
        "dofs/active": table.active,
    }
    return {"names": list(table.names)}, arrays


def dof_table_from_arrays(meta: dict, arrays: dict[str, np.ndarray], source: str = "model"):
    """Inverse of :func:`dof_table_to_arrays`."""
    from ..core.motion import DofTable

    try:
        return DofTable(
            names=tuple(meta["names"]),
            **{k: require(arrays, f"dofs/{k}", source) for k in ("joints", "components", "is_translation", "lower", "upper", "active")},
        )
    except (KeyError, ValueError) as e:
        raise InputError(f"DOF table: {e}", source, field="dofs") from None
