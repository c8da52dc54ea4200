"""Shared figures (matplotlib, Agg backend): the motion-capture diagnostics. A task's own figures
sit with their task (:mod:`clothfold.tasks.towel.figures`)."""

from clothfold.viz.mocap import edge_reconstruction_figure, gap_timeline_figure, ghosts_figure

__all__ = [
    "edge_reconstruction_figure",
    "gap_timeline_figure",
    "ghosts_figure",
]
