"""Motion classifier (SPEC section 2): unit features, the RBF-SVM classifier evaluated in numpy,
its training set and design from a spec, and its evaluation on held-out clips."""

from .classifier import NON_CYCLIC, MotionClassifier, ovr_from_ovo
from .evaluation import (
    DEFAULT_TRUTH,
    GESTURE_LABELS,
    Evaluation,
    airborne_fraction,
    classify_clip,
    evaluate_classifier,
    heldout_clips,
    leave_one_clip_out,
)
from .training import (
    NOISE_KINDS,
    TrainingSet,
    build_training_set,
    design_classifier,
    design_training_set,
    mirror_positions,
    scaled_amplitude,
    spec_features,
    noisy_windows,
)
from .units import UPPER_BODY, UnitFeatureSpec, unit_features, unit_starts, window_features

__all__ = [
    "DEFAULT_TRUTH",
    "GESTURE_LABELS",
    "NOISE_KINDS",
    "NON_CYCLIC",
    "UPPER_BODY",
    "Evaluation",
    "airborne_fraction",
    "MotionClassifier",
    "TrainingSet",
    "UnitFeatureSpec",
    "build_training_set",
    "classify_clip",
    "design_classifier",
    "design_training_set",
    "evaluate_classifier",
    "heldout_clips",
    "leave_one_clip_out",
    "mirror_positions",
    "scaled_amplitude",
    "spec_features",
    "noisy_windows",
    "ovr_from_ovo",
    "unit_features",
    "unit_starts",
    "window_features",
]
