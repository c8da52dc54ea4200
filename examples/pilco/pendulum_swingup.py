"""Pendulum swing-up learnt by PILCO from one random rollout (fixed seed, small budget).

Prints one line per episode, then a summary line:
``episodes <N or none> success <bool> final_cost <c>``.
"""

from __future__ import annotations

from clothfold.envs import pendulum
from clothfold.learn.pilco import PilcoConfig, run_pilco


def main() -> None:
    config = PilcoConfig(horizon=4.0, n_basis=10, max_episodes=4, policy_iterations=60)
    result = run_pilco(pendulum(), config, seed=1, log=print)
    n = result.episodes_to_success
    print(f"episodes {n if n is not None else 'none'} success {n is not None} final_cost {result.costs[-1]:.3f}")


if __name__ == "__main__":
    main()
