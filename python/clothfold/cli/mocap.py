"""``clothfold clean``: clean a raw C3D capture (labels, ghosts, gaps)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from clothfold.cli._args import count, input_path, out_file, real

__all__ = ["add_parser"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds ``clean`` to the ``clothfold`` command."""
    cl = sub.add_parser("clean", help="clean a raw C3D capture: labels, ghosts, gaps")
    cl.add_argument("input", type=input_path, help="raw capture (.c3d)")
    cl.add_argument("-o", "--output", type=out_file, required=True, help="cleaned capture (.c3d)")
    cl.add_argument("--report", type=out_file, help="write the cleaning report as JSON here")
    cl.add_argument("--n-markers", type=count(1), default=28, help="true markers K (default 28)")
    cl.add_argument("--max-jump", type=real(0.0, strict=True), default=0.01, help="ε in metres (default 0.01)")
    cl.add_argument(
        "--layout",
        choices=("towel", "free", "labelled"),
        default="towel",
        help="towel: 28 edge markers tracked and rebuilt along the edges; free: n_markers markers tracked from "
        "frame 0; labelled: a file whose markers its system already labelled (another lab's): gaps filled only",
    )
    cl.add_argument("--methods", help="fill methods in order, e.g. spline,pca,edge")
    cl.add_argument("--max-gap", type=count(0), default=120, help="longest gap (frames) PCA fills")
    cl.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    cl.set_defaults(func=_clean)


def _clean(args: argparse.Namespace) -> int:
    import json

    from tqdm import tqdm

    from clothfold.exceptions import ClothfoldError
    from clothfold.mocap import read_c3d, write_c3d
    from clothfold.mocap.clean import clean_steps

    try:
        raw = read_c3d(args.input)
        if args.layout == "labelled":
            return _fill_labelled(args, raw)
        methods = tuple(args.methods.split(",")) if args.methods else None
        steps = clean_steps(
            raw,
            n_markers=args.n_markers,
            max_jump=args.max_jump,
            layout=args.layout,
            methods=methods,
            max_gap=args.max_gap,
        )
        # A bar over the pipeline's steps; each step runs in the core over the whole file.
        show = not args.quiet and raw.n_frames * raw.n_points > 200_000
        with tqdm(total=steps.total, desc="clean", unit="step", disable=not show) as bar:
            for name in steps:
                bar.set_postfix_str(name)
                bar.update(1)
        cleaned = steps.result()
        write_c3d(args.output, cleaned.recording)
        if args.report:
            Path(args.report).write_text(json.dumps(cleaned.report.to_dict(), indent=1))
    except ClothfoldError as exc:
        print(f"clothfold clean: {exc}", file=sys.stderr)
        return 1
    r = cleaned.report
    filled = sum(v for k, v in r.samples_by_method.items() if k not in ("observed", "missing"))
    print(
        f"{args.input}: {r.n_frames} frames, {r.n_markers} markers, {r.ghosts_removed} ghosts removed, "
        f"{len(r.gaps)} gaps, filled {filled} samples, {r.unfilled_samples} left missing -> {args.output}"
    )
    return 0


def _fill_labelled(args: argparse.Namespace, raw: Any) -> int:
    """``--layout labelled``: the gaps of an already labelled capture filled (spline, then PCA),
    what stayed absent counted by reason, nothing invented."""
    import json

    from clothfold.mocap import write_c3d
    from clothfold.mocap.labelled import fill_labelled

    filled = fill_labelled(raw, max_gap=args.max_gap)
    write_c3d(args.output, filled.recording)
    if args.report:
        report = {**filled.report.to_dict(), "unfilled_by_reason": filled.unfilled}
        Path(args.report).write_text(json.dumps(report, indent=1))
    print(f"{args.input}: {filled.summary()} -> {args.output}")
    return 0
