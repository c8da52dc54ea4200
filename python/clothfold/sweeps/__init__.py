"""One runner for every study: each run a task on a local process pool or on Ray, resumable.

A study is a list of :class:`RunSpec` (a function, its keyword arguments, a run directory, the
cores it uses); :func:`run_sweep` runs the ones not yet complete on a backend
(:class:`PoolBackend` by default, :class:`~clothfold.sweeps.ray_backend.RayBackend` with Ray
installed), shows one progress bar, and returns the summaries and the failures. Summaries are
written atomically, so a sweep stopped anywhere (a worker, a node or the driver dying) continues
with ``resume=True`` and loses nothing but the runs that were under way. See ``docs/sweeps.md``.
"""

from clothfold.sweeps.arguments import add_sweep_arguments, backend_from_args
from clothfold.sweeps.pool import Outcome, PoolBackend
from clothfold.sweeps.runner import Backend, Failure, SweepOutcome, complete_summaries, run_sweep
from clothfold.sweeps.spec import RunSpec, SweepRunError, execute, thread_env
from clothfold.sweeps.summary import SUMMARY, is_complete, read_summary, write_json

__all__ = [
    "SUMMARY",
    "Backend",
    "Failure",
    "Outcome",
    "PoolBackend",
    "RunSpec",
    "SweepOutcome",
    "SweepRunError",
    "add_sweep_arguments",
    "backend_from_args",
    "complete_summaries",
    "execute",
    "is_complete",
    "read_summary",
    "run_sweep",
    "thread_env",
    "write_json",
]
