"""The trained puppet model: everything the puppetry phase needs, loadable without the training data.

A model holds the character (skeleton, meshes, its cyclic animations), the DOF table, the pose
mapping, the motion classifier and the motion graph, with the
spec it was trained from and the design times. It is saved as a ``.puppet`` container (see
:mod:`creature_puppet.io.archive`): JSON + npz, never a pickle.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import __version__
from .config import Parameters, parse_parameters
from .core.character import Character
from .core.errors import InputError
from .core.motion import DofTable
from .io import archive
from .io.boundary import reader_boundary
from .mapping.feature_mapping import PoseMapping
from .mapping.svr import SvrPoseMapping

if TYPE_CHECKING:
    from .classify.classifier import MotionClassifier
    from .graph.motion_graph import MotionGraph


@dataclass(frozen=True, eq=False)
class PuppetModel:
    """A trained model.

    Attributes
    ----------
    name : str
    character : Character — with the animations the runtime plays (the cyclic ones).
    table : DofTable
    mapping : PoseMapping or SvrPoseMapping — performer features -> DOFs.
    parameters : Parameters — the spec's parameters.
    cyclic : dict of str -> str — cyclic motion name -> character animation name.
    spec_text : str — the spec file the model was trained from.
    design : dict — design-phase facts and times (seconds per stage).
    classifier : MotionClassifier or None — cyclic motions vs ``non_cyclic``, per unit.
    graph : MotionGraph or None — the character motion graph over the cyclic animations.
    """

    name: str
    character: Character
    table: DofTable
    mapping: PoseMapping | SvrPoseMapping
    parameters: Parameters
    cyclic: dict[str, str]
    spec_text: str = ""
    design: dict[str, Any] = field(default_factory=dict)
    classifier: MotionClassifier | None = None
    graph: MotionGraph | None = None


def _parameters_to_dict(p: Parameters) -> dict:
    return dataclasses.asdict(p)


def _parameters_from_dict(d: dict, source: str = "model") -> Parameters:
    # checked as a spec's [parameters] table is (types and ranges)
    return parse_parameters(d, source, "parameters.")


def save_model(path: str | Path, model: PuppetModel) -> None:
    """Write ``model`` to a ``.puppet`` file (atomically)."""
    char_meta, arrays = archive.character_to_arrays(model.character)
    dof_meta, dof_arrays = archive.dof_table_to_arrays(model.table)
    map_meta, map_arrays = model.mapping.to_arrays()
    arrays.update(dof_arrays)
    arrays.update(map_arrays)
    extra: dict[str, Any] = {}
    for key, part in (("classifier", model.classifier), ("graph", model.graph)):
        if part is not None:
            part_meta, part_arrays = part.to_arrays(prefix=f"{key}/")
            extra[key] = part_meta
            arrays.update(part_arrays)
    meta = {
        "creature_puppet_version": __version__,
        "name": model.name,
        "parameters": _parameters_to_dict(model.parameters),
        "cyclic": model.cyclic,
        "character": char_meta,
        "dofs": dof_meta,
        "mapping": map_meta,
        "design": model.design,
        "spec_text": model.spec_text,
        **extra,
    }
    archive.write_archive(path, meta, arrays)


def load_model(path: str | Path) -> PuppetModel:
    """Read a ``.puppet`` file; InputError naming the file and what is wrong (a damaged or
    tampered part of the file too: the reader boundary names the file)."""
    meta, arrays = archive.read_archive(path)
    src = str(path)
    with reader_boundary(src, "model"):
        model = _load_model(meta, arrays, src)
        _check_consistent(model, src)
        return model


def _check_consistent(model: PuppetModel, src: str) -> None:
    """The parts of a loaded model fit each other (what the runtime indexes with), so a tampered
    model is refused on loading rather than failing in the middle of a run."""
    n_joints, table = model.character.skeleton.n_joints, model.table
    if table.n_dofs and (table.joints.min() < 0 or table.joints.max() >= n_joints):
        raise InputError(f"DOF joints must lie in 0..{n_joints - 1} (the skeleton's joints)", src, field="dofs/joints")
    if table.n_dofs and (table.components.min() < 0 or table.components.max() > 2):
        raise InputError("DOF components must lie in 0..2", src, field="dofs/components")
    m = model.mapping
    if isinstance(m, PoseMapping):
        from .features.pose import PoseFeatureSpec

        n_features = PoseFeatureSpec().n_features
        if m.A.shape != (table.n_dofs, n_features):
            raise InputError(f"A has shape {m.A.shape}, expected ({table.n_dofs}, {n_features})", src, field="mapping/A")
        for key in ("b", "lower", "upper"):
            if np.shape(getattr(m, key)) != (table.n_dofs,):
                raise InputError(f"has shape {np.shape(getattr(m, key))}, expected ({table.n_dofs},)", src,
                                 field=f"mapping/{key}")
        if m.A.nnz and (m.A.indices.min() < 0 or m.A.indices.max() >= n_features):
            raise InputError(f"feature columns must lie in 0..{n_features - 1}", src, field="mapping/A_indices")


def _load_model(meta: dict, arrays: dict, src: str) -> PuppetModel:
    try:
        character = archive.character_from_arrays(meta["character"], arrays, src)
        table = archive.dof_table_from_arrays(meta["dofs"], arrays, src)
        kind = meta["mapping"]["kind"]
        if kind == "feature":
            mapping: PoseMapping | SvrPoseMapping = PoseMapping.from_arrays(meta["mapping"], arrays)
        elif kind == "svr":
            mapping = SvrPoseMapping.from_arrays(meta["mapping"], arrays)
        else:
            raise InputError(f"unknown mapping kind {kind!r}", src, field="mapping.kind")
        classifier = graph = None
        if "classifier" in meta:
            from .classify.classifier import MotionClassifier

            classifier = MotionClassifier.from_arrays(meta["classifier"], arrays, prefix="classifier/")
        if "graph" in meta:
            from .graph.motion_graph import MotionGraph

            graph = MotionGraph.from_arrays(meta["graph"], arrays, prefix="graph/")
        return PuppetModel(
            name=meta["name"],
            character=character,
            table=table,
            mapping=mapping,
            parameters=_parameters_from_dict(meta["parameters"], src),
            cyclic=dict(meta["cyclic"]),
            spec_text=meta.get("spec_text", ""),
            design=meta.get("design", {}),
            classifier=classifier,
            graph=graph,
        )
    except KeyError as e:
        raise InputError(f"model.json lacks {e}", src) from None
