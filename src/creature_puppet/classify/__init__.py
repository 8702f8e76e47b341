"""Motion classifier (pipeline stage 2, SPEC section 2): motion-unit features, the RBF-SVM
classifier evaluated in numpy, its training set and design from a spec, and the text of its
labels. (Its evaluation on held-out clips, the experiment harness, is here until it moves to
:mod:`creature_puppet.evaluation`.)

What lives here
    :mod:`.units` (unit features), :mod:`.classifier` (:class:`MotionClassifier`),
    :mod:`.training` (training set, design), :mod:`.evaluation` (folds, held-out clips),
    :mod:`.timeline` (labels as a timeline).

What it may import
    numpy, scipy, scikit-learn, :mod:`creature_puppet.core`, :mod:`creature_puppet.features`,
    :mod:`creature_puppet.config`. Not io, mapping, graph, runtime, outputs, evaluation, cli or
    any plotting package.
"""

from ..core.conventions import NON_CYCLIC
from .classifier import PROBABILITY_METHODS, MotionClassifier, ovr_from_ovo
from .evaluation import (
    DEFAULT_TRUTH,
    GESTURE_LABELS,
    Evaluation,
    airborne_fraction,
    classify_clip,
    clip_folds,
    evaluate_classifier,
    heldout_clips,
    leave_clips_out,
    leave_one_clip_out,
    leave_one_subject_out,
    subject_group,
)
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
    "DEFAULT_TRUTH",
    "GESTURE_LABELS",
    "NOISE_KINDS",
    "NON_CYCLIC",
    "PROBABILITY_METHODS",
    "UPPER_BODY",
    "Evaluation",
    "MotionClassifier",
    "TrainingSet",
    "UnitFeatureSpec",
    "airborne_fraction",
    "build_training_set",
    "classify_clip",
    "clip_folds",
    "design_classifier",
    "design_training_set",
    "evaluate_classifier",
    "gait_activity",
    "heldout_clips",
    "leave_clips_out",
    "leave_one_clip_out",
    "leave_one_subject_out",
    "mirror_positions",
    "noisy_windows",
    "ovr_from_ovo",
    "scaled_amplitude",
    "spec_features",
    "subject_group",
    "transplant_arms",
    "unit_features",
    "unit_starts",
    "window_features",
]
