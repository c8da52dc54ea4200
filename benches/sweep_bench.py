"""The sweep runner's cost: a small towel sweep and a sweep of probes (runs of milliseconds) on the
local process pool (1 and 2 workers) and on a local Ray (1 and 2 CPUs, started by the sweep),
against the same runs one after another in this process.

For each backend: the wall time of the runs (for Ray including its start and shutdown), the
speed-up over the serial runs, and the overhead per run, ``(wall × workers − serial) / runs``:
the worker-seconds each run costs beyond its own work (worker start, imports, transfers,
scheduling). The demonstrations are recorded and cleaned once, outside the timings.

    python benches/sweep_bench.py [--seeds 2] [--probes 20]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from clothfold.learn import PowerConfig
from clothfold.sweeps import Backend, PoolBackend, RunSpec, execute, run_sweep
from clothfold.sweeps.ray_backend import RayBackend, import_ray
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.learning import LearnConfig, load_training_set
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


def compare(title: str, make_specs: Callable[[str], list[RunSpec]], n: int) -> None:
    """Times ``make_specs(tag)``'s runs serially (after a warm-up run) and on every backend."""
    specs = make_specs("serial")
    execute(specs[0])
    t0 = time.perf_counter()
    for spec in specs:
        execute(spec)
    serial = time.perf_counter() - t0
    print(f"\n{title}: {n} runs, serial in this process {serial:.2f} s ({1000 * serial / n:.1f} ms a run)")
    print("| backend | wall (s) | speed-up over serial | overhead per run (ms) |")
    print("|---|---|---|---|")
    for name, workers, backend in backends():
        t0 = time.perf_counter()
        outcome = run_sweep(make_specs(name.replace(" ", "_").replace(",", "")), backend=backend, progress=False)
        wall = time.perf_counter() - t0
        assert outcome.complete, outcome.failures
        print(f"| {name} | {wall:.2f} | {serial / wall:.2f} | {1000 * (wall * workers - serial) / n:.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="towel seeds (each runs two methods)")
    parser.add_argument("--probes", type=int, default=20, help="probe runs")
    args = parser.parse_args()
    ray = import_ray(loopback=True)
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
        record_demonstrations(root / "demos", 4, seed=2, task=config.task, progress=False)
        # One run through the towel sweep writes the training set every timed run reads.
        towel_sweep(root / "setup", 1, demos=root / "demos", methods=METHODS[:1], config=config, bar=False)
        training = root / "setup" / "training_set.npz"
        digest = training_digest(load_training_set(root / "demos"))
        compare(
            "towel sweep (10 x 6 towel, 2 methods, <= 4 rollouts a run)",
            lambda tag: towel_specs(root / tag, training, digest, METHODS, args.seeds, config),
            len(METHODS) * args.seeds,
        )
        compare(
            "probe sweep (a 48 x 48 symmetric eigenproblem a run)",
            lambda tag: [
                RunSpec("clothfold.sweeps.probe:probe_run", {"seed": s}, root / "probe" / tag / str(s))
                for s in range(args.probes)
            ],
            args.probes,
        )


if __name__ == "__main__":
    main()
