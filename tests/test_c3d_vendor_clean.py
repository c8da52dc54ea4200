"""Gap filling of the vendor files (data/c3d): it runs on each file with markers, reports
its gaps and fills, and leaves absent, with a reason, what it cannot fill with support."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap import C3DWarning, Recording, read_c3d
from clothfold.mocap.labelled import UNFILLED_REASONS, fill_labelled

DATA = Path(__file__).resolve().parents[1] / "data" / "c3d"
WITH_MARKERS = sorted(p for p in DATA.rglob("*.c3d") if p.name != "Kistler.c3d")


def _read(path: Path) -> Recording:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C3DWarning)
        return read_c3d(path)


@pytest.mark.parametrize("path", WITH_MARKERS, ids=[p.name for p in WITH_MARKERS])
def test_fills_each_vendor_file_and_accounts_for_every_sample(path: Path) -> None:
    raw = _read(path)
    out = fill_labelled(raw)
    r, pts = out.report, out.recording.points
    by = r.samples_by_method
    assert by["observed"] + by["spline"] + by["pca"] + by["missing"] == raw.n_frames * raw.n_points
    assert by["observed"] == int((~np.isnan(raw.points[..., 0])).sum())
    seen = ~np.isnan(raw.points)
    np.testing.assert_array_equal(pts[seen], raw.points[seen])  # observed samples untouched
    assert int(np.isnan(pts[..., 0]).sum()) == r.unfilled_samples == sum(out.unfilled.values())
    assert set(out.unfilled) == set(UNFILLED_REASONS)
    assert out.recording.labels == raw.labels and str(r.unfilled_samples) in out.summary()


def test_what_is_left_absent_says_why() -> None:
    bts = fill_labelled(_read(DATA / "ezc3d/BTS.c3d"))
    assert bts.unfilled["gap longer than max_gap"] == bts.report.unfilled_samples > 0
    opto = fill_labelled(_read(DATA / "ezc3d/Optotrak.c3d"))
    assert opto.unfilled["marker never observed"] == 58 == opto.report.unfilled_samples
    assert "58 marker never observed" in opto.summary()


def test_a_gap_at_an_end_is_not_extrapolated_when_no_model_supports_it() -> None:
    r = _read(DATA / "ezc3d/Qualisys.c3d")
    pts = r.points.copy()
    pts[:15, 3] = np.nan
    out = fill_labelled(Recording(r.times, pts, r.labels, r.rate), pca_min_complete=r.n_frames + 1)
    assert out.unfilled["gap at the start or end of the recording"] == 15
    assert np.isnan(out.recording.points[:15, 3]).all()


def test_fills_of_gaps_cut_into_a_complete_vendor_capture_are_close_to_the_truth() -> None:
    r = _read(DATA / "ezc3d/Qualisys.c3d")
    rng = np.random.default_rng(0)
    cut = np.zeros((r.n_frames, r.n_points), dtype=bool)
    for n in (5, 10, 30, 60):
        for _ in range(5):
            s = int(rng.integers(20, r.n_frames - n - 20))
            cut[s : s + n, int(rng.integers(r.n_points))] = True
    pts = r.points.copy()
    pts[cut] = np.nan
    out = fill_labelled(Recording(r.times, pts, r.labels, r.rate))
    err = np.linalg.norm(out.recording.points[cut] - r.points[cut], axis=1)
    assert out.report.unfilled_samples == 0
    # gaps of up to 0.3 s at 200 Hz: filled to a few centimetres, never off by a hand's width
    # (linear interpolation does better here in the median, 1-2 cm over seeds 0-3 against the
    # fills' 2-4 cm, and worse at the worst sample, 7-28 cm against 7-9 cm)
    assert np.median(err) < 0.05 and err.max() < 0.1


def test_bad_input() -> None:
    with pytest.raises(InvalidArgumentError) as info:
        fill_labelled("nope")  # type: ignore[arg-type]
    assert info.value.argument == "recording"
    with pytest.raises(InvalidArgumentError) as info:
        fill_labelled(Recording([0.0], np.zeros((1, 1, 3))))
    assert info.value.argument == "times"


@pytest.mark.parametrize("name", ["Vicon.c3d", "BTS.c3d", "Optotrak.c3d", "sgi_int.c3d"])
def test_clean_command_fills_a_vendor_file_and_reports_what_stayed_absent(name: str, tmp_path: Path) -> None:
    import json

    from clothfold.cli import main

    path = next(p for p in WITH_MARKERS if p.name == name)
    out, report = tmp_path / "out.c3d", tmp_path / "report.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C3DWarning)
        assert main(["clean", str(path), "-o", str(out), "--layout", "labelled", "--report", str(report)]) == 0
        cleaned = read_c3d(out)
    expected = fill_labelled(_read(path))
    np.testing.assert_allclose(cleaned.points, expected.recording.points, atol=1e-6, equal_nan=True)
    r = json.loads(report.read_text())
    assert r["unfilled_by_reason"] == expected.unfilled
    assert int(np.isnan(cleaned.points[..., 0]).sum()) == sum(expected.unfilled.values())


def test_clean_command_refuses_a_file_without_markers_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    from clothfold.cli import main

    kistler = DATA / "ezc3d" / "Kistler.c3d"
    assert main(["clean", str(kistler), "-o", "/tmp/never.c3d", "--layout", "labelled"]) == 1
    err = capsys.readouterr().err.strip()
    assert "Kistler.c3d" in err and "no marker data" in err and "\n" not in err
