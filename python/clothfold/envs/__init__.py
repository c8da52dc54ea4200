"""Environments the learning algorithms run on: the PILCO benchmark systems (the pendulum and
cart-pole swing-ups), each satisfying :class:`clothfold.learn.pilco.System`.

They are separate from the algorithms in :mod:`clothfold.learn`, which take any system.
"""

from clothfold.envs.cartpole import cartpole, cartpole_energy
from clothfold.envs.ode import GRAVITY, OdeSystem, rk4_step
from clothfold.envs.pendulum import pendulum, pendulum_energy

__all__ = ["GRAVITY", "OdeSystem", "cartpole", "cartpole_energy", "pendulum", "pendulum_energy", "rk4_step"]
