"""Performer features (pipeline stage 1): pose features (Table 3.1) for the pose mapping, the
per-frame online evaluator, cycles and phase, gait analysis.

What lives here
    :mod:`.pose` (:class:`PoseFeatureSpec`, :func:`pose_features`), :mod:`.online` (one frame at
    a time), :mod:`.cycles` (seamless cycles, phase), :mod:`.gait` (stance, footfall patterns),
    :mod:`.summary` (the layout as text).

What it may import
    numpy, scipy.interpolate and :mod:`creature_puppet.core`. Not io, mapping,
    classify, graph, runtime, outputs, evaluation, cli or any plotting package.
"""

from .pose import PoseFeatureSpec, pose_features, reference_scale

__all__ = ["PoseFeatureSpec", "pose_features", "reference_scale"]
