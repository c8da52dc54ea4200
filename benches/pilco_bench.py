"""PILCO benchmark: GP training and one policy optimisation on cart-pole data.

Times (wall clock, single-threaded BLAS): the exact GP fit on ``--points`` transitions, the FITC
fit past the exact threshold, and one L-BFGS-B policy optimisation of the 10-basis RBF policy
over the 4 s horizon, with JAX's compilation (first call) reported apart from the evaluations.

Run: python benches/pilco_bench.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from clothfold.learn._jax import jnp
from clothfold.learn.gp import GPConfig, fit_gp
from clothfold.learn.pilco import Layout, _augment_moments, optimise_policy, rollout, transitions
from clothfold.learn.policies import RbfPolicy
from clothfold.learn.systems import cartpole


def data(n_rollouts: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    system = cartpole()
    layout = Layout.of(system)
    pairs = [transitions(layout, *rollout(system, 40, rng)[1:]) for _ in range(n_rollouts)]
    return np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="fewer points and iterations")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    rollouts = 2 if args.quick else 4
    iterations = 10 if args.quick else 50
    x, y = data(rollouts, rng)
    t = time.perf_counter()
    model = fit_gp(x, y)
    print(f"exact GP fit, {x.shape[0]} points x 4 outputs: {time.perf_counter() - t:.2f} s (incl. compilation)")
    xs, ys = data(3 * rollouts, rng)
    cfg = GPConfig(max_exact_points=100, n_inducing=60 if args.quick else 100)
    t = time.perf_counter()
    fit_gp(xs, ys, cfg, rng)
    print(f"FITC GP fit, {xs.shape[0]} points, {cfg.n_inducing} inducing: {time.perf_counter() - t:.2f} s")

    system = cartpole()
    layout = Layout.of(system)
    policy = RbfPolicy(n_basis=10)
    m0, s0 = _augment_moments(layout, jnp.zeros(4), jnp.asarray(system.initial_cov))
    inp = list(layout.input_dims)
    params = policy.init(np.asarray(m0)[inp], np.asarray(s0)[np.ix_(inp, inp)], 1, rng)
    t = time.perf_counter()
    optimise_policy(system, model, policy, params, 40, 1)
    first = time.perf_counter() - t
    t = time.perf_counter()
    _, cost, evaluations = optimise_policy(system, model, policy, params, 40, iterations)
    run = time.perf_counter() - t
    print(f"policy optimisation compile + first call: {first:.1f} s")
    print(
        f"policy optimisation, {iterations} L-BFGS-B iterations: {run:.1f} s, {evaluations} evaluations "
        f"({run / evaluations:.3f} s each), predicted cost {cost:.2f}"
    )


if __name__ == "__main__":
    main()
