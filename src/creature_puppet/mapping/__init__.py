"""Pose mapping: performer features -> character DOFs (SPEC section 1)."""

from .feature_mapping import (
    CyclePair,
    DofDiagnostics,
    MappingInputs,
    PoseMapping,
    design_feature_mapping,
    error_ao,
    error_mm,
    error_sd,
    error_st,
    solve_simplex_qp,
)

__all__ = [
    "CyclePair",
    "DofDiagnostics",
    "MappingInputs",
    "PoseMapping",
    "design_feature_mapping",
    "error_ao",
    "error_mm",
    "error_sd",
    "error_st",
    "solve_simplex_qp",
]
