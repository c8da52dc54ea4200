"""Profile of the cart-pole long-term cost: compilation and evaluation, forward and with gradient.

Data: one random 40-step cart-pole rollout (40 transitions), a GP fitted to it (30 iterations),
a 10-basis RBF policy; for each padded model size given on the command line, the compile time
and the CPU time per call of the jitted cost (``fwd``) and of its value and gradient (``vg``).
CPU (process) time, as the machine is shared. Run it against another checkout of the package to
compare versions (``PYTHONPATH=OTHER/python python benches/pilco_profile.py 40 120 200``).

Run: python benches/pilco_profile.py [SIZE ...]   (default 40 120 200)
"""

from __future__ import annotations

import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from clothfold.envs import cartpole
from clothfold.learn._jax import jax, jnp
from clothfold.learn.gp import GPConfig, fit_gp
from clothfold.learn.pilco import Layout, _augment_moments, augment, rollout, transitions
from clothfold.learn.pilco_cost import _task_cost
from clothfold.learn.policies import RbfPolicy


def main() -> None:
    sizes = [int(a) for a in sys.argv[1:]] or [40, 120, 200]
    rng = np.random.default_rng(0)
    system = cartpole()
    layout = Layout.of(system)
    x, y = transitions(layout, *rollout(system, 40, rng)[1:])
    with threadpool_limits(limits=1, user_api="blas"):
        model = fit_gp(x, y, GPConfig(max_iterations=30))
        policy = RbfPolicy(10)
        m0, s0 = _augment_moments(layout, jnp.zeros(4), jnp.asarray(system.initial_cov))
        inp = list(layout.input_dims)
        params = policy.init(np.asarray(m0)[inp], np.asarray(s0)[np.ix_(inp, inp)], 1, rng)
        zt = augment(np.asarray(system.target)[None], layout.angle_dims)[0]
        c = system.cost_matrix
        task = (
            jnp.asarray(system.control_limit),
            jnp.asarray(zt),
            jnp.asarray(c.T @ c / system.cost_width**2),
            jnp.zeros(4),
            jnp.asarray(system.initial_cov),
        )
        for size in sizes:
            dyn = model.arrays(size)
            for name, f in (
                ("fwd", jax.jit(_task_cost, static_argnums=(3, 4, 5))),
                ("vg", jax.jit(jax.value_and_grad(_task_cost), static_argnums=(3, 4, 5))),
            ):
                t = time.process_time()
                jax.block_until_ready(f(params, dyn, task, policy, layout, 40))
                compile_s = time.process_time() - t
                t = time.process_time()
                for _ in range(20):
                    r = f(params, dyn, task, policy, layout, 40)
                jax.block_until_ready(r)
                each = (time.process_time() - t) / 20
                print(f"{size:4d} points {name:3s}: compile {compile_s:.2f} s CPU, evaluation {each * 1e3:.1f} ms CPU")


if __name__ == "__main__":
    main()
