"""Figures (matplotlib, Agg backend), 3-D recordings and videos.

The towel paper's figures and the project's diagnostics (:mod:`clothfold.viz.towel`,
:mod:`clothfold.viz.mocap`); replays of rollouts, demonstrations, captures and shirt episodes
(:class:`Replay`, :mod:`clothfold.viz.towel_replay`, :mod:`clothfold.viz.shirt_replay`) recorded
for the rerun viewer (:mod:`clothfold.viz.rerun_log`, :func:`view`; rerun-sdk is the ``[viz]``
extra) or written as 1280 × 720 videos (:func:`write_video`).
"""

from clothfold.viz.mocap import edge_reconstruction_figure, gap_timeline_figure, ghosts_figure
from clothfold.viz.primitives import Primitive, primitive_mesh, robot_primitives
from clothfold.viz.replay import Replay
from clothfold.viz.rerun_log import RunRecorder, log_replay
from clothfold.viz.shirt_replay import load_shirt_run, replay_shirt_episode
from clothfold.viz.towel import components_figure, regressors_figure, rewards_figure, rollout_animation
from clothfold.viz.towel_demo import finishing_replay, write_demo_video
from clothfold.viz.towel_replay import (
    load_c3d,
    load_demonstration,
    load_rollout,
    log_rollout,
    replay_rollout,
    table_primitive,
)
from clothfold.viz.video import VideoResult, ffmpeg_available, write_video
from clothfold.viz.view import add_rerun_argument, add_view_command, view

__all__ = [
    "Primitive",
    "Replay",
    "RunRecorder",
    "VideoResult",
    "add_rerun_argument",
    "add_view_command",
    "components_figure",
    "edge_reconstruction_figure",
    "ffmpeg_available",
    "finishing_replay",
    "gap_timeline_figure",
    "ghosts_figure",
    "load_c3d",
    "load_demonstration",
    "load_rollout",
    "load_shirt_run",
    "log_replay",
    "log_rollout",
    "primitive_mesh",
    "regressors_figure",
    "replay_rollout",
    "replay_shirt_episode",
    "rewards_figure",
    "robot_primitives",
    "rollout_animation",
    "table_primitive",
    "view",
    "write_demo_video",
    "write_video",
]
