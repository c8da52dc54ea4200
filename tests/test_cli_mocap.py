"""``clothfold clean`` on C3D files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from clothfold.cli import main
from clothfold.mocap import clean, read_c3d, write_c3d
from clothfold.mocap.capture import capture
from clothfold.mocap.towel import TowelMotionConfig, towel_motion


def test_clean_command_writes_c3d_and_report(tmp_path: Path, capsys) -> None:
    m = towel_motion(TowelMotionConfig(duration=1.5, max_curvature=5.0), seed=3)
    cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=13)
    write_c3d(tmp_path / "raw.c3d", cap.recording)
    rc = main(
        ["clean", str(tmp_path / "raw.c3d"), "-o", str(tmp_path / "out.c3d"), "--report", str(tmp_path / "r.json")]
    )
    assert rc == 0
    out = read_c3d(tmp_path / "out.c3d")
    expected = clean(read_c3d(tmp_path / "raw.c3d"))
    np.testing.assert_allclose(out.points, expected.recording.points, atol=1e-6)
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["ghosts_removed"] == cap.n_ghosts
    assert "ghosts removed" in capsys.readouterr().out


def test_clean_command_reports_bad_files(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.c3d"
    bad.write_text("nope")
    assert main(["clean", str(bad), "-o", str(tmp_path / "o.c3d")]) == 1
    assert "not a C3D file" in capsys.readouterr().err
