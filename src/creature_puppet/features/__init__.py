"""Performer features: pose features (Table 3.1) for the pose mapping."""

from .pose import PoseFeatureSpec, pose_features, reference_scale

__all__ = ["PoseFeatureSpec", "pose_features", "reference_scale"]
