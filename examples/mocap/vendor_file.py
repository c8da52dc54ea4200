"""A C3D file from another lab's system: read it, fill its gaps, write it back.

    python examples/mocap/vendor_file.py [PATH] [-o OUT.c3d]

PATH defaults to the Vicon Nexus file in data/c3d/ezc3d (any processor type and point format
reads: Intel, DEC or SGI/MIPS, integer or float). The markers are already labelled, so only the
gaps are filled (fill_labelled); what cannot be filled with support stays absent and the
summary line says how many samples and why.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from clothfold.mocap import fill_labelled, read_c3d, write_c3d

DEFAULT = Path(__file__).resolve().parents[2] / "data" / "c3d" / "ezc3d" / "Vicon.c3d"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("path", type=Path, nargs="?", default=DEFAULT)
    parser.add_argument("-o", "--output", type=Path, help="where to write the filled capture")
    args = parser.parse_args()
    raw = read_c3d(args.path)
    absent = int(np.isnan(raw.points[..., 0]).sum())
    print(
        f"{args.path.name}: {raw.n_points} markers, {raw.n_frames} frames at {raw.rate:g} Hz, {absent} absent samples"
    )
    filled = fill_labelled(raw)
    with tempfile.TemporaryDirectory() as d:
        out = args.output or Path(d) / "filled.c3d"
        write_c3d(out, filled.recording)
        back = read_c3d(out)
    same = np.array_equal(np.isnan(back.points), np.isnan(filled.recording.points))
    print(f"{args.path.name}: {filled.summary()}; written and read back with the same gaps: {same}")


if __name__ == "__main__":
    main()
