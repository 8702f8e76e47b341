"""Motion classifier (SPEC section 2): unit features, the RBF-SVM classifier evaluated in numpy,
its training set and design from a spec, and the labels of a clip unit by unit (its evaluation on
held-out clips: :mod:`creature_puppet.evaluation.classification`)."""

from .classifier import NON_CYCLIC, PROBABILITY_METHODS, MotionClassifier, ovr_from_ovo
from .clips import airborne_fraction, classify_clip
from .training import (
    NOISE_KINDS,
    TrainingSet,
    build_training_set,
    design_classifier,
    design_training_set,
    gait_activity,
    mirror_positions,
    noisy_windows,
    scaled_amplitude,
    spec_features,
    transplant_arms,
)
from .units import UPPER_BODY, UnitFeatureSpec, unit_features, unit_starts, window_features

__all__ = [
    "NOISE_KINDS",
    "NON_CYCLIC",
    "PROBABILITY_METHODS",
    "UPPER_BODY",
    "MotionClassifier",
    "TrainingSet",
    "UnitFeatureSpec",
    "airborne_fraction",
    "build_training_set",
    "classify_clip",
    "design_classifier",
    "design_training_set",
    "gait_activity",
    "mirror_positions",
    "noisy_windows",
    "ovr_from_ovo",
    "scaled_amplitude",
    "spec_features",
    "transplant_arms",
    "unit_features",
    "unit_starts",
    "window_features",
]
