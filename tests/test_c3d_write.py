"""C3D writing: what it cannot write is refused, what it writes reads back as given."""

from __future__ import annotations

import os
from pathlib import Path

import ezc3d
import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap import C3DError, Recording, read_c3d, write_c3d


def _rec(n: int = 10, k: int = 2, t0: float = 0.0, rate: float = 100.0, labels=None) -> Recording:
    pts = np.random.default_rng(n + k).normal(size=(n, k, 3))
    return Recording(t0 + np.arange(n) / rate, pts, labels, rate)


def test_missing_parent_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(C3DError, match="does not exist") as info:
        write_c3d(tmp_path / "nodir" / "o.c3d", _rec())
    assert info.value.argument == "path" and "nodir" in str(info.value)


def test_parent_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(C3DError, match="is not a directory"):
        write_c3d(tmp_path / "f" / "o.c3d", _rec())


def test_target_that_is_a_directory_is_refused(tmp_path: Path) -> None:
    (tmp_path / "d.c3d").mkdir()
    with pytest.raises(C3DError, match="is a directory"):
        write_c3d(tmp_path / "d.c3d", _rec())


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_directory_that_takes_no_files_is_refused() -> None:
    with pytest.raises(C3DError, match=r"cannot write /proc/o\.c3d"):
        write_c3d("/proc/o.c3d", _rec())


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_directory_is_refused(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(C3DError, match="cannot write"):
            write_c3d(ro / "o.c3d", _rec())
    finally:
        ro.chmod(0o700)


def test_path_is_used_as_given_and_nothing_is_left_beside_it(tmp_path: Path) -> None:
    write_c3d(tmp_path / "out", _rec())
    write_c3d(str(tmp_path / "out.data"), _rec())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "out.data"]
    assert read_c3d(tmp_path / "out").n_frames == 10


def test_more_than_65535_frames_and_a_late_first_frame_read_back(tmp_path: Path) -> None:
    r = _rec(n=70_000, k=1, t0=700.0)
    write_c3d(tmp_path / "long.c3d", r)
    back = read_c3d(tmp_path / "long.c3d")
    assert back.n_frames == 70_000
    np.testing.assert_allclose(back.times, r.times, rtol=0, atol=1e-9)
    np.testing.assert_allclose(back.points, r.points, rtol=1e-6, atol=1e-9)


def test_point_frames_alone_gives_a_count_beyond_65535(tmp_path: Path) -> None:
    r = _rec(n=66_000, k=1)
    write_c3d(tmp_path / "long.c3d", r)
    data = (tmp_path / "long.c3d").read_bytes()
    hidden = tmp_path / "no_trial.c3d"  # the TRIAL group renamed: only POINT:FRAMES (a float) is left
    hidden.write_bytes(data[:1024].replace(b"TRIAL", b"XRIAL") + data[1024:])
    back = read_c3d(hidden)
    assert back.n_frames == 66_000
    np.testing.assert_array_equal(back.points, read_c3d(tmp_path / "long.c3d").points)


def test_a_first_frame_beyond_the_header_word_reads_back(tmp_path: Path) -> None:
    r = _rec(n=5, t0=1000.0)  # frame 100001
    write_c3d(tmp_path / "late.c3d", r)
    np.testing.assert_allclose(read_c3d(tmp_path / "late.c3d").times, r.times, rtol=0, atol=1e-9)


def test_one_frame_recording_round_trips(tmp_path: Path) -> None:
    r = Recording([0.5], [[[0.1, 0.2, 0.3]]], ["only"], 2.0)
    write_c3d(tmp_path / "one.c3d", r)
    back = read_c3d(tmp_path / "one.c3d")
    assert back.n_frames == 1 and back.labels == ("only",) and back.times[0] == 0.5
    np.testing.assert_allclose(back.points, r.points, rtol=1e-7)


def test_many_and_long_labels_round_trip_and_ezc3d_reads_the_file(tmp_path: Path) -> None:
    labels = [f"a_long_marker_name_of_forty_characters{i:03d}" for i in range(300)]
    r = _rec(n=4, k=300, labels=labels)
    write_c3d(tmp_path / "many.c3d", r)
    assert read_c3d(tmp_path / "many.c3d").labels == tuple(labels)
    c = ezc3d.c3d(str(tmp_path / "many.c3d"))
    assert c["parameters"]["POINT"]["LABELS"]["value"] == labels[:255]  # LABELS2 holds the rest
    np.testing.assert_allclose(np.asarray(c["data"]["points"])[:3].transpose(2, 1, 0) * 1e-3, r.points, rtol=1e-6)


def test_ezc3d_reads_what_we_write(tmp_path: Path) -> None:
    r = _rec(n=50, k=4, t0=0.3)
    pts = r.points.copy()
    pts[10:20, 1] = np.nan
    r = Recording(r.times, pts, ["a", "b", "c", "d"], r.rate)
    write_c3d(tmp_path / "x.c3d", r)
    c = ezc3d.c3d(str(tmp_path / "x.c3d"))
    ref = np.asarray(c["data"]["points"])[:3].transpose(2, 1, 0) * 1e-3
    np.testing.assert_array_equal(np.isnan(ref), np.isnan(pts))
    np.testing.assert_allclose(ref, pts, rtol=1e-6, atol=1e-12)
    assert c["header"]["points"]["first_frame"] == 30 and c["parameters"]["POINT"]["RATE"]["value"][0] == 100.0


@pytest.mark.parametrize(
    ("labels", "why"),
    [(["é", "b"], "printable ASCII"), (["a" * 256, "b"], "255"), ([" a", "b"], "spaces"), (["a\x00", "b"], "ASCII")],
)
def test_labels_beyond_the_format_are_refused(tmp_path: Path, labels: list[str], why: str) -> None:
    with pytest.raises(InvalidArgumentError, match=why) as info:
        write_c3d(tmp_path / "x.c3d", _rec(labels=labels))
    assert info.value.argument == "recording"
    assert not (tmp_path / "x.c3d").exists()


def test_rates_and_coordinates_beyond_32_bit_floats_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InvalidArgumentError, match="rate"):
        write_c3d(tmp_path / "x.c3d", Recording([0.0, 1e-300], np.zeros((2, 1, 3)), rate=1e300))
    with pytest.raises(InvalidArgumentError, match="32-bit float range"):
        write_c3d(tmp_path / "x.c3d", Recording([0.0, 0.01], np.full((2, 1, 3), 1e36), rate=100.0))
    assert not any(tmp_path.iterdir())


def test_a_failed_write_keeps_the_previous_file(tmp_path: Path) -> None:
    target = tmp_path / "x.c3d"
    write_c3d(target, _rec())
    before = target.read_bytes()
    with pytest.raises(InvalidArgumentError):
        write_c3d(target, _rec(labels=["é", "b"]))
    assert target.read_bytes() == before
