"""Writing a skeleton and its animation as BVH: :func:`write_bvh`."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ...core import quat
from ...core.motion import SkeletalAnimation
from ...core.skeleton import Skeleton
from ...core.validate import check_output_finite
from ..files import write_text_atomic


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
    check_output_finite({"skeleton rest translations": skeleton.rest_translations,
                         "skeleton rest rotations": skeleton.rest_rotations, "skeleton rest scales": skeleton.rest_scales,
                         "local rotations": animation.local_rotations, "local translations": animation.local_translations,
                         "local scales": animation.local_scales, "fps": np.float64(animation.fps)}, path)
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
    check_output_finite({"motion values": values}, path)
    header += ["MOTION", f"Frames: {animation.n_frames}", f"Frame Time: {1.0 / animation.fps:.9g}"]
    row_fmt = " ".join([fmt_num] * values.shape[1])
    text = "\n".join(header) + "\n" + "".join(row_fmt % tuple(r) + "\n" for r in values.tolist())
    write_text_atomic(Path(path), text)
