"""A rigged character: skeleton, optional skinned meshes and named animations."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .motion import CharacterMotion, DofTable, SkeletalAnimation
from .skeleton import Skeleton, global_matrices


@dataclass(frozen=True, eq=False)
class SkinnedMesh:
    """A triangle mesh bound to a skeleton by linear blend skinning.

    Attributes
    ----------
    name : str
    positions : ndarray of shape (n_vertices, 3), float — bind-pose positions.
    faces : ndarray of shape (n_faces, 3), int — vertex indices, counter-clockwise.
    joints : ndarray of shape (n_vertices, 4), int — skeleton joint indices of the influences.
    weights : ndarray of shape (n_vertices, 4), float — influence weights, rows sum to 1.
    inverse_bind_matrices : ndarray of shape (n_joints, 4, 4) — for every skeleton joint,
        the inverse of its world transform at bind time.
    normals : ndarray of shape (n_vertices, 3) or None
    uvs : ndarray of shape (n_vertices, 2) or None — texture coordinates (glTF: origin top left).
    base_color : ndarray of shape (4,) — linear RGBA.
    texture_png : bytes or None — the base-colour image (PNG or JPEG bytes).
    texture_mime : str — its MIME type.
    """

    name: str
    positions: np.ndarray
    faces: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    inverse_bind_matrices: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    base_color: np.ndarray = field(default_factory=lambda: np.array([0.8, 0.8, 0.8, 1.0]))
    texture_png: bytes | None = None
    texture_mime: str = "image/png"

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=float)
        nv = pos.shape[0]
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"mesh {self.name!r} positions: expected (n_vertices, 3), got {pos.shape}")
        faces = np.asarray(self.faces, dtype=np.int64)
        if faces.ndim != 2 or faces.shape[1] != 3:
            raise ValueError(f"mesh {self.name!r} faces: expected (n_faces, 3), got {faces.shape}")
        if faces.size and (faces.min() < 0 or faces.max() >= nv):
            raise ValueError(f"mesh {self.name!r} faces: index out of range 0..{nv - 1}")
        joints = np.asarray(self.joints, dtype=np.int64)
        weights = np.asarray(self.weights, dtype=float)
        if joints.shape != (nv, 4) or weights.shape != (nv, 4):
            raise ValueError(
                f"mesh {self.name!r} joints/weights: expected ({nv}, 4), got {joints.shape} and {weights.shape}"
            )
        ibm = np.asarray(self.inverse_bind_matrices, dtype=float)
        if ibm.ndim != 3 or ibm.shape[1:] != (4, 4):
            raise ValueError(f"mesh {self.name!r} inverse_bind_matrices: expected (n_joints, 4, 4), got {ibm.shape}")
        for attr, width in (("normals", 3), ("uvs", 2)):
            v = getattr(self, attr)
            if v is not None:
                v = np.asarray(v, dtype=float)
                if v.shape != (nv, width):
                    raise ValueError(f"mesh {self.name!r} {attr}: expected ({nv}, {width}), got {v.shape}")
                object.__setattr__(self, attr, v)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "faces", faces)
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "inverse_bind_matrices", ibm)
        object.__setattr__(self, "base_color", np.asarray(self.base_color, dtype=float).reshape(4))

    @property
    def n_vertices(self) -> int:
        """Number of vertices."""
        return self.positions.shape[0]

    def skin(self, joint_world_matrices: np.ndarray) -> np.ndarray:
        """Linear blend skinning.

        Parameters
        ----------
        joint_world_matrices : ndarray of shape (..., n_joints, 4, 4)

        Returns
        -------
        ndarray of shape (..., n_vertices, 3)
        """
        skin_m = joint_world_matrices @ self.inverse_bind_matrices  # (..., J, 4, 4)
        m = np.einsum("vk,...vkij->...vij", self.weights, skin_m[..., self.joints, :, :])
        return np.einsum("...vij,vj->...vi", m[..., :3, :3], self.positions) + m[..., :3, 3]


@dataclass(frozen=True, eq=False)
class Character:
    """A rigged character.

    Attributes
    ----------
    name : str
    skeleton : Skeleton
    meshes : tuple of SkinnedMesh — may be empty (skeleton only).
    animations : dict of str -> SkeletalAnimation, in file order.
    """

    name: str
    skeleton: Skeleton
    meshes: tuple[SkinnedMesh, ...] = ()
    animations: dict[str, SkeletalAnimation] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "meshes", tuple(self.meshes))
        for a in self.animations.values():
            if a.n_joints != self.skeleton.n_joints:
                raise ValueError(
                    f"animation {a.name!r} has {a.n_joints} joints, skeleton has {self.skeleton.n_joints}"
                )
        for m in self.meshes:
            if m.inverse_bind_matrices.shape[0] != self.skeleton.n_joints:
                raise ValueError(f"mesh {m.name!r}: inverse_bind_matrices must cover the {self.skeleton.n_joints} joints")
            if m.n_vertices and m.joints.max() >= self.skeleton.n_joints:
                raise ValueError(f"mesh {m.name!r}: joint index out of range")

    def animation(self, name: str) -> SkeletalAnimation:
        """The animation called ``name``; its suffix after ``|`` (Blender's ``Armature|Walk``) also matches."""
        if name in self.animations:
            return self.animations[name]
        hits = [k for k in self.animations if k.split("|")[-1] == name]
        if len(hits) == 1:
            return self.animations[hits[0]]
        known = ", ".join(self.animations) or "none"
        raise ValueError(f"character {self.name!r} has no animation {name!r} (it has: {known})")

    def dof_table(self, animations: list[str] | None = None, *, margin: float = 0.1) -> DofTable:
        """The DOF table with ranges and active flags from the named (default: all) animations."""
        anims = [self.animation(n) for n in (animations if animations is not None else list(self.animations))]
        return DofTable.for_skeleton(self.skeleton, anims, margin=margin)

    def motion(self, name: str, table: DofTable, fps: float | None = None) -> CharacterMotion:
        """Animation ``name`` as DOF vectors, resampled to ``fps`` if given."""
        a = self.animation(name)
        if fps is not None and fps != a.fps:
            a = a.resample(fps)
        return CharacterMotion.from_animation(self.skeleton, table, a)

    def joint_world_matrices(
        self, local_rotations: np.ndarray, local_translations: np.ndarray, local_scales: np.ndarray | None = None
    ) -> np.ndarray:
        """World 4x4 matrices of every joint, shape (..., n_joints, 4, 4)."""
        ls = self.skeleton.rest_scales if local_scales is None else local_scales
        return global_matrices(self.skeleton.parents, local_rotations, local_translations, ls)
