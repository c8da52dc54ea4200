"""Helpers shared by the sweep tests (no tests here): probe specs, and a sweep whose worker is
killed mid-run and then resumed."""

from __future__ import annotations

import io
import os
import signal
import threading
import time
from pathlib import Path

from clothfold.sweeps import RunSpec, is_complete, read_summary, run_sweep

__all__ = ["PROBE", "kill_when_running", "killed_then_resumed", "probes"]

PROBE = "clothfold.sweeps.probe:probe_run"


def probes(root: Path, seeds, **kwargs) -> list[RunSpec]:
    return [RunSpec(PROBE, {"seed": s, **kwargs}, root / f"seed_{s}", label=f"probe {s}") for s in seeds]


def kill_when_running(pid_file: Path, release: Path, killed: list[int]) -> None:
    """Waits (bounded) for the held run to write its pid, SIGKILLs that process, then lets held
    runs go on."""
    deadline = time.monotonic() + 120
    pid = None
    while pid is None and time.monotonic() < deadline:
        try:
            pid = int(pid_file.read_text())
        except (OSError, ValueError):  # not written yet, or being written
            time.sleep(0.02)
    if pid is None:
        release.touch()
        return
    os.kill(pid, signal.SIGKILL)
    killed.append(pid)
    release.touch()


def killed_then_resumed(tmp_path: Path, backend) -> None:
    """A sweep whose worker is killed mid-run: the run is reported, the others finish; after a
    resume every run is complete and the finished ones are byte for byte as they were."""
    release = tmp_path / "release"
    victim = RunSpec(PROBE, {"seed": 7, "hold": str(release)}, tmp_path / "victim", label="victim")
    specs = [*probes(tmp_path, [0, 1]), victim, *probes(tmp_path, [2, 3])]
    killed: list[int] = []
    killer = threading.Thread(target=kill_when_running, args=(victim.run_dir / "pid", release, killed))
    killer.start()
    try:
        out = run_sweep(specs, backend=backend, stream=io.StringIO())
    finally:
        release.touch()
        killer.join()
    assert killed and out.exit_status == 1 and [f.label for f in out.failures] == ["victim"]
    finished = {s.run_dir: (s.run_dir / "summary.json").read_bytes() for s in specs if s is not victim}
    assert len(finished) == 4 and not is_complete(read_summary(victim.run_dir))
    again = run_sweep(specs, backend=backend, resume=True)
    assert again.complete and again.kept == 4 and again.ran == 1
    assert all(is_complete(read_summary(s.run_dir)) for s in specs)
    for d, data in finished.items():
        assert (d / "summary.json").read_bytes() == data
