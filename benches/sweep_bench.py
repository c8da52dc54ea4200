"""The sweep runner's cost: a small towel sweep and a sweep of probes (runs of milliseconds) on the
local process pool (1 and 2 workers) and on a local Ray (1 and 2 CPUs, started by the sweep),
against the same runs one after another in this process.

For each backend: the wall time of the sweep (for Ray including its start and shutdown), the
speed-up over the serial runs, and the overhead per run, ``(wall × workers − serial) / runs``:
the worker-seconds each run costs beyond its own work (process start, imports, transfers,
scheduling). On a 2-core machine shared with other work, 2 workers cannot reach a speed-up of 2.

    python benches/sweep_bench.py [--seeds 2] [--probes 20]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from clothfold.learn import PowerConfig
from clothfold.sweeps import Backend, PoolBackend, RunSpec, execute, run_sweep
from clothfold.sweeps.ray_backend import RayBackend, import_ray
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.learning import LearnConfig, TrainingSet
from clothfold.tasks.towel.record import record_demonstrations
from clothfold.tasks.towel.rollout import RolloutConfig
from clothfold.tasks.towel.sweep import run_sweep as towel_sweep
from clothfold.tasks.towel.sweep import towel_specs, training_digest

METHODS = ("explore", "rl_random")


def backends() -> list[tuple[str, int, Backend]]:
    return [
        ("pool, 1 worker", 1, PoolBackend(1)),
        ("pool, 2 workers", 2, PoolBackend(2)),
        ("Ray, 1 CPU", 1, RayBackend(num_cpus=1)),
        ("Ray, 2 CPUs", 2, RayBackend(num_cpus=2)),
    ]


def _slug(name: str) -> str:
    return name.replace(" ", "_").replace(",", "")


def table(title: str, n: int, serial: float, rows: list[tuple[str, int, float]]) -> None:
    print(f"\n{title}: {n} runs, serial in this process {serial:.2f} s ({1000 * serial / n:.1f} ms a run)")
    print("| backend | wall (s) | speed-up over serial | overhead per run (ms) |")
    print("|---|---|---|---|")
    for name, workers, wall in rows:
        print(f"| {name} | {wall:.2f} | {serial / wall:.2f} | {1000 * (wall * workers - serial) / n:.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="towel seeds (each runs two methods)")
    parser.add_argument("--probes", type=int, default=20, help="probe runs")
    args = parser.parse_args()
    ray = import_ray()
    t0 = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    t1 = time.perf_counter()
    ray.shutdown()
    print(f"local Ray, 2 CPUs: start {t1 - t0:.2f} s, shutdown {time.perf_counter() - t1:.2f} s")
    config = LearnConfig(
        clusters=2,
        power=PowerConfig(max_rollouts=2),
        rollout=RolloutConfig(observe="exact"),
        task=TowelTask(nx=10, ny=6),
    )
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        demos = root / "demos"
        record_demonstrations(demos, 4, seed=2, task=config.task, progress=False)
        rows = []
        for name, workers, backend in backends():
            t0 = time.perf_counter()
            out = towel_sweep(
                root / _slug(name),
                args.seeds,
                demos=demos,
                methods=METHODS,
                config=config,
                backend=backend,
                bar=False,
            )
            wall = time.perf_counter() - t0
            assert out["complete"], out["failures"]
            rows.append((name, workers, wall))
        # The serial baseline: the same runs in this process, after a warm-up run (imports paid).
        training = root / _slug(backends()[0][0]) / "training_set.npz"
        with np.load(training) as f:
            digest = training_digest(
                TrainingSet(
                    f["observations"], f["actions"], [str(n) for n in f["names"]], [str(n) for n in f["skipped"]]
                )
            )
        specs = towel_specs(root / "serial", training, digest, METHODS, args.seeds, config)
        execute(specs[0])
        t0 = time.perf_counter()
        for spec in specs:
            execute(spec)
        serial = time.perf_counter() - t0
        table("towel sweep (10 x 6 towel, 2 methods, <= 4 rollouts a run)", len(specs), serial, rows)

        probes = [
            RunSpec("clothfold.sweeps.probe:probe_run", {"seed": s}, root / "probe_serial" / str(s))
            for s in range(args.probes)
        ]
        execute(probes[0])
        t0 = time.perf_counter()
        for spec in probes:
            execute(spec)
        serial = time.perf_counter() - t0
        rows = []
        for name, workers, backend in backends():
            specs = [RunSpec(p.function, p.kwargs, root / "probe" / _slug(name) / str(k)) for k, p in enumerate(probes)]
            t0 = time.perf_counter()
            outcome = run_sweep(specs, backend=backend, progress=False)
            wall = time.perf_counter() - t0
            assert outcome.complete
            rows.append((name, workers, wall))
        table("probe sweep (a 48 x 48 eigenproblem a run)", len(probes), serial, rows)


if __name__ == "__main__":
    main()
