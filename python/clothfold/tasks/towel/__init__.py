"""The towel momentum fold (Balaguer & Carpin, IROS 2011): metrics and learning analyses."""

from clothfold.tasks.towel.analysis import RegressorScore, compare_regressors, gripper_point_error
from clothfold.tasks.towel.metrics import fold_error, fold_quality, grid_mirror_pairs

__all__ = [
    "RegressorScore",
    "compare_regressors",
    "fold_error",
    "fold_quality",
    "grid_mirror_pairs",
    "gripper_point_error",
]
