"""``clothfold view RUN_OR_FILE``: a rerun recording of a towel run, a shirt run, a directory of
demonstrations, one demonstration or a bare C3D capture, written beside it (or to ``--out``) and
opened in the rerun viewer with ``--spawn``; ``--video`` also writes the 1280 × 720 video.

What a path is, is read from what it holds: a ``.c3d`` file (a capture; with its ``.npz`` beside
it, a demonstration), a ``demo_NNN.npz``, a directory with ``rollout_000.npz`` (a towel run),
with ``summary.json`` holding ``final_controls`` (a shirt run) or with ``demo_*.npz`` (recorded
demonstrations).

:func:`add_view_command` adds the subcommand to the ``clothfold`` parser and
:func:`add_rerun_argument` the ``--rerun FILE.rrd`` option to a subcommand that records as it
runs, through :class:`clothfold.viz.rerun_log.RunRecorder`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any, Literal

from clothfold.exceptions import InvalidArgumentError
from clothfold.viz.replay import Replay
from clothfold.viz.rerun_log import RunRecorder, import_rerun, log_replay

__all__ = ["add_rerun_argument", "add_view_command", "kind_of", "replays_of", "view"]

Kind = Literal["towel_run", "shirt_run", "demonstrations", "demonstration", "capture"]


def kind_of(path: str | Path) -> Kind:
    """What ``path`` holds (module docs); :class:`InvalidArgumentError` if nothing viewable."""
    p = Path(path)
    if p.is_file() and p.suffix == ".c3d":
        return "demonstration" if p.with_suffix(".npz").exists() else "capture"
    if p.is_file() and p.suffix == ".npz" and p.with_suffix(".c3d").exists():
        return "demonstration"
    if p.is_dir():
        if (p / "rollout_000.npz").exists() and (p / "summary.json").exists():
            return "towel_run"
        if (p / "summary.json").exists() and "final_controls" in json.loads((p / "summary.json").read_text()):
            return "shirt_run"
        if any(p.glob("demo_*.npz")):
            return "demonstrations"
    raise InvalidArgumentError(
        f"path: {p} is not a run directory, a demonstrations directory, a demonstration or a .c3d file", "path"
    )


Episodes = list[int] | Literal["all"] | None


def _chosen(episodes: Episodes, n: int, default: int, what: str) -> list[int]:
    """The episode indices asked for, checked against ``n`` available."""
    chosen = list(range(n)) if episodes == "all" else [default] if episodes is None else list(episodes)
    bad = [k for k in chosen if not (isinstance(k, int) and 0 <= k < n)]
    if bad or not chosen:
        raise InvalidArgumentError(f"episodes: the {what} has 0..{n - 1}, got {episodes!r}", "episodes")
    return chosen


def replays_of(path: str | Path, episodes: Episodes = None, *, task: Any = None) -> list[tuple[int, Replay]]:
    """The replays :func:`view` records from ``path``, each with its index: for a towel run its
    rollouts ``episodes`` (default the best-rewarded; ``"all"``), for demonstrations the
    demonstrations ``episodes`` in name order (default the first; ``"all"``), else the one
    episode ``path`` holds (index 0)."""
    from clothfold.tasks.shirt.viz_replay import load_shirt_run
    from clothfold.tasks.towel.viz_replay import load_c3d, load_demonstration, load_rollout

    p = Path(path)
    kind = kind_of(p)
    if kind == "towel_run":
        records = json.loads((p / "summary.json").read_text())["rollouts"]
        best = max(range(len(records)), key=lambda i: records[i]["reward"])
        return [(k, load_rollout(p, k, task=task)) for k in _chosen(episodes, len(records), best, "run")]
    if kind == "demonstrations":
        files = sorted(p.glob("demo_*.npz"))
        chosen = _chosen(episodes, len(files), 0, "directory")
        return [(k, load_demonstration(files[k], task=task)) for k in chosen]
    if kind == "shirt_run":
        return [(0, load_shirt_run(p))]
    if kind == "demonstration":
        return [(0, load_demonstration(p, task=task))]
    return [(0, load_c3d(p))]


def _run_series(recorder: RunRecorder, path: Path, kind: Kind) -> None:
    """A run's per-episode results on the ``episode`` timeline (reward, fold quality, E_m)."""
    summary = json.loads((path / "summary.json").read_text())
    if kind == "towel_run":
        for k, r in enumerate(summary["rollouts"]):
            recorder.result(index=k, reward=r["reward"], fold_quality=r["fold_quality"], reachable=r["reachable"])
    elif kind == "shirt_run":
        for k, e in enumerate(summary.get("E_m", [])):
            recorder.result(index=k, E_m=e)


def view(
    path: str | Path,
    out: str | Path | None = None,
    spawn: bool = False,
    *,
    episodes: Episodes = None,
    video: bool = False,
    task: Any = None,
) -> Path:
    """Writes a rerun recording of ``path`` (module docs) to ``out`` (default: beside it,
    ``view.rrd`` in a directory or ``<name>.rrd`` beside a file) and returns its path. A single
    episode goes under ``world``; several (``episodes``) under ``episodes/NNN``, one after another
    on ``run_time``; a run's per-episode results go on the ``episode`` timeline. ``spawn``
    opens it in the rerun viewer; ``video`` also writes ``<out>.mp4`` (or ``.gif``)."""
    p = Path(path)
    kind = kind_of(p)
    target = Path(out) if out is not None else (p / "view.rrd" if p.is_dir() else p.with_suffix(".rrd"))
    replays = replays_of(p, episodes, task=task)
    run = kind in ("towel_run", "shirt_run")
    with RunRecorder(target) as recorder:
        if run:
            _run_series(recorder, p, kind)
        if len(replays) == 1:
            log_replay(recorder.stream, replays[0][1], "world")
        else:
            for k, replay in replays:  # a run's results are logged above, a demonstration's here
                recorder.episode(replay, index=k, **({} if run else replay.values))
    if video:
        from clothfold.viz.video import write_video

        for k, replay in replays:
            write_video(replay, target.with_name(target.stem + (f"_{k:03d}" if len(replays) > 1 else "") + ".mp4"))
    if spawn:
        import_rerun()
        subprocess.Popen([sys.executable, "-m", "rerun", str(target)])  # the viewer outlives this command
    return target


def _view_command(args: argparse.Namespace) -> int:
    episodes: Episodes = None
    if args.episodes == "all":
        episodes = "all"
    elif args.episodes:
        try:
            episodes = [int(k) for k in args.episodes.split(",")]
        except ValueError as exc:
            raise InvalidArgumentError(
                f"episodes: expected 'all' or numbers like 0,3, got {args.episodes!r}", "episodes"
            ) from exc
    out = view(args.path, args.out, args.spawn, episodes=episodes, video=args.video)
    print(f"wrote {out}")
    return 0


def add_view_command(subparsers: Any) -> argparse.ArgumentParser:
    """Adds ``view`` to the ``clothfold`` command's subparsers (``func`` is set, as for the
    other subcommands) and returns its parser."""
    p = subparsers.add_parser("view", help="a rerun recording (.rrd) of a run, demonstrations or a C3D file")
    p.add_argument("path", type=Path, help="run directory, demonstrations directory, demo_NNN.npz or .c3d")
    p.add_argument("-o", "--out", type=Path, help="the .rrd to write (default: beside PATH)")
    p.add_argument("--spawn", action="store_true", help="open it in the rerun viewer")
    p.add_argument("--episodes", help="rollouts or demonstrations: 0,3 or all (default: the best / the first)")
    p.add_argument("--video", action="store_true", help="also write a 1280x720 video (MP4, or GIF without ffmpeg)")
    p.set_defaults(func=_view_command)
    return p


def add_rerun_argument(parser: argparse.ArgumentParser) -> None:
    """Adds ``--rerun FILE.rrd``: the finished run recorded for the rerun viewer (every episode
    it left on disk), as :func:`record_if_asked` writes it."""
    parser.add_argument(
        "--rerun", type=Path, metavar="FILE.rrd", help="record every episode of the finished run into a rerun recording"
    )


def record_if_asked(args: argparse.Namespace, path: Path) -> None:
    """Writes the ``--rerun`` recording of the run or demonstrations at ``path`` (every episode),
    when the command was given ``--rerun``."""
    if getattr(args, "rerun", None) is not None:
        print(f"rerun recording -> {view(path, args.rerun, episodes='all')}")
