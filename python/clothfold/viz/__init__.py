"""Figures (matplotlib, Agg backend): the towel paper's figures and the project's diagnostics."""

from clothfold.viz.mocap import edge_reconstruction_figure, gap_timeline_figure, ghosts_figure
from clothfold.viz.towel import components_figure, regressors_figure, rewards_figure, rollout_animation

__all__ = [
    "components_figure",
    "edge_reconstruction_figure",
    "gap_timeline_figure",
    "ghosts_figure",
    "regressors_figure",
    "rewards_figure",
    "rollout_animation",
]
