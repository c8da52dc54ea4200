"""The shirt on the chest (the shirt paper's phase 2): Baxter's right hand folds a sleeve of a
short-sleeve shirt laid on its chest, holding the shoulder; learnt by PILCO and by Q-learning.

- :mod:`~clothfold.tasks.shirt.garment`: the two-panel shirt mesh and its seven markers;
- :mod:`~clothfold.tasks.shirt.scene`: Baxter's chest, the high-friction pad, the grasps;
- :mod:`~clothfold.tasks.shirt.task`: state, control, ``d_m``, ``E_m``, the teacher.
"""

from clothfold.tasks.shirt.garment import MARKER_NAMES, Garment, ShirtPattern, shirt_garment
from clothfold.tasks.shirt.scene import ChestConfig, ChestScene, chest_scene
from clothfold.tasks.shirt.task import (
    Demonstration,
    Episode,
    ShirtTask,
    TaskConfig,
    consecutive_success,
    default_task,
    teacher_controls,
)

__all__ = [
    "MARKER_NAMES",
    "ChestConfig",
    "ChestScene",
    "Demonstration",
    "Episode",
    "Garment",
    "ShirtPattern",
    "ShirtTask",
    "TaskConfig",
    "chest_scene",
    "consecutive_success",
    "default_task",
    "shirt_garment",
    "teacher_controls",
]
