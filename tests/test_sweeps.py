"""The sweep runner on the local pool: atomic summaries, resume, thread caps, a run that raises,
a worker killed mid-run, and the command-line options."""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError
from clothfold.sweeps import (
    PoolBackend,
    RunSpec,
    add_sweep_arguments,
    backend_from_args,
    is_complete,
    read_summary,
    run_sweep,
    thread_env,
    write_json,
)
from clothfold.sweeps.ray_backend import RayUnavailableError
from clothfold.sweeps.studies import pilco_specs, shirt_specs
from test_sweeps_support import PROBE, kill_when_running, killed_then_resumed, probes


def test_write_json_replaces_whole_or_not_at_all(tmp_path: Path) -> None:
    path = tmp_path / "run" / "summary.json"
    write_json(path, {"a": np.float64(1.5), "b": (1, 2), "c": np.arange(3), "p": tmp_path})
    before = path.read_bytes()
    assert json.loads(before) == {"a": 1.5, "b": [1, 2], "c": [0, 1, 2], "p": str(tmp_path)}
    with pytest.raises(TypeError):
        write_json(path, {"a": 1, "z": object()})  # fails half-way through the dump
    assert path.read_bytes() == before
    assert sorted(p.name for p in path.parent.iterdir()) == ["summary.json"]  # no temporary left
    path.write_text('{"complete": tr')  # a torn write from elsewhere: not complete, not an error
    assert read_summary(path.parent) is None and not is_complete(read_summary(path.parent))


@settings(max_examples=30, deadline=None)
@given(
    st.recursive(
        st.none() | st.booleans() | st.integers(-(10**6), 10**6) | st.floats(allow_nan=False) | st.text(max_size=5),
        lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3),
        max_leaves=10,
    )
)
def test_summaries_read_back_as_written(value) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        write_json(Path(d) / "summary.json", {"value": value, "complete": True})
        s = read_summary(d)
        assert s == {"value": value, "complete": True} and is_complete(s)


def test_thread_env_caps_every_pool_and_keeps_other_xla_flags() -> None:
    base = {"XLA_FLAGS": "--xla_dump_to=/tmp/x --xla_cpu_multi_thread_eigen=true intra_op_parallelism_threads=8"}
    env = thread_env(3, base)
    assert env["RAYON_NUM_THREADS"] == env["OMP_NUM_THREADS"] == env["OPENBLAS_NUM_THREADS"] == "3"
    assert env["XLA_FLAGS"] == "--xla_dump_to=/tmp/x --xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=3"
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InvalidArgumentError, match="cores"):
            thread_env(bad)


def test_run_spec_rejects_what_a_worker_could_not_run(tmp_path: Path) -> None:
    with pytest.raises(InvalidArgumentError, match="function"):
        RunSpec(lambda out: {}, {}, tmp_path)
    with pytest.raises(InvalidArgumentError, match="kwargs"):
        RunSpec(PROBE, {"out": 1}, tmp_path)
    with pytest.raises(InvalidArgumentError, match="cores"):
        RunSpec(PROBE, {}, tmp_path, cores=0)
    spec = RunSpec("no_colon", {"seed": 0}, tmp_path)
    out = run_sweep([spec], backend=PoolBackend(1), stream=io.StringIO())
    assert "function: expected 'package.module:name'" in out.failures[0].error
    with pytest.raises(InvalidArgumentError, match="specs"):
        run_sweep(probes(tmp_path, [0]) * 2)
    with pytest.raises(InvalidArgumentError, match="workers"):
        PoolBackend(0)


def test_runs_complete_with_their_thread_caps(tmp_path: Path) -> None:
    specs = probes(tmp_path, [0, 1, 2]) + [RunSpec(PROBE, {"seed": 3}, tmp_path / "wide", cores=2)]
    seen = []
    out = run_sweep(specs, backend=PoolBackend(2), on_result=lambda spec, s: seen.append(spec.label))
    assert out.complete and out.exit_status == 0 and out.ran == 4 and out.kept == 0
    assert list(out.summaries) == [s.run_dir for s in specs] and sorted(seen) == sorted(s.label for s in specs)
    for spec in specs:
        s = read_summary(spec.run_dir)
        assert s == out.summaries[spec.run_dir] and s["complete"] is True and s["run_spec"] == spec.identity()
        assert s["eigenvalue_sum"] == pytest.approx(s["trace"], abs=1e-9)
        threads = s["worker"]["threads"]
        assert threads["RAYON_NUM_THREADS"] == threads["OMP_NUM_THREADS"] == str(spec.cores)
        assert f"intra_op_parallelism_threads={spec.cores}" in threads["XLA_FLAGS"]
        assert s["worker"]["blas_threads"] in (None, spec.cores)
        assert s["worker"]["pid"] != os.getpid()
    assert "RAYON_NUM_THREADS" not in os.environ or os.environ["RAYON_NUM_THREADS"] != "2"


def test_a_run_that_raises_is_reported_and_the_others_complete(tmp_path: Path) -> None:
    specs = probes(tmp_path, [0, 2]) + [RunSpec(PROBE, {"seed": 1, "fail": True}, tmp_path / "bad", label="bad")]
    stream = io.StringIO()
    out = run_sweep(specs, backend=PoolBackend(2), stream=stream)
    assert out.exit_status == 1 and len(out.summaries) == 2 and [f.label for f in out.failures] == ["bad"]
    assert "ProbeFailure: probe seed 1 failed on purpose" in out.failures[0].error
    assert out.failures[0].headline() == "clothfold.sweeps.probe.ProbeFailure: probe seed 1 failed on purpose"
    assert "1 of 3 runs failed" in stream.getvalue() and "bad" in stream.getvalue()
    assert not is_complete(read_summary(tmp_path / "bad"))


def test_resume_keeps_complete_runs_and_redoes_the_rest(tmp_path: Path) -> None:
    specs = probes(tmp_path, [0, 1, 2])
    run_sweep(specs, backend=PoolBackend(2))
    with pytest.raises(InvalidArgumentError, match="resume"):
        run_sweep(specs)  # an output that holds a sweep is not reused silently
    with pytest.raises(InvalidArgumentError, match=r"other settings \(differing size\)"):
        run_sweep(probes(tmp_path, [0, 1, 2], size=5), resume=True)
    with pytest.raises(InvalidArgumentError, match="function"):
        run_sweep([RunSpec("clothfold.sweeps.studies:shirt_run", {"seed": 0}, specs[0].run_dir)], resume=True)
    kept = {s.run_dir: (s.run_dir / "summary.json").read_bytes() for s in specs}
    # A run stopped part-way: its summary says incomplete and it left a stray file behind.
    write_json(specs[1].run_dir / "summary.json", {"complete": False})
    (specs[1].run_dir / "stale.npy").write_bytes(b"x")
    out = run_sweep(specs, backend=PoolBackend(2), resume=True)
    assert out.complete and out.kept == 2 and out.ran == 1
    assert not (specs[1].run_dir / "stale.npy").exists()
    for spec in (specs[0], specs[2]):
        assert (spec.run_dir / "summary.json").read_bytes() == kept[spec.run_dir]
    redone = read_summary(specs[1].run_dir)
    assert {**redone, "worker": None} == {**json.loads(kept[specs[1].run_dir]), "worker": None}  # same seed
    assert run_sweep(specs, resume=True).ran == 0


def test_a_killed_worker_is_reported_and_resume_finishes_the_sweep(tmp_path: Path) -> None:
    killed_then_resumed(tmp_path, PoolBackend(2))
    stream = io.StringIO()
    run_sweep([], stream=stream)
    assert stream.getvalue() == ""


def test_a_killed_worker_is_retried_when_asked(tmp_path: Path) -> None:
    release = tmp_path / "release"
    victim = RunSpec(PROBE, {"seed": 7, "hold": str(release)}, tmp_path / "victim")
    killed: list[int] = []
    killer = threading.Thread(target=kill_when_running, args=(victim.run_dir / "pid", release, killed))
    killer.start()
    try:
        out = run_sweep([victim], backend=PoolBackend(1, retries=1))
    finally:
        release.touch()
        killer.join()
    assert out.complete and out.summaries[victim.run_dir]["worker"]["pid"] != killed[0]


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_sweep_arguments(p, workers=3)
    return p.parse_args(argv)


def test_sweep_arguments_choose_the_backend(monkeypatch) -> None:
    b = backend_from_args(_parse([]))
    assert isinstance(b, PoolBackend) and b.workers == 3 and b.retries == 0
    b = backend_from_args(_parse(["--workers", "1", "--retries", "2"]))
    assert isinstance(b, PoolBackend) and b.workers == 1 and b.retries == 2
    assert _parse(["--resume"]).resume and not _parse([]).resume
    with pytest.raises(InvalidArgumentError, match="ray_address"):
        backend_from_args(_parse(["--ray", "--ray-address", "auto"]))
    with pytest.raises(InvalidArgumentError, match="workers"):
        backend_from_args(_parse(["--ray-address", "auto", "--workers", "2"]))
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    with pytest.raises(RayUnavailableError, match=r"pip install 'clothfold\[cluster\]'"):
        backend_from_args(_parse(["--ray"]))


def test_study_specs_lay_out_the_runs(tmp_path: Path) -> None:
    specs = shirt_specs(tmp_path, ["pilco", "qlearning"], [0, 1], q_episodes=5)
    assert [s.run_dir.name for s in specs] == ["pilco-0", "qlearning-0", "pilco-1", "qlearning-1"]
    assert specs[1].kwargs == {"method": "qlearning", "seed": 0, "q_episodes": 5}
    assert [s.run_dir.name for s in pilco_specs(tmp_path, "pendulum", [3, 5])] == ["seed-3", "seed-5"]
    with pytest.raises(InvalidArgumentError, match="methods"):
        shirt_specs(tmp_path, ["nope"], [0])
    with pytest.raises(InvalidArgumentError, match="system"):
        pilco_specs(tmp_path, "acrobot", [0])
    with pytest.raises(InvalidArgumentError, match="seeds"):
        pilco_specs(tmp_path, "pendulum", [])


DRIVER = """
import sys
from pathlib import Path
from clothfold.sweeps import PoolBackend, RunSpec, run_sweep
root = Path(sys.argv[1])
specs = [RunSpec("clothfold.sweeps.probe:probe_run", {"seed": s}, root / f"seed_{s}") for s in (0, 1)]
specs.append(RunSpec("clothfold.sweeps.probe:probe_run", {"seed": 2, "hold": str(root / "release")}, root / "held"))
run_sweep(specs, backend=PoolBackend(1))
"""


def test_a_killed_driver_takes_its_workers_and_resume_finishes(tmp_path: Path) -> None:
    import subprocess

    driver = subprocess.Popen([sys.executable, "-c", DRIVER, str(tmp_path)])
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "held" / "pid").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        worker = int((tmp_path / "held" / "pid").read_text())
    finally:
        driver.kill()
        driver.wait()
    deadline = time.monotonic() + 60
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(worker)  # no orphan goes on writing into the run directory
    finished = {s: (tmp_path / f"seed_{s}" / "summary.json").read_bytes() for s in (0, 1)}
    (tmp_path / "release").touch()
    specs = [RunSpec(PROBE, {"seed": s}, tmp_path / f"seed_{s}") for s in (0, 1)]
    specs.append(RunSpec(PROBE, {"seed": 2, "hold": str(tmp_path / "release")}, tmp_path / "held"))
    out = run_sweep(specs, backend=PoolBackend(1), resume=True)
    assert out.complete and out.kept == 2 and out.ran == 1
    assert all((tmp_path / f"seed_{s}" / "summary.json").read_bytes() == finished[s] for s in (0, 1))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (exited, not yet reaped by its new parent) is not running
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False
