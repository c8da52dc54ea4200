"""PILCO on a plant of one's own: a block pushed along a rail to a mark (a double integrator).

The block is written against the :class:`clothfold.learn.pilco.System` protocol directly (no
ODE helper), which is all PILCO needs of a new system. Fixed seed; prints one line per episode,
then a summary line: ``episodes <N or none> success <bool> final_distance <m>``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.learn.pilco import PilcoConfig, System, run_pilco


@dataclass(frozen=True)
class PushedBlock:
    """A 1 kg block on a rail with viscous friction, pushed by a force ``|u| <= 2 N``;
    state ``[position, velocity]``, goal: rest at 0.5 m."""

    dt: float = 0.1
    friction: float = 0.5
    initial_mean: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    initial_cov: NDArray[np.float64] = field(default_factory=lambda: np.diag([0.02, 0.02]) ** 2)
    target: NDArray[np.float64] = field(default_factory=lambda: np.array([0.5, 0.0]))
    # The cost sees the position only: 1 − exp(−½ (x − 0.5)² / 0.1²).
    cost_matrix: NDArray[np.float64] = field(default_factory=lambda: np.array([[1.0, 0.0]]))
    cost_width: float = 0.1
    control_limit: NDArray[np.float64] = field(default_factory=lambda: np.array([2.0]))
    angle_dims: tuple[int, ...] = ()
    observation_noise_std: float = 0.002

    @property
    def state_dim(self) -> int:
        return 2

    @property
    def control_dim(self) -> int:
        return 1

    def step(self, state: ArrayLike, control: ArrayLike) -> NDArray[np.float64]:
        # Exact solution over dt of ẍ = u − b ẋ with u held.
        x, v = np.asarray(state, dtype=np.float64)
        u = float(np.asarray(control)[0])
        b, h = self.friction, self.dt
        decay = np.exp(-b * h)
        v_next = u / b + (v - u / b) * decay
        x_next = x + u / b * h + (v - u / b) * (1.0 - decay) / b
        return np.array([x_next, v_next])


def main() -> None:
    block = PushedBlock()
    assert isinstance(block, System)
    config = PilcoConfig(horizon=2.0, policy="linear", max_episodes=3, policy_iterations=40, success_window=0.5)
    result = run_pilco(block, config, seed=0, log=print)
    final = abs(result.episodes[-1].states[-1, 0] - block.target[0])
    n = result.episodes_to_success
    print(f"episodes {n if n is not None else 'none'} success {n is not None} final_distance {final:.3f}")


if __name__ == "__main__":
    main()
