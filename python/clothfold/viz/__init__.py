"""Shared figures (matplotlib, Agg backend), 3-D recordings and videos.

The motion-capture diagnostics (:mod:`clothfold.viz.mocap`); a :class:`Replay` of any episode
recorded for the rerun viewer (:mod:`clothfold.viz.rerun_log`; rerun-sdk is the ``[viz]`` extra)
or written as a 1280 × 720 video (:func:`write_video`). A task's own figures and the loaders
that turn its runs into replays sit with their task (:mod:`clothfold.tasks.towel.figures`,
:mod:`clothfold.tasks.towel.viz_replay`, :mod:`clothfold.tasks.shirt.viz_replay`).
"""

from clothfold.viz.mocap import edge_reconstruction_figure, gap_timeline_figure, ghosts_figure
from clothfold.viz.primitives import Primitive, primitive_mesh, robot_primitives
from clothfold.viz.replay import Replay
from clothfold.viz.rerun_log import RunRecorder, log_replay
from clothfold.viz.video import VideoResult, ffmpeg_available, write_video

__all__ = [
    "Primitive",
    "Replay",
    "RunRecorder",
    "VideoResult",
    "edge_reconstruction_figure",
    "ffmpeg_available",
    "gap_timeline_figure",
    "ghosts_figure",
    "log_replay",
    "primitive_mesh",
    "robot_primitives",
    "write_video",
]
