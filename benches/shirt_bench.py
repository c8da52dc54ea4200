"""GP training and one policy optimisation at the shirt task's data sizes.

The data are real transitions of the sleeve fold: random-control episodes on the simulated shirt
(10 moves each, state with the marker term: 12 GP inputs, 8 outputs). For each data size (the
points after 5, 10 and 15 episodes) it times an exact GP fit (``fit_gp``) and one policy
optimisation over the 10-move horizon (``optimise_policy``, 10-basis RBF policy), the first call
including JAX's compilation and a second, compiled one. Also the simulation of one episode.

    python benches/shirt_bench.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from clothfold.learn.gp import GPConfig, fit_gp
from clothfold.learn.pilco import Layout, optimise_policy, transitions
from clothfold.learn.policies import RbfPolicy
from clothfold.tasks.shirt.pilco import ShirtPilcoConfig, ShirtSystem
from clothfold.tasks.shirt.task import default_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one size (50 points), 10 iterations")
    args = parser.parse_args()
    sizes = [50] if args.quick else [50, 100, 150]
    iterations = 10 if args.quick else 30
    task = default_task()
    cfg = ShirtPilcoConfig()
    system = ShirtSystem(task, cfg)
    layout = Layout.of(system)
    rng = np.random.default_rng(0)
    inputs, targets = [], []
    t0 = time.perf_counter()
    for _ in range(max(sizes) // task.config.n_moves):
        x = system.reset()
        states, controls = [x], []
        for _ in range(task.config.n_moves):
            u = rng.uniform(-system.control_limit, system.control_limit)
            x = system.step(x, u)
            states.append(x)
            controls.append(u)
        zin, dx = transitions(layout, np.array(states), np.array(controls))
        inputs.append(zin)
        targets.append(dx)
    episodes = max(sizes) // task.config.n_moves
    print(
        f"simulated episode (10 moves, {task.scene.cloth.n_particles} particles): "
        f"{(time.perf_counter() - t0) / episodes:.3f} s"
    )
    x_all, y_all = np.concatenate(inputs), np.concatenate(targets)
    policy = RbfPolicy(n_basis=cfg.n_basis)
    print(f"{'points':>7} {'GP fit s':>9} {'opt 1st s':>10} {'opt 2nd s':>10} {'evals':>6} {'s/eval':>7}")
    for n in sizes:
        gp_cfg = GPConfig(max_iterations=80, pad_to=n)
        t = time.perf_counter()
        model = fit_gp(x_all[:n], y_all[:n], gp_cfg, rng)
        t_gp = time.perf_counter() - t
        params = policy.init(system.initial_mean, system.initial_cov, 4, np.random.default_rng(1))
        t = time.perf_counter()
        optimise_policy(system, model, policy, params, task.config.n_moves, iterations, n)
        t_first = time.perf_counter() - t
        t = time.perf_counter()
        _, _, evals = optimise_policy(system, model, policy, params, task.config.n_moves, iterations, n)
        t_second = time.perf_counter() - t
        print(f"{n:>7} {t_gp:>9.2f} {t_first:>10.2f} {t_second:>10.2f} {evals:>6} {t_second / evals:>7.3f}")


if __name__ == "__main__":
    main()
