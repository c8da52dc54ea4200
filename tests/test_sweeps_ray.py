"""The sweep runner on Ray: a local cluster of 2 CPUs, started here and shut down after. The same
seeds give the same summaries as on the local pool; a killed worker and a run that raises are
reported and a resume finishes the sweep; a run sees its thread caps."""

from __future__ import annotations

import importlib.util
import io
from pathlib import Path

import pytest

from clothfold.sweeps import PoolBackend, RunSpec, read_summary, run_sweep
from clothfold.sweeps.ray_backend import RayBackend, import_ray
from test_sweeps_support import PROBE, killed_then_resumed, probes

ray = import_ray(loopback=True) if importlib.util.find_spec("ray") else pytest.importorskip("ray")


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    assert ray.util.get_node_ip_address() == "127.0.0.1"  # a local cluster: loopback only
    yield RayBackend()
    ray.shutdown()


def _without_worker(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "worker"}


def test_same_seeds_same_summaries_on_the_pool_and_on_ray(cluster, tmp_path: Path) -> None:
    on_pool = run_sweep(probes(tmp_path / "pool", range(4)), backend=PoolBackend(2))
    on_ray = run_sweep(probes(tmp_path / "ray", range(4)), backend=cluster)
    assert on_pool.complete and on_ray.complete
    pool = [_without_worker(s) for s in on_pool.summaries.values()]
    assert pool == [_without_worker(s) for s in on_ray.summaries.values()]
    for s in range(4):
        a = (tmp_path / "pool" / f"seed_{s}" / "eigenvalues.npy").read_bytes()
        assert a == (tmp_path / "ray" / f"seed_{s}" / "eigenvalues.npy").read_bytes()
    assert ray.is_initialized()  # a Ray this process started is left to its owner


def test_a_run_on_ray_sees_its_thread_caps(cluster, tmp_path: Path) -> None:
    specs = [RunSpec(PROBE, {"seed": 0}, tmp_path / "one"), RunSpec(PROBE, {"seed": 1}, tmp_path / "two", cores=2)]
    out = run_sweep(specs, backend=cluster)
    for spec in specs:
        threads = out.summaries[spec.run_dir]["worker"]["threads"]
        assert threads["RAYON_NUM_THREADS"] == threads["OPENBLAS_NUM_THREADS"] == str(spec.cores)
        assert f"intra_op_parallelism_threads={spec.cores}" in threads["XLA_FLAGS"]
        assert out.summaries[spec.run_dir]["worker"]["blas_threads"] in (None, spec.cores)
    with pytest.raises(Exception, match="cores"):
        run_sweep([RunSpec(PROBE, {"seed": 0}, tmp_path / "wide", cores=3)], backend=cluster)


def test_a_run_that_raises_on_ray_is_reported(cluster, tmp_path: Path) -> None:
    specs = [*probes(tmp_path, [0, 1]), RunSpec(PROBE, {"seed": 2, "fail": True}, tmp_path / "bad", label="bad")]
    out = run_sweep(specs, backend=cluster, stream=io.StringIO())
    assert out.exit_status == 1 and len(out.summaries) == 2 and [f.label for f in out.failures] == ["bad"]
    assert "probe seed 2 failed on purpose" in out.failures[0].headline()
    assert read_summary(tmp_path / "bad") is None


def test_a_killed_ray_worker_is_reported_and_resume_finishes(cluster, tmp_path: Path) -> None:
    killed_then_resumed(tmp_path, cluster)
