"""glTF 2.0 characters: read ``.glb``/``.gltf`` into a :class:`~creature_puppet.core.Character`,
summarise a file cheaply, and write a character back as a binary ``.glb``.

glTF already uses this package's conventions (metres, seconds, radians, Y up, right-handed,
+Z forward); the one conversion is the quaternion order: glTF stores ``xyzw``, our arrays are
``wxyz``, swapped here on reading and on writing.

Reading is a small numpy decoder over ``json`` + ``struct`` (pygltflib parses 30-200x slower,
see LIBRARIES.md); writing uses pygltflib, imported only when writing (its import alone
takes ~0.15 s). Reading maps the file as follows.

* **Skeleton**: every node that some skin lists as a joint, plus all ancestors of those
  nodes, so that world transforms are exact. Joints are in node-index order when that lists
  parents first (as files written by :func:`write_glb` do), otherwise in depth-first order of
  the node tree. A node ``matrix`` is decomposed to translation, rotation and scale. Missing
  or repeated node names get ``node_{index}`` / ``{name}_node{index}``.
* **Meshes**: one :class:`~creature_puppet.core.SkinnedMesh` per triangle primitive
  (modes TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN; point and line primitives are skipped) of
  every skinned mesh node, joint indices remapped to skeleton indices, weights normalised to
  sum 1, inverse bind matrices over all skeleton joints (joints outside the skin get the
  inverse of their rest world matrix). A mesh node without a skin that hangs below a
  skeleton node (RobotExpressive's rigid body parts) becomes a mesh bound with weight 1 to
  that nearest skeleton node, its vertices moved to their rest world positions. Meshes not
  attached to the skeleton are ignored. More than 4 influences (``JOINTS_1``...) keep the 4
  largest weights. Morph targets are ignored (base shape). ``positions`` are the file's
  bind-pose vertices in mesh space and ``skin()`` gives world positions as a glTF viewer
  would; skinning the rest pose reproduces ``positions`` only where the file's node rest
  pose is its bind pose (the Fox: yes; the Quaternius animals and RobotExpressive's skinned
  hands were bound in another pose, and their skin matrices scale mesh space by 100-350).
* **Animations**: translation, rotation and scale channels with LINEAR (slerp for
  rotations), STEP and CUBICSPLINE samplers, sampled at ``t = t_start + k / fps`` for
  ``k = 0 .. floor(duration * fps)`` where ``[t_start, t_start + duration]`` is the range of
  all key times of the animation (``t_start`` is 0 in ordinary files; a last key within
  1/1000 of a frame of a whole frame counts as reaching it, so float32 key times written at
  ``k / fps`` read back with all their frames); before the first and
  after the last key a channel holds its end value. Joints without a channel keep their rest
  values. Channels that target nodes outside the skeleton, and ``weights`` channels, are ignored.

Bad files raise :class:`~creature_puppet.core.errors.InputError` naming the file and the
JSON path of the offending element (``accessors[3]``, ``meshes[0].primitives[1]``...).
"""

from __future__ import annotations

import base64
import binascii
import json
import os
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple
from urllib.parse import unquote, unquote_to_bytes

import numpy as np

from ..core import quat
from ..core.character import Character, SkinnedMesh
from ..core.conventions import DEFAULT_FPS
from ..core.errors import InputError
from ..core.motion import SkeletalAnimation
from ..core.skeleton import Skeleton, global_matrices
from .files import write_bytes_atomic

__all__ = ["gltf_summary", "read_gltf", "write_glb"]

_GLB_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942

_COMPONENT_DTYPES: dict[int, np.dtype] = {
    5120: np.dtype("<i1"),
    5121: np.dtype("<u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
# type -> (rows, columns); a vector is one column
_TYPE_SHAPES: dict[str, tuple[int, int]] = {
    "SCALAR": (1, 1),
    "VEC2": (2, 1),
    "VEC3": (3, 1),
    "VEC4": (4, 1),
    "MAT2": (2, 2),
    "MAT3": (3, 3),
    "MAT4": (4, 4),
}
# extensions that change nothing this reader relies on
_SUPPORTED_REQUIRED_EXTENSIONS = frozenset({"KHR_mesh_quantization"})
_TRIANGLES, _TRIANGLE_STRIP, _TRIANGLE_FAN = 4, 5, 6
_FRAME_SLACK = 1e-3  # fraction of a frame: float32 key times still reach the last whole frame


# --------------------------------------------------------------------------------------------
# reading: container, buffers, accessors
# --------------------------------------------------------------------------------------------


class _Document:
    """A parsed glTF file: its JSON, its buffers (loaded on demand) and decoded accessors."""

    def __init__(self, path: str | os.PathLike[str]):
        self.path = Path(path)
        data = self.path.read_bytes()
        self._bin: bytes | None = None
        self.is_glb = data[:4] == _GLB_MAGIC or self.path.suffix.lower() == ".glb"
        if self.is_glb:
            text = self._parse_glb(data)
        else:
            text = data
        try:
            doc = json.loads(text.decode("utf-8"))
        except UnicodeDecodeError as err:
            raise InputError(f"JSON is not UTF-8: {err}", self.path) from None
        except json.JSONDecodeError as err:
            raise InputError(f"invalid JSON: {err.msg} (column {err.colno})", self.path, line=err.lineno) from None
        if not isinstance(doc, dict):
            raise InputError("the JSON top level must be an object", self.path)
        self.json: dict[str, Any] = doc
        version = str(self.get_dict(doc, "asset", "asset").get("version", ""))
        if not version.startswith("2."):
            raise InputError(f"unsupported glTF version {version!r}, expected 2.x", self.path, field="asset.version")
        required = set(doc.get("extensionsRequired", [])) - _SUPPORTED_REQUIRED_EXTENSIONS
        if required:
            raise InputError(f"unsupported required extensions: {sorted(required)}", self.path, field="extensionsRequired")
        self._buffers: dict[int, memoryview] = {}
        self._accessors: dict[int, np.ndarray] = {}

    # ---- container ----

    def _parse_glb(self, data: bytes) -> bytes:
        path = self.path
        if len(data) < 12:
            raise InputError(f"truncated GLB: the header needs 12 bytes, the file has {len(data)}", path, field="header")
        magic, version, length = struct.unpack_from("<4sII", data, 0)
        if magic != _GLB_MAGIC:
            raise InputError(f"not a GLB file: magic {magic!r}, expected {_GLB_MAGIC!r}", path, field="header.magic")
        if version != 2:
            raise InputError(f"unsupported GLB container version {version}, expected 2", path, field="header.version")
        if length > len(data):
            raise InputError(
                f"truncated GLB: the header says {length} bytes, the file has {len(data)}", path, field="header.length"
            )
        if length < len(data):
            raise InputError(
                f"the header says {length} bytes but the file has {len(data)} (trailing data)", path, field="header.length"
            )
        offset, index = 12, 0
        json_chunk: bytes | None = None
        while offset < length:
            where = f"chunks[{index}]"
            if offset + 8 > length:
                raise InputError(f"truncated GLB: chunk header at byte {offset} is cut off", path, field=where)
            chunk_length, chunk_type = struct.unpack_from("<II", data, offset)
            start = offset + 8
            if start + chunk_length > length:
                raise InputError(
                    f"truncated GLB: chunk of {chunk_length} bytes at byte {offset} runs past the end "
                    f"({length - start} bytes left)",
                    path,
                    field=where,
                )
            body = data[start : start + chunk_length]
            if index == 0:
                if chunk_type != _CHUNK_JSON:
                    raise InputError("the first GLB chunk must be JSON", path, field=where)
                json_chunk = body
            elif chunk_type == _CHUNK_BIN and self._bin is None:
                self._bin = body
            offset = start + chunk_length  # chunk lengths include their padding
            index += 1
        if json_chunk is None:
            raise InputError("GLB has no JSON chunk", path, field="chunks[0]")
        return json_chunk

    # ---- JSON helpers ----

    def error(self, message: str, where: str) -> InputError:
        return InputError(message, self.path, field=where)

    def get_dict(self, obj: dict, key: str, where: str) -> dict:
        value = obj.get(key)
        if not isinstance(value, dict):
            raise self.error("missing or not an object", where)
        return value

    def item(self, kind: str, index: Any, where: str) -> dict:
        """``self.json[kind][index]``, or an InputError at ``where`` if it does not exist."""
        items = self.json.get(kind, [])
        if not isinstance(index, int) or isinstance(index, bool) or not (0 <= index < len(items)):
            raise self.error(f"refers to {kind}[{index}], but the file has {len(items)} {kind}", where)
        value = items[index]
        if not isinstance(value, dict):
            raise self.error("must be an object", f"{kind}[{index}]")
        return value

    def items(self, kind: str) -> list[dict]:
        value = self.json.get(kind, [])
        if not isinstance(value, list):
            raise self.error("must be an array", kind)
        return value

    # ---- buffers ----

    def _read_uri(self, uri: str, where: str) -> bytes:
        if uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep:
                raise self.error("malformed data: URI (no comma)", where)
            if head.endswith(";base64"):
                try:
                    return base64.b64decode(payload, validate=True)
                except binascii.Error as err:
                    raise self.error(f"bad base64 in data: URI: {err}", where) from None
            return unquote_to_bytes(payload)
        if "://" in uri:
            raise self.error(f"external URL {uri[:60]!r} is not supported (only files beside the .gltf)", where)
        file = self.path.parent / unquote(uri)
        try:
            return file.read_bytes()
        except OSError as err:
            raise self.error(f"cannot read {str(file)!r}: {err.strerror or err}", where) from None

    def buffer(self, index: int, where: str) -> memoryview:
        if index in self._buffers:
            return self._buffers[index]
        buf = self.item("buffers", index, where)
        where = f"buffers[{index}]"
        length = buf.get("byteLength")
        if not isinstance(length, int) or length < 0:
            raise self.error("byteLength must be a non-negative integer", where)
        uri = buf.get("uri")
        if uri is None:
            if not (self.is_glb and index == 0) or self._bin is None:
                raise self.error("has no uri and there is no GLB BIN chunk to hold it", where)
            data = self._bin
        elif not isinstance(uri, str):
            raise self.error("uri must be a string", f"{where}.uri")
        else:
            data = self._read_uri(uri, f"{where}.uri")
        if len(data) < length:
            raise self.error(f"byteLength is {length} but only {len(data)} bytes are there", where)
        view = memoryview(data)[:length]
        self._buffers[index] = view
        return view

    def buffer_view(self, index: Any, where: str) -> tuple[memoryview, int | None]:
        """Bytes of ``bufferViews[index]`` and its byteStride (None if tightly packed)."""
        bv = self.item("bufferViews", index, where)
        where = f"bufferViews[{index}]"
        buf = self.buffer(bv.get("buffer", -1), f"{where}.buffer")
        offset = bv.get("byteOffset", 0)
        length = bv.get("byteLength")
        if not isinstance(offset, int) or offset < 0 or not isinstance(length, int) or length < 0:
            raise self.error("byteOffset and byteLength must be non-negative integers", where)
        if offset + length > len(buf):
            raise self.error(
                f"bytes {offset}..{offset + length} run past the end of buffers[{bv.get('buffer')}] ({len(buf)} bytes)",
                where,
            )
        stride = bv.get("byteStride")
        if stride is not None and (not isinstance(stride, int) or not 4 <= stride <= 252):
            raise self.error(f"byteStride must be an integer in 4..252, got {stride!r}", where)
        return buf[offset : offset + length], stride

    # ---- accessors ----

    def _elements(
        self,
        view_index: Any,
        byte_offset: Any,
        dtype: np.dtype,
        count: int,
        rows: int,
        cols: int,
        where: str,
        *,
        allow_stride: bool = True,
    ) -> np.ndarray:
        """Copy ``count`` elements out of a buffer view, shape (count, rows, cols)."""
        view, stride = self.buffer_view(view_index, f"{where}.bufferView")
        if not allow_stride:
            stride = None
        if not isinstance(byte_offset, int) or byte_offset < 0:
            raise self.error(f"byteOffset must be a non-negative integer, got {byte_offset!r}", where)
        size = dtype.itemsize
        col_stride = rows * size
        if cols > 1:  # matrix columns start on 4-byte boundaries
            col_stride += -col_stride % 4
        element = col_stride * cols
        stride = stride or element
        if count == 0:
            return np.zeros((0, rows, cols), dtype=dtype)
        need = byte_offset + stride * (count - 1) + element
        if need > len(view):
            raise self.error(
                f"{count} elements of {element} bytes (stride {stride}) from byteOffset {byte_offset} need "
                f"{need} bytes, but bufferViews[{view_index}] has {len(view)}",
                where,
            )
        arr = np.ndarray(
            shape=(count, cols, rows), dtype=dtype, buffer=view, offset=byte_offset, strides=(stride, col_stride, size)
        )
        return np.ascontiguousarray(arr.transpose(0, 2, 1))

    def accessor(self, index: Any, where: str) -> np.ndarray:
        """Decode ``accessors[index]``.

        Returns an array of shape (count,) for SCALAR, (count, n) for VECn and (count, n, n)
        for MATn (row, column: the file's column-major order undone); integer components
        keep their integer type unless ``normalized``, which maps them to floats in [0, 1]
        or [-1, 1].
        """
        if isinstance(index, int) and index in self._accessors:
            return self._accessors[index]
        acc = self.item("accessors", index, where)
        where = f"accessors[{index}]"
        dtype = _COMPONENT_DTYPES.get(acc.get("componentType"))  # type: ignore[arg-type]
        if dtype is None:
            raise self.error(f"unsupported componentType {acc.get('componentType')!r}", f"{where}.componentType")
        shape = _TYPE_SHAPES.get(acc.get("type"))  # type: ignore[arg-type]
        if shape is None:
            raise self.error(f"unsupported type {acc.get('type')!r}", f"{where}.type")
        rows, cols = shape
        count = acc.get("count")
        if not isinstance(count, int) or count < 0:
            raise self.error(f"count must be a non-negative integer, got {count!r}", f"{where}.count")
        if "bufferView" in acc:
            arr = self._elements(acc["bufferView"], acc.get("byteOffset", 0), dtype, count, rows, cols, where)
        else:
            arr = np.zeros((count, rows, cols), dtype=dtype)
        sparse = acc.get("sparse")
        if sparse is not None:
            arr = self._apply_sparse(arr, sparse, dtype, rows, cols, f"{where}.sparse")
        if acc.get("normalized", False):
            if dtype.kind == "f":
                raise self.error("normalized is only allowed for integer components", f"{where}.normalized")
            info = np.iinfo(dtype)
            arr = arr.astype(np.float64) / info.max
            if info.min < 0:
                arr = np.maximum(arr, -1.0)
        if cols == 1:
            arr = arr[:, :, 0] if rows > 1 else arr[:, 0, 0]
        if isinstance(index, int):
            self._accessors[index] = arr
        return arr

    def _apply_sparse(
        self, arr: np.ndarray, sparse: Any, dtype: np.dtype, rows: int, cols: int, where: str
    ) -> np.ndarray:
        if not isinstance(sparse, dict):
            raise self.error("must be an object", where)
        n = sparse.get("count")
        if not isinstance(n, int) or n < 1:
            raise self.error(f"count must be a positive integer, got {n!r}", f"{where}.count")
        ind = sparse.get("indices")
        val = sparse.get("values")
        if not isinstance(ind, dict) or not isinstance(val, dict):
            raise self.error("needs indices and values objects", where)
        idx_dtype = _COMPONENT_DTYPES.get(ind.get("componentType"))  # type: ignore[arg-type]
        if idx_dtype is None or idx_dtype.kind != "u":
            raise self.error(f"unsupported componentType {ind.get('componentType')!r}", f"{where}.indices.componentType")
        idx = self._elements(
            ind.get("bufferView"), ind.get("byteOffset", 0), idx_dtype, n, 1, 1, f"{where}.indices", allow_stride=False
        ).reshape(n)
        values = self._elements(
            val.get("bufferView"), val.get("byteOffset", 0), dtype, n, rows, cols, f"{where}.values", allow_stride=False
        )
        if idx.size and int(idx.max()) >= arr.shape[0]:
            raise self.error(f"index {int(idx.max())} is out of range for {arr.shape[0]} elements", f"{where}.indices")
        arr = arr.copy()
        arr[idx.astype(np.int64)] = values
        return arr

    def float_accessor(self, index: Any, where: str, *, types: tuple[str, ...]) -> np.ndarray:
        """Decode an accessor that must be one of ``types``, as float64."""
        acc = self.item("accessors", index, where)
        if acc.get("type") not in types:
            raise self.error(f"expected an accessor of type {' or '.join(types)}, accessors[{index}] is {acc.get('type')!r}", where)
        return np.asarray(self.accessor(index, where), dtype=np.float64)

    def int_accessor(self, index: Any, where: str, *, types: tuple[str, ...]) -> np.ndarray:
        """Decode an unsigned-integer accessor that must be one of ``types``, as int64."""
        acc = self.item("accessors", index, where)
        if acc.get("type") not in types:
            raise self.error(f"expected an accessor of type {' or '.join(types)}, accessors[{index}] is {acc.get('type')!r}", where)
        if acc.get("componentType") not in (5121, 5123, 5125) or acc.get("normalized", False):
            raise self.error(
                f"accessors[{index}] must hold unsigned integers (componentType 5121, 5123 or 5125), "
                f"has {acc.get('componentType')!r}",
                where,
            )
        return np.asarray(self.accessor(index, where), dtype=np.int64)


# --------------------------------------------------------------------------------------------
# reading: nodes and skeleton
# --------------------------------------------------------------------------------------------


def _trs_matrix(t: np.ndarray, r_wxyz: np.ndarray, s: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = quat.to_matrix(r_wxyz) * s[None, :]
    m[:3, 3] = t
    return m


def _decompose(m: np.ndarray, doc: _Document, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A node matrix (4, 4) -> translation, rotation (wxyz), scale; InputError if it has shear."""
    if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0], atol=1e-6):
        raise doc.error("matrix is not affine (last row must be 0 0 0 1)", where)
    t = m[:3, 3].copy()
    basis = m[:3, :3]
    s = np.linalg.norm(basis, axis=0)
    if np.any(s < 1e-12):
        raise doc.error("matrix has a zero scale and cannot be decomposed to TRS", where)
    if np.linalg.det(basis) < 0:
        s[0] = -s[0]
    rot = basis / s[None, :]
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-4):
        raise doc.error("matrix has shear and cannot be decomposed to TRS (glTF requires it)", where)
    return t, quat.from_matrix(rot), s


def _vector(doc: _Document, node: dict, key: str, default: list[float], where: str) -> np.ndarray:
    value = node.get(key, default)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.shape != (len(default),) or not np.all(np.isfinite(arr)):
        raise doc.error(f"expected {len(default)} finite numbers, got {value!r}", f"{where}.{key}")
    return arr


class _NodeTree:
    """Parents, local rest TRS and rest world matrices of every node of a document."""

    def __init__(self, doc: _Document):
        nodes = doc.items("nodes")
        n = len(nodes)
        self.n = n
        self.parent = np.full(n, -1, dtype=np.int64)
        self.children: list[list[int]] = [[] for _ in range(n)]
        self.t = np.zeros((n, 3))
        self.r = np.zeros((n, 4))
        self.s = np.ones((n, 3))
        for i, node in enumerate(nodes):
            where = f"nodes[{i}]"
            if not isinstance(node, dict):
                raise doc.error("must be an object", where)
            for c in node.get("children", []):
                if not isinstance(c, int) or not 0 <= c < n or c == i:
                    raise doc.error(f"child {c!r} is not a node of this file", f"{where}.children")
                if self.parent[c] >= 0:
                    raise doc.error(f"node {c} has two parents ({self.parent[c]} and {i})", f"{where}.children")
                self.parent[c] = i
                self.children[i].append(c)
            if "matrix" in node:
                m = _vector(doc, node, "matrix", [0.0] * 16, where).reshape(4, 4).T  # column-major
                self.t[i], self.r[i], self.s[i] = _decompose(m, doc, f"{where}.matrix")
            else:
                self.t[i] = _vector(doc, node, "translation", [0.0, 0.0, 0.0], where)
                r = _vector(doc, node, "rotation", [0.0, 0.0, 0.0, 1.0], where)
                if np.linalg.norm(r) < 1e-6:
                    raise doc.error("rotation must be a unit quaternion", f"{where}.rotation")
                self.r[i] = quat.normalize(r[[3, 0, 1, 2]])
                self.s[i] = _vector(doc, node, "scale", [1.0, 1.0, 1.0], where)
        # depth-first order over the forest; any node left over sits on a cycle
        self.preorder: list[int] = []
        stack = [i for i in range(n - 1, -1, -1) if self.parent[i] < 0]
        while stack:
            i = stack.pop()
            self.preorder.append(i)
            stack.extend(reversed(self.children[i]))
        if len(self.preorder) != n:
            bad = sorted(set(range(n)) - set(self.preorder))
            raise doc.error(f"the node hierarchy has a cycle through nodes {bad[:5]}", "nodes")
        self.world = np.empty((n, 4, 4))
        for i in self.preorder:
            local = _trs_matrix(self.t[i], self.r[i], self.s[i])
            p = self.parent[i]
            self.world[i] = local if p < 0 else self.world[p] @ local

    def ancestors(self, i: int) -> list[int]:
        out = []
        p = int(self.parent[i])
        while p >= 0:
            out.append(p)
            p = int(self.parent[p])
        return out


def _unique_names(doc: _Document, order: list[int]) -> list[str]:
    nodes = doc.items("nodes")
    seen: set[str] = set()
    names = []
    for i in order:
        name = nodes[i].get("name")
        name = name if isinstance(name, str) and name else f"node_{i}"
        if name in seen:
            name = f"{name}_node{i}"
        seen.add(name)
        names.append(name)
    return names


def _build_skeleton(doc: _Document, tree: _NodeTree) -> tuple[Skeleton, list[int]]:
    """Skeleton of the skin joints and their ancestors; also the node index of each joint."""
    chosen: set[int] = set()
    for si, skin in enumerate(doc.items("skins")):
        joints = skin.get("joints") if isinstance(skin, dict) else None
        if not isinstance(joints, list) or not joints:
            raise doc.error("joints must be a non-empty array of node indices", f"skins[{si}].joints")
        for j in joints:
            if not isinstance(j, int) or not 0 <= j < tree.n:
                raise doc.error(f"joint {j!r} is not a node of this file", f"skins[{si}].joints")
            chosen.add(j)
            chosen.update(tree.ancestors(j))
    by_index = sorted(chosen)
    position = {node: k for k, node in enumerate(by_index)}
    if all(tree.parent[i] < 0 or position[int(tree.parent[i])] < position[i] for i in by_index):
        order = by_index
    else:
        order = [i for i in tree.preorder if i in chosen]
    index = {node: k for k, node in enumerate(order)}
    parents = np.array([-1 if tree.parent[i] < 0 else index[int(tree.parent[i])] for i in order], dtype=np.int64)
    skeleton = Skeleton(
        names=tuple(_unique_names(doc, order)),
        parents=parents,
        rest_translations=tree.t[order].reshape(-1, 3),
        rest_rotations=tree.r[order].reshape(-1, 4),
        rest_scales=tree.s[order].reshape(-1, 3),
    )
    return skeleton, order


# --------------------------------------------------------------------------------------------
# reading: meshes
# --------------------------------------------------------------------------------------------


def _faces(doc: _Document, prim: dict, n_vertices: int, where: str) -> np.ndarray | None:
    mode = prim.get("mode", _TRIANGLES)
    if mode not in (_TRIANGLES, _TRIANGLE_STRIP, _TRIANGLE_FAN):
        return None
    if "indices" in prim:
        idx = doc.int_accessor(prim["indices"], f"{where}.indices", types=("SCALAR",))
    else:
        idx = np.arange(n_vertices, dtype=np.int64)
    if idx.size and int(idx.max()) >= n_vertices:
        raise doc.error(f"vertex index {int(idx.max())} is out of range for {n_vertices} vertices", f"{where}.indices")
    if mode == _TRIANGLES:
        if idx.size % 3:
            raise doc.error(f"a TRIANGLES primitive needs a multiple of 3 indices, got {idx.size}", where)
        return idx.reshape(-1, 3)
    k = np.arange(max(idx.size - 2, 0))
    if mode == _TRIANGLE_STRIP:
        return np.stack([idx[k], idx[k + 1 + k % 2], idx[k + 2 - k % 2]], axis=1)
    return np.stack([idx[k + 1], idx[k + 2], np.full(k.size, idx[0] if idx.size else 0)], axis=1)


def _influences(doc: _Document, attrs: dict, n_vertices: int, where: str) -> tuple[np.ndarray, np.ndarray]:
    """JOINTS_n / WEIGHTS_n -> the 4 largest influences per vertex, weights summing to 1."""
    joints, weights = [], []
    k = 0
    while f"JOINTS_{k}" in attrs or f"WEIGHTS_{k}" in attrs:
        if f"JOINTS_{k}" not in attrs or f"WEIGHTS_{k}" not in attrs:
            raise doc.error(f"JOINTS_{k} and WEIGHTS_{k} must come together", f"{where}.attributes")
        j = doc.int_accessor(attrs[f"JOINTS_{k}"], f"{where}.attributes.JOINTS_{k}", types=("VEC4",))
        w = doc.float_accessor(attrs[f"WEIGHTS_{k}"], f"{where}.attributes.WEIGHTS_{k}", types=("VEC4",))
        for name, a in ((f"JOINTS_{k}", j), (f"WEIGHTS_{k}", w)):
            if a.shape[0] != n_vertices:
                raise doc.error(f"has {a.shape[0]} elements for {n_vertices} vertices", f"{where}.attributes.{name}")
        joints.append(j)
        weights.append(w)
        k += 1
    if not joints:
        raise doc.error("a skinned mesh primitive needs JOINTS_0 and WEIGHTS_0", f"{where}.attributes")
    j = np.concatenate(joints, axis=1)
    w = np.concatenate(weights, axis=1)
    if np.any(w < 0) or not np.all(np.isfinite(w)):
        raise doc.error("weights must be finite and non-negative", f"{where}.attributes.WEIGHTS_0")
    if j.shape[1] > 4:
        top = np.argsort(-w, axis=1, kind="stable")[:, :4]
        j = np.take_along_axis(j, top, axis=1)
        w = np.take_along_axis(w, top, axis=1)
    total = w.sum(axis=1, keepdims=True)
    if np.any(total <= 0):
        bad = int(np.flatnonzero(total[:, 0] <= 0)[0])
        raise doc.error(f"vertex {bad} has only zero weights", f"{where}.attributes.WEIGHTS_0")
    return j, w / total


def _texture(doc: _Document, material: dict, where: str) -> tuple[bytes | None, str, int]:
    """Base-colour image bytes, MIME type and TEXCOORD set of a material (None if absent)."""
    pbr = material.get("pbrMetallicRoughness", {})
    info = pbr.get("baseColorTexture") if isinstance(pbr, dict) else None
    if not isinstance(info, dict):
        return None, "image/png", 0
    where = f"{where}.pbrMetallicRoughness.baseColorTexture"
    tex = doc.item("textures", info.get("index"), f"{where}.index")
    source = tex.get("source")
    if source is None:
        return None, "image/png", 0
    image = doc.item("images", source, f"textures[{info.get('index')}].source")
    iwhere = f"images[{source}]"
    mime = image.get("mimeType")
    if "bufferView" in image:
        data = bytes(doc.buffer_view(image["bufferView"], f"{iwhere}.bufferView")[0])
    elif isinstance(image.get("uri"), str):
        uri = image["uri"]
        data = doc._read_uri(uri, f"{iwhere}.uri")
        if mime is None and uri.startswith("data:"):
            mime = uri[5:].split(";", 1)[0].split(",", 1)[0] or None
        if mime is None:
            mime = "image/jpeg" if uri.lower().endswith((".jpg", ".jpeg")) else "image/png"
    else:
        raise doc.error("needs a bufferView or a uri", iwhere)
    texcoord = info.get("texCoord", 0)
    return data, str(mime or "image/png"), int(texcoord) if isinstance(texcoord, int) else 0


def _primitive_mesh(
    doc: _Document,
    prim: dict,
    where: str,
    name: str,
    ibm: np.ndarray,
    skin_joints: np.ndarray | None,
    rigid: tuple[int, np.ndarray] | None,
) -> SkinnedMesh | None:
    """One primitive -> SkinnedMesh; ``skin_joints`` maps skin-local to skeleton joints, or
    ``rigid`` = (skeleton joint, 4x4 rest world matrix of the mesh node) for an unskinned mesh."""
    if not isinstance(prim, dict) or not isinstance(prim.get("attributes"), dict):
        raise doc.error("a primitive needs an attributes object", where)
    attrs = prim["attributes"]
    if "POSITION" not in attrs:
        raise doc.error("a primitive needs a POSITION attribute", f"{where}.attributes")
    pos = doc.float_accessor(attrs["POSITION"], f"{where}.attributes.POSITION", types=("VEC3",))
    nv = pos.shape[0]
    faces = _faces(doc, prim, nv, where)
    if faces is None:
        return None
    normals = None
    if "NORMAL" in attrs:
        normals = doc.float_accessor(attrs["NORMAL"], f"{where}.attributes.NORMAL", types=("VEC3",))
    base_color = np.ones(4)
    texture, mime, texcoord = None, "image/png", 0
    if "material" in prim:
        mwhere = f"materials[{prim['material']}]"
        material = doc.item("materials", prim["material"], f"{where}.material")
        pbr = material.get("pbrMetallicRoughness", {})
        if isinstance(pbr, dict) and "baseColorFactor" in pbr:
            base_color = _vector(doc, pbr, "baseColorFactor", [1.0, 1.0, 1.0, 1.0], f"{mwhere}.pbrMetallicRoughness")
        texture, mime, texcoord = _texture(doc, material, mwhere)
    uvs = None
    if f"TEXCOORD_{texcoord}" in attrs:
        uvs = doc.float_accessor(attrs[f"TEXCOORD_{texcoord}"], f"{where}.attributes.TEXCOORD_{texcoord}", types=("VEC2",))
    for attr, arr in (("NORMAL", normals), (f"TEXCOORD_{texcoord}", uvs)):
        if arr is not None and arr.shape[0] != nv:
            raise doc.error(f"has {arr.shape[0]} elements for {nv} vertices", f"{where}.attributes.{attr}")
    if skin_joints is not None:
        local, weights = _influences(doc, attrs, nv, where)
        if local.size and int(local.max()) >= skin_joints.size:
            raise doc.error(
                f"joint index {int(local.max())} is out of range for a skin of {skin_joints.size} joints",
                f"{where}.attributes.JOINTS_0",
            )
        joints = skin_joints[local]
    else:
        assert rigid is not None
        joint, world = rigid
        pos = pos @ world[:3, :3].T + world[:3, 3]
        if normals is not None:
            normals = normals @ np.linalg.inv(world[:3, :3])
            normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        if np.linalg.det(world[:3, :3]) < 0:
            faces = faces[:, ::-1]
        joints = np.zeros((nv, 4), dtype=np.int64)
        joints[:, 0] = joint
        weights = np.zeros((nv, 4))
        weights[:, 0] = 1.0
    return SkinnedMesh(
        name=name,
        positions=pos,
        faces=faces,
        joints=joints,
        weights=weights,
        inverse_bind_matrices=ibm,
        normals=normals,
        uvs=uvs,
        base_color=base_color,
        texture_png=texture,
        texture_mime=mime,
    )


def _build_meshes(doc: _Document, tree: _NodeTree, skeleton: Skeleton, order: list[int]) -> list[SkinnedMesh]:
    index = {node: k for k, node in enumerate(order)}
    rest_world = global_matrices(skeleton.parents, skeleton.rest_rotations, skeleton.rest_translations, skeleton.rest_scales)
    rest_inverse = np.linalg.inv(rest_world)
    out: list[SkinnedMesh] = []
    for ni, node in enumerate(doc.items("nodes")):
        if "mesh" not in node:
            continue
        mesh = doc.item("meshes", node["mesh"], f"nodes[{ni}].mesh")
        mwhere = f"meshes[{node['mesh']}]"
        prims = mesh.get("primitives")
        if not isinstance(prims, list):
            raise doc.error("primitives must be an array", f"{mwhere}.primitives")
        skin_joints = None
        rigid = None
        ibm = rest_inverse
        if "skin" in node:
            skin = doc.item("skins", node["skin"], f"nodes[{ni}].skin")
            swhere = f"skins[{node['skin']}]"
            skin_joints = np.array([index[j] for j in skin["joints"]], dtype=np.int64)
            ibm = rest_inverse.copy()
            if "inverseBindMatrices" in skin:
                m = doc.float_accessor(skin["inverseBindMatrices"], f"{swhere}.inverseBindMatrices", types=("MAT4",))
                if m.shape[0] < skin_joints.size:
                    raise doc.error(
                        f"has {m.shape[0]} matrices for {skin_joints.size} joints", f"{swhere}.inverseBindMatrices"
                    )
                ibm[skin_joints] = m[: skin_joints.size]
            else:
                ibm[skin_joints] = np.eye(4)
        else:
            anchor = next((a for a in [ni, *tree.ancestors(ni)] if a in index), None)
            if anchor is None:
                continue  # scenery, not part of the character
            rigid = (index[anchor], tree.world[ni])
        base = mesh.get("name") or node.get("name") or f"mesh_{node['mesh']}"
        for pi, prim in enumerate(prims):
            name = base if len(prims) == 1 else f"{base}_{pi}"
            m = _primitive_mesh(doc, prim, f"{mwhere}.primitives[{pi}]", name, ibm, skin_joints, rigid)
            if m is not None:
                out.append(m)
    return out


# --------------------------------------------------------------------------------------------
# reading: animations
# --------------------------------------------------------------------------------------------


_PATH_TYPES = {"translation": "VEC3", "rotation": "VEC4", "scale": "VEC3"}


class _Channel(NamedTuple):
    """One animation channel: target, key times (n_keys,) and key values; ``values`` is None
    for a channel this reader ignores (no target node, or morph ``weights``)."""

    node: Any
    path: str
    input: Any
    times: np.ndarray
    values: np.ndarray | None
    interpolation: str


def _key_times(doc: _Document, index: Any, where: str, cache: dict[Any, np.ndarray]) -> np.ndarray:
    if isinstance(index, int) and index in cache:
        return cache[index]
    times = doc.float_accessor(index, where, types=("SCALAR",))
    if times.size == 0:
        raise doc.error("an animation sampler needs at least one key", where)
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise doc.error("key times must be finite and increasing", where)
    if isinstance(index, int):
        cache[index] = times
    return times


def _channels(doc: _Document, anim: Any, ai: int, cache: dict[Any, np.ndarray]) -> list[_Channel]:
    """The checked channels of ``animations[ai]``; rotation values are wxyz."""
    if not isinstance(anim, dict):
        raise doc.error("must be an object", f"animations[{ai}]")
    samplers = anim.get("samplers", [])
    out = []
    for ci, channel in enumerate(anim.get("channels", [])):
        where = f"animations[{ai}].channels[{ci}]"
        if not isinstance(channel, dict) or not isinstance(channel.get("target"), dict):
            raise doc.error("a channel needs a target object", where)
        si = channel.get("sampler")
        if not isinstance(si, int) or not 0 <= si < len(samplers) or not isinstance(samplers[si], dict):
            raise doc.error(f"refers to sampler {si!r}, the animation has {len(samplers)}", f"{where}.sampler")
        sampler = samplers[si]
        swhere = f"animations[{ai}].samplers[{si}]"
        interp = sampler.get("interpolation", "LINEAR")
        if interp not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise doc.error(f"unsupported interpolation {interp!r}", f"{swhere}.interpolation")
        path = channel["target"].get("path")
        node = channel["target"].get("node")
        times = _key_times(doc, sampler.get("input"), f"{swhere}.input", cache)
        if path not in _PATH_TYPES and path != "weights":
            raise doc.error(f"unsupported target path {path!r}", f"{where}.target.path")
        if path == "weights" or node is None:
            out.append(_Channel(node, path, sampler.get("input"), times, None, interp))
            continue
        doc.item("nodes", node, f"{where}.target.node")
        values = doc.float_accessor(sampler.get("output"), f"{swhere}.output", types=(_PATH_TYPES[path],))
        per_key = 3 if interp == "CUBICSPLINE" else 1
        if values.shape[0] != per_key * times.size:
            raise doc.error(
                f"{interp} output needs {per_key * times.size} elements for {times.size} keys, has {values.shape[0]}",
                f"{swhere}.output",
            )
        if interp == "CUBICSPLINE" and times.size < 2:
            raise doc.error("a CUBICSPLINE sampler needs at least two keys", f"{swhere}.input")
        if path == "rotation":
            values = values[:, [3, 0, 1, 2]]  # xyzw -> wxyz
        out.append(_Channel(node, path, sampler.get("input"), times, values, interp))
    return out


def _key_range(channels: list[_Channel]) -> tuple[float, float]:
    """First and last key time over all channels (0, 0 for an animation without channels)."""
    if not channels:
        return 0.0, 0.0
    return min(float(c.times[0]) for c in channels), max(float(c.times[-1]) for c in channels)


def _sample(times: np.ndarray, values: np.ndarray, interp: str, t: np.ndarray, is_rotation: bool) -> np.ndarray:
    """Evaluate samplers that share key ``times`` (n_keys,) at times ``t`` (n,).

    ``values`` has shape (n_keys, ..., width), or (3 * n_keys, ..., width) for CUBICSPLINE
    (in-tangent, value, out-tangent per key); rotations are wxyz. Returns (n, ..., width).
    """
    n_keys = times.size
    if interp == "CUBICSPLINE":
        values = values.reshape((n_keys, 3) + values.shape[1:])
        in_tan, points, out_tan = values[:, 0], values[:, 1], values[:, 2]
    else:
        points = values
    if is_rotation and interp != "CUBICSPLINE":
        points = quat.normalize(points)
    if n_keys == 1:
        return np.repeat(points[:1], t.size, axis=0)
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, n_keys - 2)
    dt = times[i + 1] - times[i]
    s = np.clip((t - times[i]) / np.where(dt > 0, dt, 1.0), 0.0, 1.0)
    s = np.where(dt > 0, s, (t >= times[i + 1]).astype(float))
    expand = (slice(None),) + (None,) * (points.ndim - 1)
    if interp == "STEP":
        return np.where((s >= 1.0)[expand], points[i + 1], points[i])
    if interp == "LINEAR":
        if is_rotation:
            return quat.slerp(points[i], points[i + 1], np.broadcast_to(s[expand[:-1]], points[i].shape[:-1]))
        return points[i] * (1.0 - s)[expand] + points[i + 1] * s[expand]
    s2, s3 = s * s, s * s * s
    h00 = (2 * s3 - 3 * s2 + 1)[expand]
    h10 = ((s3 - 2 * s2 + s) * dt)[expand]
    h01 = (-2 * s3 + 3 * s2)[expand]
    h11 = ((s3 - s2) * dt)[expand]
    out = h00 * points[i] + h10 * out_tan[i] + h01 * points[i + 1] + h11 * in_tan[i + 1]
    return quat.normalize(out) if is_rotation else out


def _animation_name(anim: dict, ai: int, seen: set[str]) -> str:
    name = anim.get("name")
    name = name if isinstance(name, str) and name else f"animation_{ai}"
    if name in seen:
        k = 2
        while f"{name}_{k}" in seen:
            k += 1
        name = f"{name}_{k}"
    seen.add(name)
    return name


def _build_animations(doc: _Document, skeleton: Skeleton, order: list[int], fps: float) -> dict[str, SkeletalAnimation]:
    index = {node: k for k, node in enumerate(order)}
    out: dict[str, SkeletalAnimation] = {}
    seen: set[str] = set()
    cache: dict[Any, np.ndarray] = {}
    for ai, anim in enumerate(doc.items("animations")):
        channels = _channels(doc, anim, ai, cache)
        name = _animation_name(anim, ai, seen)
        t_lo, t_hi = _key_range(channels)
        duration = t_hi - t_lo
        n_frames = int(np.floor(duration * fps + _FRAME_SLACK)) + 1
        t = t_lo + np.arange(n_frames) / fps
        lr = np.repeat(skeleton.rest_rotations[None], n_frames, axis=0)
        lt = np.repeat(skeleton.rest_translations[None], n_frames, axis=0)
        ls = None
        # channels with equal key times, interpolation and path are sampled in one call
        groups: dict[tuple[bytes, str, str], list[_Channel]] = {}
        for c in channels:
            if c.values is not None and c.node in index:
                groups.setdefault((c.times.tobytes(), c.interpolation, c.path), []).append(c)
        for (_, interp, path), members in groups.items():
            joints = [index[c.node] for c in members]
            values = np.stack([c.values for c in members], axis=1)  # type: ignore[misc]
            v = _sample(members[0].times, values, interp, t, path == "rotation")
            if path == "rotation":
                lr[:, joints] = v
            elif path == "translation":
                lt[:, joints] = v
            else:
                if ls is None:
                    ls = np.repeat(skeleton.rest_scales[None], n_frames, axis=0)
                ls[:, joints] = v
        out[name] = SkeletalAnimation(
            name=name,
            fps=fps,
            local_rotations=quat.unroll(lr, axis=0),
            local_translations=lt,
            local_scales=ls,
            source_duration_s=float(duration),
        )
    return out


# --------------------------------------------------------------------------------------------
# reading: public
# --------------------------------------------------------------------------------------------


def read_gltf(path: str | os.PathLike[str], *, fps: float = DEFAULT_FPS) -> Character:
    """Read a glTF 2.0 character (``.glb``, or ``.gltf`` with external or data: buffers).

    See the module docstring for how nodes, skins, meshes and animation channels map to the
    character.

    Parameters
    ----------
    path : str or path-like
        The ``.glb`` or ``.gltf`` file.
    fps : float, default 30.0
        Every animation is sampled at this rate, at ``t = k / fps`` from its first key.

    Returns
    -------
    Character
        ``skeleton`` with n_joints = skin joints + their ancestors; ``meshes``, one per
        triangle primitive, with ``positions`` (n_vertices, 3), ``faces`` (n_faces, 3),
        ``joints``/``weights`` (n_vertices, 4), ``inverse_bind_matrices`` (n_joints, 4, 4);
        ``animations`` by name in file order, each with ``local_rotations``
        (n_frames, n_joints, 4) wxyz, ``local_translations`` (n_frames, n_joints, 3),
        ``local_scales`` (n_frames, n_joints, 3) or None when no channel scales a joint, and
        ``source_duration_s``, the length of the key range in seconds.

    Raises
    ------
    InputError
        The file is not valid glTF 2.0 or uses something unsupported; the message names the
        file and the JSON path (``accessors[3]``...).
    OSError
        The file cannot be read.
    """
    if not (fps > 0 and np.isfinite(fps)):
        raise ValueError(f"fps: must be a positive number, got {fps}")
    doc = _Document(path)
    tree = _NodeTree(doc)
    if not doc.items("skins"):
        raise InputError("the file has no skin, so no skeleton to animate", doc.path, field="skins")
    skeleton, order = _build_skeleton(doc, tree)
    meshes = _build_meshes(doc, tree, skeleton, order)
    animations = _build_animations(doc, skeleton, order, float(fps))
    return Character(name=doc.path.stem, skeleton=skeleton, meshes=tuple(meshes), animations=animations)


def gltf_summary(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Facts about a glTF file for ``creature-puppet info``, without sampling animations.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict
        ``file``, ``format`` ("glb" or "gltf"), ``generator``, ``n_nodes``,
        ``n_joints`` (distinct skin joints), ``n_skeleton_joints`` (with their ancestors, as
        :func:`read_gltf` builds the skeleton), ``skins`` (list of ``{"name", "n_joints"}``),
        ``meshes`` (list of ``{"name", "n_primitives", "n_vertices", "skinned"}``),
        ``images`` (MIME types) and ``animations``: a list of ``{"name", "duration_s"`` (key
        range, seconds), ``"n_channels", "n_keys"`` (most keys of a channel),
        ``"loop_rot_err_deg"}`` (largest rotation between the first and the last key of a
        rotation channel, degrees: 0 for a closed loop).

    Raises
    ------
    InputError
        As :func:`read_gltf`.
    """
    doc = _Document(path)
    tree = _NodeTree(doc)
    joints: set[int] = set()
    skins = []
    for si, skin in enumerate(doc.items("skins")):
        js = skin.get("joints", []) if isinstance(skin, dict) else []
        if not isinstance(js, list) or not all(isinstance(j, int) and 0 <= j < tree.n for j in js):
            raise doc.error("joints must be node indices", f"skins[{si}].joints")
        joints.update(js)
        skins.append({"name": skin.get("name"), "n_joints": len(js)})
    skeleton_nodes = set(joints)
    for j in joints:
        skeleton_nodes.update(tree.ancestors(j))
    skinned_meshes = {n.get("mesh") for n in doc.items("nodes") if "skin" in n}
    meshes = []
    for mi, mesh in enumerate(doc.items("meshes")):
        prims = mesh.get("primitives", [])
        n_vertices = 0
        for pi, prim in enumerate(prims):
            pos = prim.get("attributes", {}).get("POSITION")
            if pos is not None:
                n_vertices += int(doc.item("accessors", pos, f"meshes[{mi}].primitives[{pi}].attributes.POSITION").get("count", 0))
        meshes.append({"name": mesh.get("name"), "n_primitives": len(prims), "n_vertices": n_vertices, "skinned": mi in skinned_meshes})
    images = [img.get("mimeType") or "unknown" for img in doc.items("images")]
    animations = []
    seen: set[str] = set()
    cache: dict[Any, np.ndarray] = {}
    for ai, anim in enumerate(doc.items("animations")):
        channels = _channels(doc, anim, ai, cache)
        name = _animation_name(anim, ai, seen)
        t_lo, t_hi = _key_range(channels)
        first, last = [], []
        for c in channels:
            if c.path == "rotation" and c.values is not None:
                v = c.values.reshape(c.times.size, 3, 4)[:, 1] if c.interpolation == "CUBICSPLINE" else c.values
                first.append(v[0])
                last.append(v[-1])
        loop = 0.0
        if first:
            loop = float(np.degrees(np.max(quat.angle_between(quat.normalize(first), quat.normalize(last)))))
        animations.append(
            {
                "name": name,
                "duration_s": t_hi - t_lo,
                "n_channels": len(channels),
                "n_keys": max((c.times.size for c in channels), default=0),
                "loop_rot_err_deg": loop,
            }
        )
    asset = doc.json.get("asset", {})
    return {
        "file": str(doc.path),
        "format": "glb" if doc.is_glb else "gltf",
        "generator": asset.get("generator"),
        "n_nodes": tree.n,
        "n_joints": len(joints),
        "n_skeleton_joints": len(skeleton_nodes),
        "skins": skins,
        "meshes": meshes,
        "images": images,
        "animations": animations,
    }


# --------------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------------


class _Blob:
    """The binary chunk being built: 4-byte aligned buffer views."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.size = 0
        self.views: list[Any] = []

    def add(self, data: bytes, target: int | None = None) -> int:
        import pygltflib

        pad = -self.size % 4
        if pad:
            self.parts.append(b"\0" * pad)
            self.size += pad
        self.views.append(pygltflib.BufferView(buffer=0, byteOffset=self.size, byteLength=len(data), target=target))
        self.parts.append(data)
        self.size += len(data)
        return len(self.views) - 1

    def bytes(self) -> bytes:
        tail = b"\0" * (-self.size % 4)
        return b"".join(self.parts) + tail


def _write_accessor(
    gltf: Any, blob: _Blob, array: np.ndarray, kind: str, *, target: int | None = None, bounds: bool = False
) -> int:
    """Append ``array`` (count, ...) as an accessor; float32, uint8, uint16 or uint32."""
    import pygltflib

    array = np.ascontiguousarray(array)
    component = {np.dtype("float32"): 5126, np.dtype("uint8"): 5121, np.dtype("uint16"): 5123, np.dtype("uint32"): 5125}[
        array.dtype
    ]
    view = blob.add(array.astype(array.dtype.newbyteorder("<"), copy=False).tobytes(), target)
    acc = pygltflib.Accessor(bufferView=view, byteOffset=0, componentType=component, count=int(array.shape[0]), type=kind)
    if bounds:
        flat = array.reshape(array.shape[0], -1)
        acc.min = [float(x) for x in flat.min(axis=0)]
        acc.max = [float(x) for x in flat.max(axis=0)]
    gltf.accessors.append(acc)
    return len(gltf.accessors) - 1


def _roots(skeleton: Skeleton) -> np.ndarray:
    """The root joint above each joint, shape (n_joints,)."""
    root = np.arange(skeleton.n_joints)
    for j in range(skeleton.n_joints):
        p = skeleton.parents[j]
        root[j] = j if p < 0 else root[p]
    return root


def _skin_joints(skeleton: Skeleton, mesh: SkinnedMesh) -> np.ndarray:
    """Skeleton joints of the glTF skin of ``mesh``: the whole tree under the one root its
    influences hang from (a glTF skin needs a common root)."""
    root = _roots(skeleton)
    used = np.unique(mesh.joints[mesh.weights > 0])
    roots = np.unique(root[used]) if used.size else root[:1]
    if roots.size > 1:
        names = [skeleton.names[r] for r in roots]
        raise ValueError(
            f"mesh {mesh.name!r} is bound to joints under {roots.size} different roots {names}; "
            "a glTF skin needs one common root"
        )
    return np.flatnonzero(root == roots[0])


def _mesh_influences(mesh: SkinnedMesh, local_of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Skin-local JOINTS_0 and WEIGHTS_0 that pass the validator: repeated joints merged,
    zero-weight slots pointing at joint 0, rows summing to 1 in float32."""
    j = local_of[mesh.joints]
    w = np.where(mesh.weights > 0, mesh.weights, 0.0)
    for k in range(1, 4):
        for m in range(k):
            dup = (j[:, k] == j[:, m]) & (w[:, k] > 0) & (w[:, m] > 0)
            w[dup, m] += w[dup, k]
            w[dup, k] = 0.0
    j = np.where(w > 0, j, 0)
    w = w / w.sum(axis=1, keepdims=True)
    w32 = w.astype(np.float32)
    # put the float32 rounding error on each row's largest weight
    big = np.argmax(w32, axis=1)
    rows = np.arange(w32.shape[0])
    w32[rows, big] += np.float32(1.0) - w32.sum(axis=1, dtype=np.float32)
    return j, w32


def _append_texture(gltf: Any, blob: _Blob, data: bytes, mime: str, cache: dict[bytes, int]) -> int:
    import pygltflib

    if data in cache:
        return cache[data]
    view = blob.add(data)
    gltf.images.append(pygltflib.Image(bufferView=view, mimeType=mime))
    if not gltf.samplers:
        gltf.samplers.append(pygltflib.Sampler(magFilter=9729, minFilter=9987, wrapS=10497, wrapT=10497))
    gltf.textures.append(pygltflib.Texture(sampler=0, source=len(gltf.images) - 1))
    cache[data] = len(gltf.textures) - 1
    return cache[data]


def _append_skin(gltf: Any, blob: _Blob, joints: np.ndarray, inverse_bind: np.ndarray) -> None:
    """A skin over skeleton ``joints`` (one tree, parents first) with matrices (n, 4, 4)."""
    import pygltflib

    ibm = np.array(inverse_bind, dtype=np.float64)
    ibm[:, 3, :] = [0.0, 0.0, 0.0, 1.0]
    ibm_acc = _write_accessor(gltf, blob, ibm.transpose(0, 2, 1).astype(np.float32), "MAT4")  # column-major
    gltf.skins.append(
        pygltflib.Skin(joints=[int(j) for j in joints], inverseBindMatrices=ibm_acc, skeleton=int(joints[0]))
    )


def _append_mesh(gltf: Any, blob: _Blob, skeleton: Skeleton, mesh: SkinnedMesh, textures: dict[bytes, int]) -> None:
    import pygltflib

    skin_joints = _skin_joints(skeleton, mesh)
    local_of = np.zeros(skeleton.n_joints, dtype=np.int64)
    local_of[skin_joints] = np.arange(skin_joints.size)
    attrs = pygltflib.Attributes()
    attrs.POSITION = _write_accessor(gltf, blob, mesh.positions.astype(np.float32), "VEC3", target=34962, bounds=True)
    if mesh.normals is not None:
        length = np.linalg.norm(mesh.normals, axis=1, keepdims=True)
        if np.all(length > 1e-6) and np.all(np.isfinite(mesh.normals)):
            attrs.NORMAL = _write_accessor(gltf, blob, (mesh.normals / length).astype(np.float32), "VEC3", target=34962)
    if mesh.uvs is not None:
        attrs.TEXCOORD_0 = _write_accessor(gltf, blob, mesh.uvs.astype(np.float32), "VEC2", target=34962)
    joints, weights = _mesh_influences(mesh, local_of)
    joint_type = np.uint8 if skin_joints.size <= 256 else np.uint16
    attrs.JOINTS_0 = _write_accessor(gltf, blob, joints.astype(joint_type), "VEC4", target=34962)
    attrs.WEIGHTS_0 = _write_accessor(gltf, blob, weights, "VEC4", target=34962)
    index_type = np.uint16 if mesh.n_vertices <= 65535 else np.uint32
    indices = _write_accessor(gltf, blob, mesh.faces.reshape(-1).astype(index_type), "SCALAR", target=34963)

    color = [float(c) for c in np.clip(mesh.base_color, 0.0, 1.0)]
    pbr = pygltflib.PbrMetallicRoughness(baseColorFactor=color, metallicFactor=0.0, roughnessFactor=1.0)
    if mesh.texture_png is not None and mesh.uvs is not None:
        pbr.baseColorTexture = pygltflib.TextureInfo(
            index=_append_texture(gltf, blob, mesh.texture_png, mesh.texture_mime, textures)
        )
    gltf.materials.append(pygltflib.Material(name=mesh.name, pbrMetallicRoughness=pbr))
    prim = pygltflib.Primitive(attributes=attrs, indices=indices, material=len(gltf.materials) - 1, mode=_TRIANGLES)
    gltf.meshes.append(pygltflib.Mesh(name=mesh.name, primitives=[prim]))

    _append_skin(gltf, blob, skin_joints, mesh.inverse_bind_matrices[skin_joints])
    gltf.nodes.append(pygltflib.Node(name=mesh.name, mesh=len(gltf.meshes) - 1, skin=len(gltf.skins) - 1))
    gltf.scenes[0].nodes.append(len(gltf.nodes) - 1)


def _differs(values: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Per joint: do ``values`` (n_frames, n_joints, 3) ever leave ``rest`` (n_joints, 3)?"""
    tol = 1e-9 * (1.0 + np.abs(rest))
    return np.any(np.abs(values - rest[None]) > tol[None], axis=(0, 2))


def _append_animation(gltf: Any, blob: _Blob, skeleton: Skeleton, anim: SkeletalAnimation, name: str) -> None:
    import pygltflib

    if anim.n_joints != skeleton.n_joints:
        raise ValueError(f"animation {name!r} has {anim.n_joints} joints, the skeleton has {skeleton.n_joints}")
    times = (np.arange(anim.n_frames) / anim.fps).astype(np.float32)
    if np.any(np.diff(times) <= 0):
        raise ValueError(f"animation {name!r}: {anim.n_frames} frames at {anim.fps} fps do not give increasing float32 key times")
    t_acc = _write_accessor(gltf, blob, times, "SCALAR", bounds=True)
    samplers: list[Any] = []
    channels: list[Any] = []

    def add(joint: int, path: str, values: np.ndarray, kind: str) -> None:
        out = _write_accessor(gltf, blob, values.astype(np.float32), kind)
        samplers.append(pygltflib.AnimationSampler(input=t_acc, output=out, interpolation="LINEAR"))
        channels.append(
            pygltflib.AnimationChannel(sampler=len(samplers) - 1, target=pygltflib.AnimationChannelTarget(node=joint, path=path))
        )

    rotations = quat.normalize(quat.unroll(anim.local_rotations, axis=0))[..., [1, 2, 3, 0]]  # wxyz -> xyzw
    moves_t = _differs(anim.local_translations, skeleton.rest_translations)
    moves_s = (
        _differs(anim.local_scales, skeleton.rest_scales) if anim.local_scales is not None else np.zeros(skeleton.n_joints, bool)
    )
    for j in range(skeleton.n_joints):
        if moves_t[j]:
            add(j, "translation", anim.local_translations[:, j], "VEC3")
        add(j, "rotation", rotations[:, j], "VEC4")
        if moves_s[j]:
            assert anim.local_scales is not None
            add(j, "scale", anim.local_scales[:, j], "VEC3")
    gltf.animations.append(pygltflib.Animation(name=name, samplers=samplers, channels=channels))


def write_glb(
    path: str | os.PathLike[str],
    character: Character,
    animations: Mapping[str, SkeletalAnimation] | Sequence[SkeletalAnimation] | None = None,
) -> None:
    """Write ``character`` as a binary glTF 2.0 file (valid for the Khronos validator).

    One node per skeleton joint with its rest translation, rotation and scale; one mesh with
    its own material (base colour, texture if present), skin and node per
    :class:`~creature_puppet.core.SkinnedMesh` that has triangles, all skins sharing the
    joint nodes (a skin lists every joint of the tree its mesh is bound to; a character
    without meshes gets one skin per root, so that readers see the skeleton); one
    animation per :class:`~creature_puppet.core.SkeletalAnimation`, keyed at ``t = k / fps``
    with LINEAR samplers: a rotation channel for every joint, a translation (scale) channel
    for each joint whose translation (scale) leaves its rest value. The file is written to a
    temporary file in the same folder and renamed over ``path``, so a failure never leaves a
    half-written file.

    Parameters
    ----------
    path : str or path-like
        The ``.glb`` to write (replaced if it exists).
    character : Character
    animations : mapping of str to SkeletalAnimation, or sequence of SkeletalAnimation, optional
        What to write, by name (a sequence uses each animation's ``name``); default: the
        character's own. Each holds ``local_rotations`` (n_frames, n_joints, 4) wxyz etc. for
        the character's n_joints.

    Raises
    ------
    ValueError
        An animation does not fit the skeleton, or a mesh is bound to joints under two
        different roots (a glTF skin needs one common root).
    """
    import pygltflib

    from .. import __version__

    skeleton = character.skeleton
    if animations is None:
        named = list(character.animations.items())
    elif isinstance(animations, Mapping):
        named = list(animations.items())
    else:
        named = [(a.name, a) for a in animations]

    gltf = pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0", generator=f"creature-puppet {__version__}"))
    gltf.scenes = [pygltflib.Scene(nodes=[int(j) for j in np.flatnonzero(skeleton.parents < 0)])]
    gltf.scene = 0
    for j in range(skeleton.n_joints):
        node = pygltflib.Node(name=skeleton.names[j], children=[int(c) for c in skeleton.children(j)])
        t, r, s = skeleton.rest_translations[j], quat.normalize(skeleton.rest_rotations[j]), skeleton.rest_scales[j]
        if np.any(t != 0):
            node.translation = [float(x) for x in t]
        if not np.allclose(r, [1.0, 0.0, 0.0, 0.0], rtol=0.0, atol=1e-12):
            node.rotation = [float(x) for x in r[[1, 2, 3, 0]]]
        if np.any(s != 1):
            node.scale = [float(x) for x in s]
        gltf.nodes.append(node)
    blob = _Blob()
    textures: dict[bytes, int] = {}
    for mesh in character.meshes:
        if mesh.n_vertices and len(mesh.faces):
            _append_mesh(gltf, blob, skeleton, mesh, textures)
    if not gltf.skins:
        # no mesh: a skin per root still marks the joints (Blender makes an armature of it,
        # read_gltf finds the skeleton)
        rest = global_matrices(skeleton.parents, skeleton.rest_rotations, skeleton.rest_translations, skeleton.rest_scales)
        inverse = np.linalg.inv(rest)
        for root in np.flatnonzero(skeleton.parents < 0):
            tree = np.flatnonzero(_roots(skeleton) == root)
            _append_skin(gltf, blob, tree, inverse[tree])
    for name, anim in named:
        _append_animation(gltf, blob, skeleton, anim, name)
    data = blob.bytes()
    gltf.bufferViews = blob.views
    gltf.buffers = [pygltflib.Buffer(byteLength=len(data))]
    gltf.set_binary_blob(data)
    write_bytes_atomic(Path(path), b"".join(gltf.save_to_bytes()))
