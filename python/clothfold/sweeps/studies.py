"""The shirt's Table II and the PILCO benchmark seeds as sweep runs.

Each run function is called by a worker as ``function(out=RUN_DIR, **kwargs)``; it rewrites
``RUN_DIR/summary.json`` atomically after every episode with ``"complete": false`` (a run cut
short leaves its record, and a resumed sweep redoes it) and returns the final summary, which the
runner writes with ``"complete": true``. The summaries have the fields ``clothfold shirt table``
and ``clothfold pilco`` have always written, so their tables and figures read them unchanged.

:func:`shirt_specs` and :func:`pilco_specs` lay the runs out as those commands do
(``OUT/<method>-<seed>/``, ``OUT/seed-<seed>/``); :func:`~clothfold.sweeps.runner.complete_summaries` reads
back what a (possibly stopped) sweep has finished, for the tables.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.sweeps.spec import RunSpec
from clothfold.sweeps.summary import SUMMARY, write_json

__all__ = ["PILCO_SYSTEMS", "SHIRT_METHODS", "pilco_run", "pilco_specs", "shirt_run", "shirt_specs"]

SHIRT_METHODS = ("pilco", "pilco-no-marker", "qlearning")
PILCO_SYSTEMS = ("cartpole", "pendulum")


def shirt_run(
    out: Path,
    method: str,
    seed: int,
    pilco_episodes: int = 15,
    iterations: int = 30,
    basis: int = 10,
    q_episodes: int = 300,
    log: bool = False,
) -> dict[str, Any]:
    """One method of Table II on one seed (PILCO with or without the marker term, or
    Q-learning) on the default shirt task; returns its summary. ``log`` prints the learner's
    progress lines (``clothfold shirt learn`` does; a sweep shows its bar instead)."""
    from clothfold.learn.gp import GPConfig
    from clothfold.tasks.shirt.pilco import ShirtPilcoConfig, run_shirt_pilco
    from clothfold.tasks.shirt.qlearning import ShirtQConfig, run_shirt_qlearning
    from clothfold.tasks.shirt.task import default_task

    if method not in SHIRT_METHODS:
        raise InvalidArgumentError(f"method: must be one of {SHIRT_METHODS}, got {method!r}", "method")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    task = default_task()
    # one padding bucket holds every PILCO data set of the run (10 transitions an episode)
    gp = GPConfig(max_iterations=80, pad_to=max(100, 10 * int(pilco_episodes)))
    pilco = ShirtPilcoConfig(
        max_episodes=int(pilco_episodes), policy_iterations=int(iterations), n_basis=int(basis), gp=gp
    )
    qcfg = ShirtQConfig(max_episodes=int(q_episodes))
    if method == "qlearning":
        settings: dict[str, Any] = {"qlearning": asdict(qcfg)}
    else:
        pilco = replace(pilco, marker_term=(method == "pilco"))
        settings = {"pilco": asdict(pilco)}
    tc = task.config
    settings["task"] = {
        "n_moves": tc.n_moves,
        "step_seconds": tc.step_seconds,
        "success_threshold": tc.success_threshold,
        "success_run": tc.success_run,
        "grid_step": tc.grid_step,
    }
    start = time.perf_counter()

    def summarise(run: Any, complete: bool) -> dict[str, Any]:
        return {
            "method": run.method,
            "seed": run.seed,
            "complete": complete,
            "episodes": run.episodes,
            "success": run.success,
            "E_m": run.e_m,
            "final_E_m": run.e_m[-1] if run.e_m else None,
            "cost": run.cost,
            "seconds": run.seconds,
            "wall_seconds": time.perf_counter() - start,
            "final_hand": run.final_hand,
            "final_controls": run.final_controls,
            "extra": run.extra,
            "settings": settings,
        }

    def on_episode(run: Any) -> None:
        write_json(out / SUMMARY, summarise(run, False))

    printer = print if log else None
    if method == "qlearning":
        run = run_shirt_qlearning(task, qcfg, seed=seed, log=printer, on_episode=on_episode)
    else:
        from clothfold.learn._jax import enable_compilation_cache

        enable_compilation_cache()  # a second run of the same configuration compiles nothing
        run = run_shirt_pilco(task, pilco, seed=seed, log=printer, on_episode=on_episode)
    return summarise(run, True)


def shirt_specs(
    out: str | Path,
    methods: Sequence[str],
    seeds: Sequence[int],
    *,
    function: str = "clothfold.sweeps.studies:shirt_run",
    **settings: Any,
) -> list[RunSpec]:
    """Table II's runs, seed by seed and every method on each (so a sweep cut short still
    compares the methods), into ``out/<method>-<seed>/``; ``settings`` go to :func:`shirt_run`
    (or to ``function``, a run function taking the same arguments)."""
    unknown = [m for m in methods if m not in SHIRT_METHODS]
    if unknown or not methods:
        raise InvalidArgumentError(f"methods: expected some of {SHIRT_METHODS}, got {list(methods)}", "methods")
    runs = [
        ({"method": m, "seed": s, **settings}, f"{m}-{s}", f"shirt {m} seed {s}")
        for s in _seeds(seeds)
        for m in methods
    ]
    return _specs(function, out, runs)


def _seeds(seeds: Sequence[int]) -> list[int]:
    if not seeds:
        raise InvalidArgumentError("seeds: no seed given", "seeds")
    return [int(s) for s in seeds]


def _specs(function: str, out: str | Path, runs: Sequence[tuple[dict[str, Any], str, str]]) -> list[RunSpec]:
    """The specs of ``function`` from (kwargs, run directory under ``out``, label) triples."""
    return [RunSpec(function, kwargs, Path(out) / name, label=label) for kwargs, name, label in runs]


def pilco_run(
    out: Path,
    system: str,
    seed: int,
    episodes: int = 15,
    iterations: int = 150,
    restarts: int = 2,
    basis: int = 10,
    horizon: float = 4.0,
    log: bool = False,
) -> dict[str, Any]:
    """PILCO on a benchmark swing-up (``cartpole`` or ``pendulum``) with one seed; writes
    ``out/cost.png`` too and returns the summary. ``log`` prints a line per episode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from clothfold.envs import cartpole, pendulum
    from clothfold.learn.pilco import PilcoConfig, run_pilco

    if system not in PILCO_SYSTEMS:
        raise InvalidArgumentError(f"system: must be one of {PILCO_SYSTEMS}, got {system!r}", "system")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plant = cartpole() if system == "cartpole" else pendulum()
    config = PilcoConfig(
        horizon=horizon, n_basis=basis, max_episodes=episodes, policy_iterations=iterations, policy_restarts=restarts
    )
    start = time.perf_counter()
    records: list[Any] = []

    def summarise(complete: bool) -> dict[str, Any]:
        first = next((k + 1 for k, e in enumerate(records) if e.success), None)
        learnt = [e for e in records if not e.random]
        return {
            "system": system,
            "seed": seed,
            "complete": complete,
            "episodes": first,
            "success": first is not None,
            "interaction_seconds": None if first is None else first * config.horizon,
            "cost": [e.cost for e in records],
            "predicted_cost": [None if e.random else e.predicted_cost for e in records],
            "episode_success": [e.success for e in records],
            "gp_seconds": [e.gp_seconds for e in learnt],
            "optimisation_seconds": [e.optimisation_seconds for e in learnt],
            "optimisation_cpu_seconds": [e.optimisation_cpu_seconds for e in learnt],
            "restarts": [e.restarts for e in learnt],
            "evaluations": [e.evaluations for e in learnt],
            "wall_seconds": time.perf_counter() - start,
            "config": {
                "horizon": config.horizon,
                "dt": plant.dt,
                "n_basis": config.n_basis,
                "policy_iterations": config.policy_iterations,
                "policy_restarts": config.policy_restarts,
                "max_episodes": config.max_episodes,
                "control_limit": float(np.asarray(plant.control_limit)[0]),
                "cost_width": plant.cost_width,
                "success": f"tip within {plant.cost_width} m of upright for the last {config.success_window} s",
            },
        }

    def on_episode(record: Any) -> None:
        records.append(record)
        write_json(out / SUMMARY, summarise(False), indent=2)

    # (the systems' frozen dataclasses satisfy System's read-only use; mypy wants settable members)
    from clothfold.learn._jax import enable_compilation_cache

    enable_compilation_cache()  # a second run of the same configuration compiles nothing
    result = run_pilco(plant, config, seed=seed, log=print if log else None, on_episode=on_episode)  # type: ignore[arg-type]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(range(len(result.costs)), result.costs, "o-", label="observed")
    ax.plot(range(len(records)), [np.nan if e.random else e.predicted_cost for e in records], "x--", label="predicted")
    ax.set_xlabel("episode (0 = random)")
    ax.set_ylabel(f"cost over {config.horizon:g} s")
    ax.set_title(f"PILCO {system}, seed {seed}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "cost.png", dpi=120)
    plt.close(fig)
    return summarise(True)


def pilco_specs(
    out: str | Path,
    system: str,
    seeds: Sequence[int],
    *,
    function: str = "clothfold.sweeps.studies:pilco_run",
    **settings: Any,
) -> list[RunSpec]:
    """The PILCO seeds of one benchmark into ``out/seed-<seed>/``; ``settings`` go to
    :func:`pilco_run` (or to ``function``, a run function taking the same arguments)."""
    if system not in PILCO_SYSTEMS:
        raise InvalidArgumentError(f"system: must be one of {PILCO_SYSTEMS}, got {system!r}", "system")
    runs = [({"system": system, "seed": s, **settings}, f"seed-{s}", f"pilco {system} seed {s}") for s in _seeds(seeds)]
    return _specs(function, out, runs)
