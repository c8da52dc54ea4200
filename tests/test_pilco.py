"""The PILCO loop: argument checks, determinism, and a user-defined system."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.cli.pilco import parse_seeds
from clothfold.envs import cartpole, pendulum
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.learn._jax import jnp, use_double_precision
from clothfold.learn.gp import GPConfig, fit_gp
from clothfold.learn.moments import select
from clothfold.learn.pilco import (
    Layout,
    PilcoConfig,
    PilcoResult,
    System,
    augment,
    immediate_cost,
    long_term_cost,
    optimise_policy,
    rollout,
    run_pilco,
    transitions,
)
from clothfold.learn.policies import RbfPolicy

use_double_precision()

TINY = PilcoConfig(horizon=1.0, n_basis=3, max_episodes=1, policy_iterations=3, gp=GPConfig(max_iterations=20))


def test_benchmark_systems_implement_the_protocol() -> None:
    assert isinstance(pendulum(), System) and isinstance(cartpole(), System)
    assert Layout.of(cartpole()).input_dims == (0, 1, 2, 4, 5)


def test_immediate_cost_is_the_tip_distance_cost() -> None:
    system = cartpole()
    up = np.array([[0.0, 0.0, 0.0, np.pi]])
    assert immediate_cost(system, up)[0] == pytest.approx(0.0, abs=1e-15)
    # Hanging down, the tip is 2 l below the upright tip.
    down = np.zeros((1, 4))
    assert immediate_cost(system, down)[0] == pytest.approx(1 - np.exp(-0.5 * (1.2 / 0.25) ** 2))
    np.testing.assert_allclose(augment(up, (3,))[0, 4:], [0.0, -1.0], atol=1e-15)


def test_transitions_are_state_differences(rng: np.random.Generator) -> None:
    system = pendulum()
    states, observed, controls = rollout(system, 5, rng)
    assert states.shape == (6, 2) and controls.shape == (5, 1)
    assert np.all(np.abs(controls) <= system.control_limit)
    x, y = transitions(Layout.of(system), observed, controls)
    np.testing.assert_allclose(y, np.diff(observed, axis=0))
    np.testing.assert_allclose(x[:, 1], np.sin(observed[:-1, 1]))
    np.testing.assert_allclose(x[:, 3], controls[:, 0])


@functools.cache
def _tiny_run(seed: int) -> PilcoResult:
    """A :data:`TINY` run on the pendulum (shared by the tests that compare against one)."""
    return run_pilco(pendulum(), TINY, seed=seed)


def test_same_seed_same_policy_bit_for_bit() -> None:
    a = _tiny_run(3)
    b = run_pilco(pendulum(), TINY, seed=3)
    c = run_pilco(pendulum(), TINY, seed=4)
    for key in a.params:
        np.testing.assert_array_equal(np.asarray(a.params[key]), np.asarray(b.params[key]))
    assert a.costs == b.costs
    assert a.costs != c.costs
    assert len(a.episodes) == 2 and a.episodes[0].random and not a.episodes[1].random
    assert np.isfinite(a.episodes[1].predicted_cost)


def test_hooks_give_the_run_its_generator_start_episodes_and_stop() -> None:
    """A run with the default hooks spelled out is the default run, bit for bit; an ``episode``
    hook runs every episode, ``params`` is the start, and ``stop`` ends the run."""
    system = pendulum()
    plain = _tiny_run(3)
    calls: list[bool] = []

    def episode(sys_: System, n: int, g: np.random.Generator, policy: object, params: object) -> tuple:
        calls.append(policy is None)
        return rollout(sys_, n, g, policy, params)  # type: ignore[arg-type]

    hooked = run_pilco(system, TINY, rng=np.random.default_rng(3), episode=episode, stop=lambda records: False)
    assert calls == [True, False]
    assert hooked.costs == plain.costs
    for key in plain.params:
        np.testing.assert_array_equal(np.asarray(hooked.params[key]), np.asarray(plain.params[key]))

    start = RbfPolicy(n_basis=3).init(np.zeros(3), np.eye(3), 1, np.random.default_rng(0))
    stopped = run_pilco(system, TINY, seed=3, params=start, stop=lambda records: len(records) == 1)
    assert len(stopped.episodes) == 1 and stopped.model is None
    assert all(np.array_equal(np.asarray(stopped.params[k]), np.asarray(start[k])) for k in start)


def test_bad_input_names_the_argument(rng: np.random.Generator) -> None:
    with pytest.raises(InvalidArgumentError) as err:
        run_pilco(pendulum(), dataclasses.replace(TINY, horizon=0.0))
    assert err.value.argument == "horizon"
    with pytest.raises(InvalidArgumentError) as err:
        run_pilco(pendulum(), dataclasses.replace(TINY, horizon=0.01))
    assert err.value.argument == "horizon"
    with pytest.raises(InvalidArgumentError) as err:
        run_pilco(pendulum(), dataclasses.replace(TINY, policy="mlp"))  # type: ignore[arg-type]
    assert err.value.argument == "policy"
    with pytest.raises(ShapeError) as err:
        run_pilco(dataclasses.replace(pendulum(), initial_mean=np.zeros(3)), TINY)
    assert err.value.argument == "initial_cov"
    with pytest.raises(ShapeError) as err:
        run_pilco(dataclasses.replace(pendulum(), target=np.zeros(3)), TINY)
    assert err.value.argument == "target"
    with pytest.raises(InvalidArgumentError) as err:
        run_pilco(object(), TINY)  # type: ignore[arg-type]
    assert err.value.argument == "system"
    with pytest.raises(InvalidArgumentError) as err:
        rollout(pendulum(), 0, rng)
    assert err.value.argument == "n_steps"

    system = pendulum()
    _, observed, controls = rollout(system, 10, rng)
    observed[4, 0] = np.nan
    x, y = transitions(Layout.of(system), observed, controls)
    with pytest.raises(NonFiniteError) as err:
        fit_gp(x, y)
    assert err.value.argument == "x"
    with pytest.raises(InvalidArgumentError) as err:
        fit_gp(x[:2], y[:2])
    assert err.value.argument == "x"

    _, observed, controls = rollout(system, 10, rng)
    model = fit_gp(*transitions(Layout.of(system), observed, controls), GPConfig(max_iterations=5))
    policy = RbfPolicy(n_basis=2)
    params = policy.init(np.zeros(3), np.eye(3), 1, rng)
    with pytest.raises(ShapeError) as err:
        optimise_policy(cartpole(), model, policy, params, 5, 2)
    assert err.value.argument == "model"
    with pytest.raises(InvalidArgumentError) as err:
        optimise_policy(system, model, policy, params, 0, 2)
    assert err.value.argument == "n_steps"


def test_restarts_keep_the_lowest_predicted_cost() -> None:
    # The first start is the same with and without restarts, and screening runs as many iterations
    # as the plain optimisation, so the kept optimum can only be lower.
    plain = run_pilco(pendulum(), dataclasses.replace(TINY, policy_restarts=0), seed=5)
    restarted = run_pilco(pendulum(), dataclasses.replace(TINY, policy_restarts=2, restart_iterations=3), seed=5)
    assert plain.episodes[1].restarts == 0 and restarted.episodes[1].restarts == 2
    assert restarted.episodes[1].predicted_cost <= plain.episodes[1].predicted_cost
    assert restarted.episodes[1].evaluations > plain.episodes[1].evaluations
    again = run_pilco(pendulum(), dataclasses.replace(TINY, policy_restarts=2, restart_iterations=3), seed=5)
    for key in restarted.params:
        np.testing.assert_array_equal(np.asarray(restarted.params[key]), np.asarray(again.params[key]))


def test_more_bad_input_names_the_argument(rng: np.random.Generator) -> None:
    system = pendulum()

    @dataclasses.dataclass(frozen=True)
    class WrongStep:
        inner: object

        def __getattr__(self, name: str) -> object:
            return getattr(self.inner, name)

        def step(self, state: np.ndarray, control: np.ndarray) -> np.ndarray:
            return np.zeros(3)

    with pytest.raises(ShapeError) as err:
        rollout(WrongStep(system), 3, rng)  # type: ignore[arg-type]
    assert err.value.argument == "state"
    for field, value in (("model_pad_to", 0), ("policy_restarts", -1), ("n_basis", 0)):
        with pytest.raises(InvalidArgumentError) as err:
            dataclasses.replace(TINY, **{field: value}).validate()
        assert err.value.argument == field
    layout = Layout.of(system)
    _, observed, controls = rollout(system, 10, rng)
    model = fit_gp(*transitions(layout, observed, controls), GPConfig(max_iterations=5))
    policy = RbfPolicy(n_basis=2)
    params = policy.init(np.zeros(3), np.eye(3), 1, rng)
    with pytest.raises(InvalidArgumentError) as err:
        long_term_cost(policy, params, model.arrays(), layout, 1.0, np.zeros(4), np.eye(4), np.zeros(2), np.eye(2), 0)
    assert err.value.argument == "n_steps"
    with pytest.raises(InvalidArgumentError) as err:
        parse_seeds("0-x")
    assert err.value.argument == "seeds"
    assert parse_seeds("0-2,7") == [0, 1, 2, 7]


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.integers(0, 5), min_size=1, max_size=6),
    st.integers(0, 1),
)
def test_select_equals_fancy_indexing(idx: list[int], axis: int) -> None:
    x = np.arange(36.0).reshape(6, 6) * 0.37 - 3.0
    got = np.asarray(select(jnp.asarray(x), tuple(idx), axis))
    np.testing.assert_array_equal(got, np.take(x, idx, axis=axis))


def test_cli_seed_sweep_writes_one_table(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import json

    from clothfold.cli import main

    out = tmp_path / "sweep"
    argv = ["pilco", "pendulum", "--seeds", "3-4", "--out", str(out), "--episodes", "1", "--iterations", "3"]
    assert main([*argv, "--restarts", "1", "--basis", "3", "--horizon", "1", "--quiet", "--workers", "1"]) == 0
    rows = json.loads((out / "sweep.json").read_text())
    assert [r["seed"] for r in rows] == [3, 4] and all(r["complete"] for r in rows)
    assert all((out / f"seed-{s}" / "summary.json").exists() for s in (3, 4))
    table = (out / "table.md").read_text().splitlines()
    assert table[2].startswith("| 3 | ") and table[3].startswith("| 4 | ")
    assert table[-1].endswith("optimisations.") and "of 2 seeds succeeded" in table[-1]


def test_sweep_table_of_a_seed_without_learnt_episodes() -> None:
    from clothfold.cli.pilco import sweep_table

    row = {"seed": 7, "episodes": None, "interaction_seconds": None, "cost": [40.0], "wall_seconds": 3.0}
    table = sweep_table([{**row, "optimisation_seconds": [], "optimisation_cpu_seconds": []}])
    assert "| 7 | none in 1 | - | 40.0 | - | - | 3 |" in table
    assert "0 of 1 seeds succeeded; trials to success: none succeeded; policy optimisation: none run." in table
    assert "nan" not in table
