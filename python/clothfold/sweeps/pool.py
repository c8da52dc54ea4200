"""The local backend: ``workers`` processes of this machine, each running one run at a time.

Workers are spawned (never forked: no thread pool or JAX state is inherited) with the thread caps
of the runs they take in their environment, before the interpreter starts; a worker takes only
runs that declare the cores it was started for, and one is started for a new core count when
needed. A worker runs one run after another (imports and JAX's compilations are paid once per
worker, not per run), and the driver always knows which run each worker holds: a worker that
dies (SIGKILL, out of memory, a crash in native code) fails that run alone, under its own name,
and a fresh worker takes the next one. Nothing but the standard library is needed.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from clothfold.exceptions import InvalidArgumentError
from clothfold.sweeps.spec import RunSpec, execute, thread_env

__all__ = ["Outcome", "PoolBackend"]


@dataclass(frozen=True)
class Outcome:
    """How one run ended: its complete summary, or the error that stopped it."""

    spec: RunSpec
    summary: dict[str, Any] | None
    error: str | None


def _worker(conn: Connection) -> None:
    """A worker's loop: run each spec received, send back (summary, None) or (None, traceback);
    a None ends it, and so does the driver's death (an orphan would go on writing into a run
    directory that a resumed sweep is redoing)."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()
    while (spec := conn.recv()) is not None:
        try:
            summary = execute(spec)
        except Exception as exc:
            conn.send((None, "".join(traceback.format_exception(exc)).rstrip()))
        else:
            conn.send((summary, None))
    conn.close()


def _exit_with(parent: Any) -> None:
    parent.join()
    os._exit(1)


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"worker process killed by {name}"
    return f"worker process exited with status {exitcode} before reporting"


@dataclass
class _Worker:
    proc: Any
    conn: Connection
    cores: int
    spec: RunSpec | None = None
    attempt: int = 0


class PoolBackend:
    """Runs specs in ``workers`` local processes; a run whose worker dies is started again, on a
    fresh worker, up to ``retries`` times (a run that raises is not)."""

    name = "pool"

    def __init__(self, workers: int = 2, *, retries: int = 0) -> None:
        if not isinstance(workers, int) or workers < 1:
            raise InvalidArgumentError(f"workers: must be an integer >= 1, got {workers!r}", "workers")
        if not isinstance(retries, int) or retries < 0:
            raise InvalidArgumentError(f"retries: must be an integer >= 0, got {retries!r}", "retries")
        self.workers = workers
        self.retries = retries

    def describe(self) -> str:
        """A short description for the progress bar."""
        return f"{self.workers} local process{'es' if self.workers > 1 else ''}"

    def run(
        self, specs: Sequence[RunSpec], started: Callable[[RunSpec], None], finished: Callable[[Outcome], None]
    ) -> None:
        """Runs every spec; calls ``started`` when a worker takes a run and ``finished`` with each
        outcome as it arrives."""
        ctx = multiprocessing.get_context("spawn")
        pending: deque[tuple[RunSpec, int]] = deque((s, 0) for s in specs)
        idle: list[_Worker] = []
        busy: list[_Worker] = []

        def worker_for(cores: int) -> _Worker:
            for w in idle:
                if w.cores == cores:
                    idle.remove(w)
                    return w
            if idle and len(idle) + len(busy) >= self.workers:
                _stop(idle.pop(0))  # a worker of another core count makes room
            mine, theirs = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(theirs,), name=f"sweep-worker-{cores}", daemon=True)
            _start_with_env(proc, thread_env(cores))
            theirs.close()
            return _Worker(proc, mine, cores)

        try:
            while pending or busy:
                while pending and len(busy) < self.workers:
                    spec, attempt = pending.popleft()
                    w = worker_for(spec.cores)
                    w.spec, w.attempt = spec, attempt
                    w.conn.send(spec)
                    busy.append(w)
                    started(spec)
                ready = set(wait([o for w in busy for o in (w.conn, w.proc.sentinel)]))
                for w in [w for w in busy if w.conn in ready or w.proc.sentinel in ready]:
                    busy.remove(w)
                    assert w.spec is not None
                    message = _receive(w.conn)
                    if message is not None:
                        summary, error = message
                        idle.append(w)
                        finished(Outcome(w.spec, summary, error))
                        continue
                    w.proc.join()
                    w.conn.close()
                    if w.attempt < self.retries:
                        pending.appendleft((w.spec, w.attempt + 1))
                    else:
                        finished(Outcome(w.spec, None, _death(w.proc.exitcode)))
        finally:
            for w in busy:
                w.proc.kill()
            for w in idle + busy:
                _stop(w)


def _receive(conn: Connection) -> tuple[Any, Any] | None:
    """The worker's answer, or None when it died without one. (Read as soon as it is ready: a
    large summary fills the pipe, and the worker waits until it is read.)"""
    try:
        return conn.recv() if conn.poll() else None
    except (EOFError, OSError):
        return None


def _stop(w: _Worker) -> None:
    """Ends a worker: asks it to stop, then kills it if it has not within a few seconds."""
    try:
        w.conn.send(None)
    except OSError:
        pass
    w.proc.join(timeout=5)
    if w.proc.is_alive():
        w.proc.kill()
        w.proc.join()
    w.conn.close()


def _start_with_env(proc: Any, env: dict[str, str]) -> None:
    """Starts ``proc`` with ``env`` in its environment (a spawned process copies the parent's
    environment when it starts; the parent's own is restored at once)."""
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        proc.start()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
