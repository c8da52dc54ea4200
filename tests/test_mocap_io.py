"""Recording, C3D and npz input/output."""

from __future__ import annotations

from pathlib import Path

import ezc3d
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.mocap import C3DError, C3DWarning, Recording, from_npz, read_c3d, to_npz, write_c3d
from clothfold.mocap.c3d_format import Layout, parse
from clothfold.trajectory import Dataset

# The real captures travel with the repository (data/README.md gives their sources).
DATA = Path(__file__).resolve().parents[1] / "data" / "captures"
REAL = sorted(DATA.glob("*.c3d")) if DATA.is_dir() else []


def read_c3d_layout(path: Path) -> Layout:
    return parse(path, path.read_bytes())


def test_the_real_captures_are_there() -> None:
    assert len(REAL) >= 2, f"expected the real C3D captures in {DATA}"


def _recording(rng: np.random.Generator, t: int = 30, p: int = 5) -> Recording:
    pts = rng.uniform(-2.0, 2.0, (t, p, 3))
    pts[rng.random((t, p)) < 0.1] = np.nan
    return Recording(np.arange(t) / 120.0, pts, [f"L{i}" for i in range(p)], 120.0)


def test_recording_defaults_and_absent_samples() -> None:
    pts = np.zeros((4, 2, 3))
    pts[1, 0, 2] = np.nan
    r = Recording(np.arange(4) / 100.0, pts)
    assert r.labels == ("M00", "M01")
    assert r.rate == pytest.approx(100.0)
    assert np.isnan(r.points[1, 0]).all()
    assert r.present.sum() == 7
    with pytest.raises(ValueError):
        r.points[0, 0, 0] = 1.0


@pytest.mark.parametrize(
    ("times", "points", "kwargs", "error", "argument"),
    [
        ([], np.zeros((0, 1, 3)), {}, InvalidArgumentError, "times"),
        ([0.0, 0.0], np.zeros((2, 1, 3)), {}, InvalidArgumentError, "times"),
        ([0.0, 2.0, 1.0], np.zeros((3, 1, 3)), {}, InvalidArgumentError, "times"),
        ([0.0, np.nan], np.zeros((2, 1, 3)), {}, NonFiniteError, "times"),
        ([[0.0, 1.0]], np.zeros((2, 1, 3)), {}, ShapeError, "times"),
        ([0.0, 1.0], np.zeros((2, 1, 2)), {}, ShapeError, "points"),
        ([0.0, 1.0], np.zeros((3, 1, 3)), {}, ShapeError, "points"),
        ([0.0, 1.0], np.full((2, 1, 3), np.inf), {}, NonFiniteError, "points"),
        ([0.0, 1.0], np.zeros((2, 1, 3)), {"rate": 0.0}, InvalidArgumentError, "rate"),
        ([0.0, 1.0], np.zeros((2, 1, 3)), {"rate": -120.0}, InvalidArgumentError, "rate"),
        ([0.0, 1.0], np.zeros((2, 1, 3)), {"labels": ["a", "b"]}, ShapeError, "labels"),
    ],
)
def test_recording_bad_input(times, points, kwargs, error, argument) -> None:
    with pytest.raises(error) as info:
        Recording(times, points, **kwargs)
    assert info.value.argument == argument


@pytest.mark.parametrize("path", REAL, ids=[p.name for p in REAL])
def test_reads_real_captures_as_the_reference_library_does(path: Path) -> None:
    r = read_c3d(path)
    c = ezc3d.c3d(str(path))
    raw = np.asarray(c["data"]["points"])[:3].transpose(2, 1, 0)
    assert r.rate == pytest.approx(float(c["parameters"]["POINT"]["RATE"]["value"][0]))
    assert r.labels[0] == c["parameters"]["POINT"]["LABELS"]["value"][0].strip()
    np.testing.assert_array_equal(r.points, raw * 1e-3)
    assert r.n_frames == raw.shape[0] and np.all(np.diff(r.times) == pytest.approx(1 / r.rate))


@pytest.mark.parametrize("path", REAL[:1], ids=[p.name for p in REAL[:1]])
def test_real_capture_round_trip_is_exact(path: Path, tmp_path: Path) -> None:
    r = read_c3d(path)
    write_c3d(tmp_path / "a.c3d", r)
    back = read_c3d(tmp_path / "a.c3d")
    np.testing.assert_array_equal(back.points, r.points)
    assert back.labels == r.labels and back.rate == r.rate


def test_round_trip_keeps_gaps_and_file_precision(tmp_path: Path, rng: np.random.Generator) -> None:
    r = _recording(rng)
    write_c3d(tmp_path / "a.c3d", r)
    once = read_c3d(tmp_path / "a.c3d")
    assert np.array_equal(np.isnan(once.points), np.isnan(r.points))
    # The file stores float32 millimetres: the first trip rounds to that, the second is exact.
    ok = ~np.isnan(r.points)
    expected = (r.points[ok] * 1000).astype(np.float32).astype(np.float64) * 1e-3
    np.testing.assert_array_equal(once.points[ok], expected)
    write_c3d(tmp_path / "b.c3d", once)
    twice = read_c3d(tmp_path / "b.c3d")
    np.testing.assert_array_equal(twice.points, once.points)
    c = ezc3d.c3d(str(tmp_path / "a.c3d"))
    res = np.asarray(c["data"]["meta_points"]["residuals"])[0].T
    assert np.all(res[~ok[..., 0]] == -1) and np.all(res[ok[..., 0]] >= 0)
    assert c["parameters"]["POINT"]["UNITS"]["value"][0] == "mm"
    scale = float(c["parameters"]["POINT"]["SCALE"]["value"][0])
    assert scale == pytest.approx(-np.nanmax(np.abs(r.points * 1000)) / 32000.0, rel=1e-5)


@settings(max_examples=15, deadline=None)
@given(st.integers(1, 40), st.integers(1, 6), st.integers(0, 2**31))
def test_round_trip_property(t: int, p: int, seed: int) -> None:
    import tempfile

    r = _recording(np.random.default_rng(seed), t, p)
    with tempfile.TemporaryDirectory() as d:
        write_c3d(Path(d) / "x.c3d", r)
        back = read_c3d(Path(d) / "x.c3d")
    np.testing.assert_allclose(back.points, r.points, atol=1e-6, rtol=1e-6)
    assert np.array_equal(np.isnan(back.points), np.isnan(r.points))


def test_bad_files_give_c3d_errors(tmp_path: Path) -> None:
    empty = tmp_path / "empty.c3d"
    empty.write_bytes(b"")
    text = tmp_path / "text.c3d"
    text.write_text("not a c3d file\n" * 100)
    for path in (empty, text, tmp_path / "missing.c3d"):
        with pytest.raises(C3DError) as info:
            read_c3d(path)
        assert info.value.argument == "path"
    good = tmp_path / "good.c3d"
    write_c3d(good, _recording(np.random.default_rng(0), t=200, p=8))
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2 + 3])  # inside a frame
    with pytest.raises(C3DError, match="truncated"):
        read_c3d(cut)


def test_a_file_ending_on_a_frame_is_read_up_to_there_with_a_warning(tmp_path: Path) -> None:
    full = _recording(np.random.default_rng(1), t=200, p=8)
    good = tmp_path / "good.c3d"
    write_c3d(good, full)
    data_start = read_c3d_layout(good).data_offset
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(good.read_bytes()[: data_start + 96 * 8 * 16])  # 96 whole frames of 8 float points
    with pytest.warns(C3DWarning, match="announces 200 frames but holds 96"):
        r = read_c3d(cut)
    assert r.n_frames == 96
    np.testing.assert_array_equal(r.points, read_c3d(good).points[:96])


def test_write_needs_a_constant_rate(tmp_path: Path) -> None:
    r = Recording([0.0, 0.01, 0.03], np.zeros((3, 1, 3)), rate=100.0)
    with pytest.raises(InvalidArgumentError, match="evenly spaced"):
        write_c3d(tmp_path / "x.c3d", r)


def test_npz_round_trips(tmp_path: Path, rng: np.random.Generator) -> None:
    r = _recording(rng)
    to_npz(tmp_path / "r.npz", r)
    back = from_npz(tmp_path / "r.npz")
    assert isinstance(back, Recording)
    np.testing.assert_array_equal(back.points, r.points)
    assert back.labels == r.labels
    d = Dataset(rng.normal(size=(3, 150 * 85)), rng.normal(size=(3, 150 * 7)))
    to_npz(tmp_path / "d.npz", d)
    dd = from_npz(tmp_path / "d.npz")
    assert isinstance(dd, Dataset)
    np.testing.assert_array_equal(dd.observations, d.observations)
    with pytest.raises(InvalidArgumentError):
        to_npz(tmp_path / "x.npz", "nope")  # type: ignore[arg-type]


def test_round_trip_keeps_a_time_offset_and_all_absent_markers(tmp_path: Path) -> None:
    pts = np.random.default_rng(3).normal(size=(5, 3, 3))
    pts[:, 1] = np.nan
    r = Recording((10 + np.arange(5)) / 100, pts, rate=100)
    write_c3d(tmp_path / "o.c3d", r)
    back = read_c3d(tmp_path / "o.c3d")
    np.testing.assert_allclose(back.times, r.times)
    assert np.isnan(back.points[:, 1]).all() and not np.isnan(back.points[:, [0, 2]]).any()
