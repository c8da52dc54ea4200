"""The motion-capture figures draw what they claim."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap import clean, track_markers
from clothfold.mocap.capture import capture
from clothfold.mocap.towel import TowelMotionConfig, towel_motion
from clothfold.viz import edge_reconstruction_figure, gap_timeline_figure, ghosts_figure


@pytest.fixture(scope="module")
def cleaned():
    m = towel_motion(TowelMotionConfig(duration=1.5, max_curvature=5.0), seed=3)
    cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=13)
    return cap, clean(cap.recording)


def test_ghosts_figure_marks_the_false_positives(cleaned, tmp_path: Path) -> None:
    cap, c = cleaned
    frame = int(np.flatnonzero(c.report.ghosts_per_frame)[0])
    fig = ghosts_figure(cap.recording, c, frame)
    assert f"{c.report.ghosts_per_frame[frame]} removed" in fig._suptitle.get_text()
    fig.savefig(tmp_path / "fig2.png")
    assert (tmp_path / "fig2.png").stat().st_size > 10_000
    with pytest.raises(InvalidArgumentError):
        ghosts_figure(cap.recording, c, 0)


def test_edge_figure_rebuilds_on_the_curve(cleaned, tmp_path: Path) -> None:
    cap, c = cleaned
    labelled, _, _ = track_markers(cap.recording)
    ring = labelled.points[:, list(c.order)]
    # A frame whose missing markers are not corners (a corner gets the mean of its two edges).
    gaps = np.isnan(ring[..., 0])
    interior = gaps.any(1) & ~gaps[:, [0, 9, 14, 23]].any(1)
    frame = int(np.flatnonzero(interior)[0])
    fig = edge_reconstruction_figure(ring, frame)
    panel_c = fig.axes[2]
    curve = panel_c.lines[0].get_xydata()
    rebuilt = panel_c.collections[1].get_offsets()
    # The rebuilt markers lie on the drawn cubic.
    assert np.all(np.abs(np.interp(rebuilt[:, 0], curve[:, 0], curve[:, 1]) - rebuilt[:, 1]) < 1e-4)
    fig.savefig(tmp_path / "fig3.png")
    complete = np.nan_to_num(ring[:1])
    with pytest.raises(InvalidArgumentError, match="no missing"):
        edge_reconstruction_figure(complete, 0)


def test_gap_timeline_counts_every_sample(cleaned) -> None:
    _, c = cleaned
    fig = gap_timeline_figure(c)
    total = sum(len(col.get_offsets()) for col in fig.axes[0].collections)
    assert total == c.methods.size
