"""The cloth simulator: mass-spring towels and garments with air drag, table and robot-body
contact with friction, self-collision, grasps and markers (native core, GIL released).

Example:
    >>> import numpy as np
    >>> from clothfold.sim import Cloth, Scene, Table, Air, Grasp, simulate
    >>> towel = Cloth.grid(0.9, 0.5, 19, 11, mass=0.12, origin=(0.0, 0.0, 0.5))
    >>> corners = towel.positions[[0, 18]]
    >>> path = np.linspace(corners, corners + [0.0, 0.0, 0.2], 60)   # (T, 2, 3): lift both corners
    >>> scene = Scene(table=Table(top=0.0, friction=0.5), air=Air(density=1.2))
    >>> result = simulate(towel, scene, [Grasp(particles=[0, 18], path=path)], duration=1.0)
    >>> result.times.shape, result.markers.shape
    ((121,), (121, 28, 3))
"""

from clothfold.sim.cloth import Cloth, Markers, towel, towel_markers
from clothfold.sim.integrators import ImplicitEuler, ProjectiveDynamics, SymplecticEuler, Xpbd
from clothfold.sim.materials import COTTON_TSHIRT, HAND_TOWEL, Material
from clothfold.sim.scene import Air, Grasp, Obstacle, Scene, Table
from clothfold.sim.simulate import DEFAULT_SUBSTEPS, SimResult, SimState, SimStats, simulate, simulate_many

__all__ = [
    "COTTON_TSHIRT",
    "DEFAULT_SUBSTEPS",
    "HAND_TOWEL",
    "Air",
    "Cloth",
    "Grasp",
    "ImplicitEuler",
    "Markers",
    "Material",
    "Obstacle",
    "ProjectiveDynamics",
    "Scene",
    "SimResult",
    "SimState",
    "SimStats",
    "SymplecticEuler",
    "Table",
    "Xpbd",
    "simulate",
    "simulate_many",
    "towel",
    "towel_markers",
]
