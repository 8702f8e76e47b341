"""What every clip of one spec is measured against (:func:`spec_context`): the model and its
spec, the truth of performer labels for its classes, and four typed parts: the DOFs in range
units (:class:`DofScale`), the designed motion (:class:`DesignedMotion`), the designed gait
(:class:`DesignedGait`) and the per-tick step limits (:class:`StepLimits`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..assets import load_design_data
from ..config import PuppetSpec
from ..core.motion import local_from_dofs
from ..io.spec import load_spec
from ..runtime.puppeteer import Puppeteer
from ._numbers import rounded
from .data import Truth, load_manifest
from .footfall import Footfall, body_size, footfall_pattern, select_feet, stance_flags
from .methods import designed_frames, motion_cycle
from .metrics import designed_step_limits

if TYPE_CHECKING:
    from ..model import PuppetModel

__all__ = [
    "HUMANOID_JOINT_MAPS",
    "DesignedGait",
    "DesignedMotion",
    "DofScale",
    "SpecContext",
    "StepLimits",
    "body_positions",
    "model_and_spec",
    "spec_context",
]

#: Performer joint -> joint of a humanoid character, for the human -> human measures. A character
#: is humanoid when its skeleton has every joint of one of these maps.
HUMANOID_JOINT_MAPS: dict[str, dict[str, str]] = {
    "RobotExpressive": {
        "l_shoulder": "UpperArmL", "l_elbow": "LowerArmL", "l_hand": "Palm2L",
        "r_shoulder": "UpperArmR", "r_elbow": "LowerArmR", "r_hand": "Palm2R",
        "l_hip": "UpperLegL", "l_knee": "LowerLegL", "l_foot": "FootL",
        "r_hip": "UpperLegR", "r_knee": "LowerLegR", "r_foot": "FootR",
    },
}  # fmt: skip

@dataclass(frozen=True, eq=False)
class DofScale:
    """The character's DOFs as the measures see them: in range units."""

    span: np.ndarray
    """(n_dofs,) float: upper - lower of each DOF's range (1 where the range is empty)"""
    active: np.ndarray
    """(n_dofs,) bool: active DOFs with a range that is not negligible (the measured ones)"""
    n_negligible: int
    """active DOFs left out for a negligible range"""
    mapped: np.ndarray
    """(n_mapped,) int: the measured DOFs the pose mapping drives"""
    dof_markers: list[tuple[str, ...]]
    """per mapped DOF, the performer markers of its joint's tags"""
    leg_dof: int
    """the DOF of the plots: the DOF of a foot's chain that moves most in the first cycle"""


@dataclass(frozen=True, eq=False)
class DesignedMotion:
    """The designed animation the model holds."""

    masks: np.ndarray
    """(n_motions, n_dofs) bool: the DOFs each cyclic motion takes from the graph"""
    frames: np.ndarray
    """(n_designed, n_dofs) float: every designed frame"""
    frame_motion: np.ndarray
    """(n_designed,) int: the cyclic motion of each designed frame"""
    cycles: list[np.ndarray]
    """per cyclic motion, its seamless cycle: (cycle_frames, n_dofs) float"""


@dataclass(frozen=True, eq=False)
class DesignedGait:
    """The feet of the character and the footfalls of its designed cycles."""

    feet: np.ndarray
    """(n_feet,) int: the foot joints"""
    foot_names: list[str]
    """their names"""
    size: float
    """body size (m), the unit of skating speeds"""
    footfalls: list[Footfall]
    """per cyclic motion, the footfall pattern of its designed cycle"""
    stance: list[np.ndarray]
    """per cyclic motion, (cycle_frames, n_feet) bool: the designed cycle's stance"""
    skate: dict[str, dict[str, float | None]]
    """per motion name, planted-foot speed of the designed cycle at its designed speed (h/s)"""


@dataclass(frozen=True, eq=False)
class StepLimits:
    """Per-tick DOF step limits, in range units."""

    step_limit: np.ndarray
    """(n_dofs,) float: each DOF's designed maximum step (floored, the runtime's rule)"""
    designed_max_step: float
    """the fastest DOF's designed maximum step"""
    designed_max_accel: float
    """the largest designed per-tick acceleration"""
    runtime_max_step: np.ndarray
    """(n_dofs,) float: the runtime step limiter's bound"""


@dataclass(frozen=True, eq=False)
class SpecContext:
    """What every clip of one spec is measured against."""

    name: str
    """the model's name"""
    model: PuppetModel
    spec: PuppetSpec
    truth: Truth
    """what a performer label means for the spec's classes"""
    humanoid: dict[str, str] | None
    """performer joint -> character joint for a humanoid character (:data:`HUMANOID_JOINT_MAPS`)"""
    skip: int
    """ticks after the start of a truth run that are not measured (two units and a fade)"""
    dofs: DofScale
    designed: DesignedMotion
    gait: DesignedGait
    limits: StepLimits


def _humanoid_map(character: Any) -> dict[str, str] | None:
    names = set(character.skeleton.names)
    for m in HUMANOID_JOINT_MAPS.values():
        if set(m.values()) <= names:
            return m
    return None


def body_positions(model: PuppetModel, dofs: np.ndarray) -> np.ndarray:
    """World joint positions of the character's own frame: (n_frames, n_joints, 3) from DOFs (n_frames, n_dofs)."""
    sk = model.character.skeleton
    lr, lt = local_from_dofs(sk, model.table, dofs)
    return sk.forward_kinematics(lr, lt)[1]


def model_and_spec(entry: Any, data_root: str | Path | None) -> tuple[PuppetModel, PuppetSpec, str]:
    """(model, spec, label) of a ``specs`` entry: a spec file (trained here), a ``.puppet``
    model file or a PuppetModel (the spec it was trained from is read from its ``spec_text``)."""
    import tomllib

    from ..config import parse_spec
    from ..model import PuppetModel, load_model
    from ..train import train

    if isinstance(entry, PuppetModel) or str(entry).endswith(".puppet"):
        model = entry if isinstance(entry, PuppetModel) else load_model(entry)
        if not model.spec_text:
            raise ValueError(f"model {model.name!r} holds no spec text to evaluate against")
        label = str(entry) if not isinstance(entry, PuppetModel) else f"model {model.name}"
        return model, parse_spec(tomllib.loads(model.spec_text), Path(f"{model.name}.toml")), label
    return train(entry, data_root=data_root), load_spec(entry), str(entry)


def spec_context(spec: PuppetSpec, model: PuppetModel, data_root: str | Path | None) -> SpecContext:
    """Everything the clips of ``spec`` (trained as ``model``) are measured against."""
    from ..mapping.design import joint_markers

    design = load_design_data(spec, data_root)
    table = model.table
    span = np.where(table.upper - table.lower > 1e-12, table.upper - table.lower, 1.0)
    # DOFs measured in range units: active, with a range that is not negligible (a DOF that moves
    # only in an animation outside the range animations can have a range of a micrometre, where
    # clamping noise would look like a pop)
    tol = np.where(table.is_translation, 1e-3 * body_size(model.character), 1e-3)
    active = table.active & (table.upper - table.lower > tol)
    g = model.graph
    masks = model.facts.dof_masks.copy()
    designed, dmotion = designed_frames(model)
    cycles = [motion_cycle(model, m) for m in range(g.n_motions)]
    char = model.character
    size = body_size(char)
    feet = select_feet(char, body_positions(model, cycles[0]))
    footfalls, dstance, dskate = [], [], {}
    for m, cyc in enumerate(cycles):
        body = body_positions(model, cyc)[:, feet]
        st = stance_flags(body, g.fps, size=size, cyclic=True)
        footfalls.append(footfall_pattern(st, cyclic=True))
        dstance.append(st)
        speed = model.facts.speed(g.motion_names[m])
        v = (np.roll(body, -1, axis=0) - np.roll(body, 1, axis=0)) * (0.5 * g.fps)
        v[..., 2] += speed
        sp = np.linalg.norm(v[..., [0, 2]], axis=-1)[st] / size
        dskate[g.motion_names[m]] = {"median_h_per_s": rounded(np.median(sp)) if sp.size else None,
                                     "p95_h_per_s": rounded(np.percentile(sp, 95)) if sp.size else None}
    step_limit, _accel_limit, max_step, max_acc = designed_step_limits(cycles, span, active)
    mapping = model.mapping
    if hasattr(mapping, "A"):
        mapped = np.flatnonzero((np.diff(mapping.A.tocsr().indptr) > 0) & active)
    else:
        mapped = np.array(sorted(i for i in mapping.dofs if active[i]), dtype=np.int64)
    jm = joint_markers(design)
    dof_markers = [tuple(jm[int(table.joints[i])]) for i in mapped]
    # the leg DOF of the plots: the DOF of a foot's chain that moves most in the first cycle
    chain = set()
    for f in feet:
        chain.update([int(f)] + char.skeleton.ancestors(int(f))[:3])
    cand = [i for i in np.flatnonzero(active & ~table.is_translation) if int(table.joints[i]) in chain]
    ptp = np.ptp(cycles[0], axis=0) / span
    leg_dof = int(max(cand, key=lambda i: ptp[i])) if cand else int(np.argmax(ptp * active))
    fade = int(round(0.2 * g.fps))
    limits = StepLimits(
        step_limit=step_limit,
        designed_max_step=max_step, designed_max_accel=max_acc, runtime_max_step=Puppeteer.DEFAULT_MAX_STEP_FACTOR * model.facts.step_limits / span,
    )
    return SpecContext(
        name=model.name, model=model, spec=spec, truth=Truth.for_spec(spec, load_manifest(data_root)),
        humanoid=_humanoid_map(char), skip=2 * model.parameters.unit_frames + fade, limits=limits,
        dofs=DofScale(span=span, active=active, n_negligible=int(np.count_nonzero(table.active & ~active)),
                      mapped=mapped, dof_markers=dof_markers, leg_dof=leg_dof),
        designed=DesignedMotion(masks=masks, frames=designed, frame_motion=dmotion, cycles=cycles),
        gait=DesignedGait(feet=feet, foot_names=[char.skeleton.names[f] for f in feet], size=size,
                          footfalls=footfalls, stance=dstance, skate=dskate),
    )
