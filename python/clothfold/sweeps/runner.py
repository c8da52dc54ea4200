"""The sweep: which runs to do, on which backend, with one progress bar and a list of failures.

:func:`run_sweep` reads every run directory first. A run whose ``summary.json`` says complete is
kept and not run again (it needs ``resume``: a sweep never silently reuses an output directory,
and a complete run made with other settings is an error, not a mix); any other run directory is
emptied and the run done again. Then the backend runs the rest, and each outcome updates the bar
(done, failed, running) and calls ``on_result``, so a study can rebuild its table from the
summaries on disk after every run. Failures are collected with their error, printed at the end
and returned; :attr:`SweepOutcome.exit_status` is non-zero when any run failed.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TextIO

from tqdm import tqdm

from clothfold.exceptions import InvalidArgumentError
from clothfold.sweeps.pool import Outcome, PoolBackend
from clothfold.sweeps.spec import RunSpec
from clothfold.sweeps.summary import is_complete, read_summary

__all__ = ["Backend", "Failure", "SweepOutcome", "complete_summaries", "run_sweep"]


class Backend(Protocol):
    """What runs the specs: :class:`~clothfold.sweeps.pool.PoolBackend` or
    :class:`~clothfold.sweeps.ray_backend.RayBackend`."""

    name: str

    def describe(self) -> str: ...

    def run(
        self, specs: Sequence[RunSpec], started: Callable[[RunSpec], None], finished: Callable[[Outcome], None]
    ) -> None: ...


@dataclass(frozen=True)
class Failure:
    """A run that did not complete: its label, directory and error (a traceback, or how its
    worker died)."""

    label: str
    run_dir: Path
    error: str

    def headline(self) -> str:
        """The error's last line."""
        lines = [line for line in self.error.splitlines() if line.strip()]
        return lines[-1].strip() if lines else "unknown error"


@dataclass
class SweepOutcome:
    """A finished sweep: the complete summaries (by run directory, in the specs' order), the
    runs kept from before, the runs done now and the failures."""

    summaries: dict[Path, dict[str, Any]] = field(default_factory=dict)
    kept: int = 0
    ran: int = 0
    failures: list[Failure] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """Whether every run is complete."""
        return not self.failures

    @property
    def exit_status(self) -> int:
        """0 when every run completed, 1 otherwise."""
        return 0 if self.complete else 1


def complete_summaries(specs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """The complete summaries on disk of ``specs``' runs, in their order (what a table of a
    finished or stopped sweep is built from)."""
    found = [read_summary(spec.run_dir) for spec in specs]
    return [s for s in found if s is not None and is_complete(s)]


def _check_dirs(specs: Sequence[RunSpec]) -> None:
    seen: set[Path] = set()
    for s in specs:
        d = s.run_dir.resolve()
        if d in seen:
            raise InvalidArgumentError(f"specs: two runs share the directory {s.run_dir}", "specs")
        seen.add(d)


def _difference(summary: dict[str, Any], spec: RunSpec) -> str:
    """What differs between the run on disk and ``spec``, in a few words."""
    old, new = summary.get("run_spec"), spec.identity()
    if not isinstance(old, dict):
        return "it has no run_spec: it was not written by this runner"
    if old.get("function") != new["function"]:
        return f"function {old.get('function')} there, {new['function']} now"
    was = old.get("kwargs") if isinstance(old.get("kwargs"), dict) else {}
    keys = sorted(k for k in set(was) | set(new["kwargs"]) if was.get(k) != new["kwargs"].get(k))
    return "differing " + ", ".join(keys)


def _plan(specs: Sequence[RunSpec], resume: bool, outcome: SweepOutcome) -> list[RunSpec]:
    """The runs still to do; complete ones go into ``outcome``."""
    todo = []
    for spec in specs:
        summary = read_summary(spec.run_dir)
        if not is_complete(summary):
            todo.append(spec)
            continue
        assert summary is not None
        if not resume:
            raise InvalidArgumentError(
                f"resume: {spec.run_dir} holds a complete run; continue the sweep with resume (--resume) "
                "or write to another directory",
                "resume",
            )
        if summary.get("run_spec") != spec.identity():
            raise InvalidArgumentError(
                f"resume: {spec.run_dir} holds a run made with other settings ({_difference(summary, spec)}); "
                "resume with the same settings or write to another directory",
                "resume",
            )
        outcome.summaries[spec.run_dir] = summary
        outcome.kept += 1
    return todo


def run_sweep(
    specs: Sequence[RunSpec],
    *,
    backend: Backend | None = None,
    resume: bool = False,
    desc: str = "sweep",
    progress: bool | None = None,
    on_result: Callable[[RunSpec, dict[str, Any]], None] | None = None,
    stream: TextIO | None = None,
) -> SweepOutcome:
    """Runs ``specs`` on ``backend`` (default two local processes); see the module doc.
    ``progress`` None shows the bar only on a terminal; failures are printed to ``stream``
    (default stderr) at the end."""
    specs = list(specs)
    _check_dirs(specs)
    backend = backend or PoolBackend()
    outcome = SweepOutcome()
    todo = _plan(specs, resume, outcome)
    for spec in todo:
        if spec.run_dir.exists():
            shutil.rmtree(spec.run_dir)
    stream = stream or sys.stderr
    running: set[Path] = set()
    bar = tqdm(
        total=len(specs),
        initial=outcome.kept,
        desc=f"{desc} ({backend.describe()})",
        unit="run",
        disable=(not progress) if progress is not None else None,
        file=stream,
    )

    def show(refresh: bool = True) -> None:
        bar.set_postfix_str(
            f"done {len(outcome.summaries)}, failed {len(outcome.failures)}, running {len(running)}", refresh=refresh
        )

    def started(spec: RunSpec) -> None:
        running.add(spec.run_dir)
        show()

    def finished(o: Outcome) -> None:
        running.discard(o.spec.run_dir)
        if o.summary is not None:
            outcome.summaries[o.spec.run_dir] = o.summary
            outcome.ran += 1
            if on_result is not None:
                on_result(o.spec, o.summary)
        else:
            outcome.failures.append(Failure(o.spec.label, o.spec.run_dir, o.error or "unknown error"))
            bar.write(f"failed: {o.spec.label}: {outcome.failures[-1].headline()}", file=stream)
        show(refresh=False)
        bar.update(1)

    show()
    try:
        if todo:
            backend.run(todo, started, finished)
    finally:
        bar.close()
    order = {s.run_dir: k for k, s in enumerate(specs)}
    outcome.summaries = dict(sorted(outcome.summaries.items(), key=lambda kv: order[kv[0]]))
    if outcome.failures:
        print(f"{desc}: {len(outcome.failures)} of {len(specs)} runs failed:", file=stream)
        for f in outcome.failures:
            print(f"- {f.label} ({f.run_dir}):\n    " + f.error.replace("\n", "\n    "), file=stream)
    return outcome
