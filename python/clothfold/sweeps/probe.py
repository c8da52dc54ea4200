"""A study of milliseconds that checks a backend: :func:`probe_run` does a little seeded numeric
work and reports where it ran and the thread caps it saw.

Point a sweep of probes at a new cluster before a real study (``docs/sweeps.md``): every run
should report its declared cores in ``threads`` and its result should not depend on the node.
``hold`` keeps a run in flight until a file appears (to stop a sweep mid-run on purpose) and
``fail`` makes it raise, so the runner's handling of dead and failing runs can be exercised.
"""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path
from typing import Any

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.sweeps.spec import THREAD_VARIABLES

__all__ = ["ProbeFailure", "probe_run"]


class ProbeFailure(RuntimeError):
    """The failure a probe run raises when asked to (``fail=True``)."""


def _blas_threads() -> int | None:
    from threadpoolctl import threadpool_info

    counts = [int(p["num_threads"]) for p in threadpool_info() if p.get("user_api") == "blas"]
    return max(counts) if counts else None


def probe_run(
    out: Path, seed: int, size: int = 48, fail: bool = False, hold: str | None = None, hold_timeout: float = 120.0
) -> dict[str, Any]:
    """The eigenvalues of a seeded random symmetric ``size`` × ``size`` matrix (their sum equals
    its trace, which the summary records beside them), the host, the process and its thread
    caps. With ``hold``, the run writes ``out/pid`` and waits (at most ``hold_timeout`` seconds)
    until the file ``hold`` exists; with ``fail``, it raises :class:`ProbeFailure`."""
    if not isinstance(size, int) or size < 1:
        raise InvalidArgumentError(f"size: must be an integer >= 1, got {size!r}", "size")
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((size, size))
    m = a + a.T
    eig = np.linalg.eigvalsh(m)
    if hold is not None:
        (out / "pid").write_text(str(os.getpid()))
        deadline = time.monotonic() + hold_timeout
        while not Path(hold).exists():
            if time.monotonic() > deadline:
                raise TimeoutError(f"hold: {hold} did not appear within {hold_timeout} s")
            time.sleep(0.02)
    if fail:
        raise ProbeFailure(f"probe seed {seed} failed on purpose")
    np.save(out / "eigenvalues.npy", eig)
    return {
        "seed": seed,
        "size": size,
        "eigenvalue_sum": float(eig.sum()),
        "trace": float(np.trace(m)),
        "largest": float(eig[-1]),
        "worker": {
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "threads": {name: os.environ.get(name) for name in (*THREAD_VARIABLES, "XLA_FLAGS")},
            "blas_threads": _blas_threads(),
        },
    }
