"""PILCO benchmark: GP training and one policy optimisation, at cart-pole's and at the shirt task's
data sizes.

- cart-pole (state 4, control 1, horizon 40 steps, 10-basis RBF policy): the model after 1, 3 and
  6 episodes (40, 120, 240 points);
- the shirt task's sizes (state 8, control 4, horizon 10 steps, 10-basis RBF policy; the data of a
  synthetic 8-state hand model with the same shapes): 50, 100, 200 and 300 points.

For each size: the GP fit (L-BFGS-B on the marginal likelihood), the long-term cost's compilation
(the first call of a size bucket) and then one policy optimisation of ``--iterations`` L-BFGS-B
iterations with its number of value-and-gradient evaluations. Wall and CPU (process) times are
printed: on a shared machine the CPU time is the steadier figure. BLAS is single-threaded.

Run: python benches/pilco_bench.py [--quick] [--iterations 150]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from clothfold.envs import OdeSystem, cartpole
from clothfold.learn._jax import jax, jnp
from clothfold.learn.gp import fit_gp
from clothfold.learn.pilco import Layout, _augment_moments, optimise_policy, rollout, transitions
from clothfold.learn.policies import RbfPolicy


def hand_model() -> OdeSystem:
    """A stand-in of the shirt task's shapes: state ``[p (3), w d (1), v (3), θ (1)]``, control
    ``[v (3), θ rate (1)]``; the hand's velocity follows the commanded one with a lag, the
    "marker distance" responds to the hand's position."""

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        p, d, v = x[:3], x[3], x[4:7]
        return np.concatenate([v, [-0.5 * d + 0.3 * np.tanh(p).sum()], 4.0 * (u[:3] - v), [u[3]]])

    c = np.zeros((4, 8))
    c[:3, :3] = np.eye(3)
    c[3, 3] = 1.0
    return OdeSystem(
        name="hand",
        derivatives=f,
        dt=0.2,
        substeps=4,
        initial_mean=np.zeros(8),
        initial_cov=np.eye(8) * 0.05**2,
        target=np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
        cost_matrix=c,
        cost_width=0.25,
        control_limit=np.array([0.3, 0.3, 0.3, 1.6]),
        observation_noise_std=0.005,
    )


@dataclass
class Case:
    name: str
    system: OdeSystem
    n_steps: int
    points: list[int]


def data(system: OdeSystem, n_steps: int, n_points: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    layout = Layout.of(system)
    xs, ys, n = [], [], 0
    while n < n_points:
        x, y = transitions(layout, *rollout(system, n_steps, rng)[1:])
        xs.append(x)
        ys.append(y)
        n += x.shape[0]
    return np.concatenate(xs)[:n_points], np.concatenate(ys)[:n_points]


def clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def since(t: tuple[float, float]) -> str:
    w, c = clock()
    return f"{w - t[0]:.2f} s wall / {c - t[1]:.2f} s CPU"


def bench(case: Case, iterations: int, rng: np.random.Generator) -> None:
    system = case.system
    layout = Layout.of(system)
    policy = RbfPolicy(n_basis=10)
    m0, s0 = _augment_moments(layout, jnp.asarray(system.initial_mean), jnp.asarray(system.initial_cov))
    inp = list(layout.input_dims)
    params = policy.init(np.asarray(m0)[inp], np.asarray(s0)[np.ix_(inp, inp)], layout.control_dim, rng)
    for n in case.points:
        x, y = data(system, case.n_steps, n, rng)
        t = clock()
        model = fit_gp(x, y, rng=rng)
        fit = since(t)
        kind = "FITC" if model.sparse else "exact"
        # The compilation of this size bucket, timed apart: one call of the compiled cost.
        t = clock()
        optimise_policy(system, model, policy, params, case.n_steps, 1, pad_to=n)
        first = since(t)
        t = clock()
        _, cost, evaluations = optimise_policy(system, model, policy, params, case.n_steps, iterations, pad_to=n)
        w, c = clock()
        print(
            f"{case.name:9s} {n:4d} points ({kind}, in {x.shape[1]}, out {y.shape[1]}, {case.n_steps} steps): "
            f"GP fit {fit}; cost compile + first call {first}; policy optimisation {iterations} iterations "
            f"{w - t[0]:.2f} s wall / {c - t[1]:.2f} s CPU, {evaluations} evaluations "
            f"({(c - t[1]) / evaluations * 1e3:.1f} ms CPU each), predicted cost {cost:.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="the smallest and largest sizes, 20 iterations")
    parser.add_argument("--iterations", type=int, default=150)
    args = parser.parse_args()
    iterations = 20 if args.quick else args.iterations
    cases = [Case("cart-pole", cartpole(), 40, [40, 120, 240]), Case("shirt", hand_model(), 10, [50, 100, 200, 300])]
    if args.quick:
        cases = [Case(c.name, c.system, c.n_steps, [c.points[0], c.points[-1]]) for c in cases]
    print(f"jax {jax.__version__}, single-threaded BLAS")
    with threadpool_limits(limits=1, user_api="blas"):
        rng = np.random.default_rng(0)
        for case in cases:
            bench(case, iterations, rng)


if __name__ == "__main__":
    main()
