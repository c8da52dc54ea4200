"""Videos of replays: the frame count and size asked for, MP4 where ffmpeg is installed and the
GIF fallback where it is not (forced here, so both paths run on a machine with ffmpeg), the robot
and the cloth really drawn, and bad arguments named."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot import Robot, wam_torso
from clothfold.sim import towel
from clothfold.viz import Replay, robot_primitives, video, write_video
from clothfold.viz.primitives import Primitive
from clothfold.viz.video import ffmpeg_available, frame_indices


@pytest.fixture(scope="module")
def scene() -> Replay:
    """A small towel falling past the WAM torso's arms at their neutral pose, over a table:
    0.25 s at 120 Hz."""
    cloth = towel(6, 4, width=0.5, height=0.3, plane="yz", origin=(0.3, 0.0, 1.1))
    times = np.arange(31) / 120.0
    positions = cloth.positions[None] + np.outer(-0.5 * 9.81 * times**2, [0.0, 0.0, 1.0])[:, None, :]
    with Robot(wam_torso()) as robot:
        poses = np.repeat(robot.link_poses(robot.neutral)[None], times.size, axis=0)
        names, prims = tuple(robot.link_names), tuple(robot_primitives(robot.model))
    table = Primitive("table", "", "box", (0.4, 0.6, 0.02), np.array([0.75, 0.0, 0.7, 0.0, 0.0, 0.0, 1.0]))
    markers = np.einsum("kj,tkjd->tkd", cloth.markers.weights, positions[:, cloth.triangles[cloth.markers.triangles]])
    return Replay(
        "falling towel",
        times,
        triangles=cloth.triangles,
        positions=positions,
        markers=markers,
        link_names=names,
        link_poses=poses,
        robot=prims,
        obstacles=(table,),
        series={"height_m": positions[:, :, 2].mean(axis=1)},
        values={"fold_quality": 0.0},
    )


def gif_frames(path) -> tuple[int, tuple[int, int], Image.Image]:
    im = Image.open(path)
    return im.n_frames, im.size, im.convert("RGB")


def test_gif_has_the_frames_and_size_asked(scene, tmp_path, monkeypatch):
    monkeypatch.setattr(video, "ffmpeg_available", lambda: False)  # the clean machine without ffmpeg
    result = write_video(scene, tmp_path / "towel.mp4", fps=12)
    assert result.format == "gif" and result.path == tmp_path / "towel.gif"
    n = int(np.floor(scene.duration * 12 + 1e-9)) + 1
    assert result.frames == n == 4
    frames, size, first = gif_frames(result.path)
    assert (frames, size) == (n, (1280, 720))
    # The cloth (its warm base colour, shaded) and the robot's red right arm are in the picture.
    rgb = np.asarray(first, dtype=float)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    warm = (r - b > 50) & (g - b > 40) & (r < 1.5 * g)
    red = (r > 120) & (g < 0.6 * r) & (b < 0.6 * r)
    assert warm.sum() > 1000 and red.sum() > 5000


def test_small_gif_size(scene, tmp_path):
    result = write_video(scene, tmp_path / "small.gif", size=(320, 180), fps=8, format="gif")
    assert gif_frames(result.path)[:2] == (3, (320, 180)) == (result.frames, result.size)


@pytest.mark.skipif(not ffmpeg_available(), reason="ffmpeg is not installed: the GIF fallback is tested instead")
def test_mp4_has_the_frames_and_size_asked(scene, tmp_path):
    result = write_video(scene, tmp_path / "towel.mp4", fps=12)
    assert result.format == "mp4" and result.path.suffix == ".mp4"
    assert shutil.which("ffprobe"), "ffmpeg comes with ffprobe"
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=nb_read_frames,width,height", "-of", "csv=p=0", str(result.path)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    width, height, frames = (int(v) for v in probe.stdout.strip().split(","))
    assert (width, height) == (1280, 720)
    assert frames == result.frames == int(np.floor(scene.duration * 12 + 1e-9)) + 1


def test_auto_picks_what_is_installed(scene, tmp_path):
    result = write_video(scene, tmp_path / "auto.gif", size=(160, 90), fps=4)
    assert result.format == ("mp4" if ffmpeg_available() else "gif") == result.path.suffix[1:]


def test_bad_arguments_are_named(scene, tmp_path, monkeypatch):
    for kwargs, name in (
        ({"size": (1281, 720)}, "size"),
        ({"size": (8, 8)}, "size"),
        ({"fps": 0}, "fps"),
        ({"format": "avi"}, "format"),
    ):
        with pytest.raises(InvalidArgumentError, match=name):
            write_video(scene, tmp_path / "x.gif", **kwargs)
    with pytest.raises(InvalidArgumentError, match="replay"):
        write_video("not a replay", tmp_path / "x.gif")  # type: ignore[arg-type]
    monkeypatch.setattr(video, "ffmpeg_available", lambda: False)
    with pytest.raises(InvalidArgumentError, match="ffmpeg"):
        write_video(scene, tmp_path / "x.mp4", format="mp4")


@settings(max_examples=50, deadline=None)
@given(
    dt=st.floats(1e-3, 0.1),
    n=st.integers(1, 300),
    fps=st.floats(1.0, 120.0),
    start=st.floats(-5.0, 5.0),
)
def test_frame_indices_sample_the_latest_frame(dt, n, fps, start):
    times = start + dt * np.arange(n)
    k = frame_indices(times, fps)
    assert len(k) == int(np.floor((times[-1] - times[0]) * fps + 1e-9)) + 1
    assert k[0] == 0 and np.all(np.diff(k) >= 0) and k.max() < n
    at = times[0] + np.arange(len(k)) / fps
    assert np.all(times[k] <= at + 1e-9)
    nxt = np.minimum(k + 1, n - 1)
    assert np.all((nxt == k) | (times[nxt] > at - 1e-9))
