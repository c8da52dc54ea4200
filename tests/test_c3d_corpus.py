"""C3D files from other systems (data/c3d, data/captures) read by clothfold and by ezc3d.

Every file ezc3d reads must come out the same: markers, labels, rate, first frame, points to
1e-6 m and absent samples where ezc3d reports them invalid. ezc3d does not read SGI/MIPS
files: those are compared with their Intel and DEC twins, which hold the same capture.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import ezc3d
import numpy as np
import pytest

from clothfold.mocap import C3DError, C3DWarning, read_c3d
from clothfold.mocap.c3d_format import PROCESSORS, parse

DATA = Path(__file__).resolve().parents[1] / "data"
UNITS = {"mm": 1e-3, "m": 1.0, "cm": 1e-2}

# file: (system, processor, point format); README.md in data/ gives each file's source and licence.
CORPUS = {
    "c3d/ezc3d/BTS.c3d": ("BTS", "Intel", "float"),
    "c3d/ezc3d/FP_Type1.c3d": ("type-1 force plates", "Intel", "float"),
    "c3d/ezc3d/FP_Type3.c3d": ("Qualisys", "Intel", "float"),
    "c3d/ezc3d/Optotrak.c3d": ("NDI Optotrak", "Intel", "float"),
    "c3d/ezc3d/Qualisys.c3d": ("Qualisys", "Intel", "float"),
    "c3d/ezc3d/Vicon.c3d": ("Vicon Nexus", "Intel", "float"),
    "c3d/ezc3d/read_NOTworking2.c3d": ("unnamed", "DEC", "int"),
    "c3d/c3d_org/sample_02/dec_int.c3d": ("AMASS / Vicon 370", "DEC", "int"),
    "c3d/c3d_org/sample_02/dec_real.c3d": ("AMASS / Vicon 370", "DEC", "float"),
    "c3d/c3d_org/sample_02/pc_int.c3d": ("AMASS / Vicon 370", "Intel", "int"),
    "c3d/c3d_org/sample_02/pc_real.c3d": ("AMASS / Vicon 370", "Intel", "float"),
    "c3d/c3d_org/sample_02/sgi_int.c3d": ("AMASS / Vicon 370", "SGI/MIPS", "int"),
    "c3d/c3d_org/sample_02/sgi_real.c3d": ("AMASS / Vicon 370", "SGI/MIPS", "float"),
    "captures/85_02.c3d": ("CMU (Vicon)", "Intel", "float"),
    "captures/HDM_bd_05-01_01_120_first1200.c3d": ("HDM05 excerpt", "Intel", "float"),
}
MARKERLESS = {"c3d/ezc3d/Kistler.c3d": ("Kistler force plates", "Intel", "int")}
EZC3D_READS = [k for k, v in CORPUS.items() if v[1] != "SGI/MIPS"]


def _ezc3d_reading(path: Path) -> dict:
    c = ezc3d.c3d(str(path))
    point = c["parameters"]["POINT"]
    unit = point["UNITS"]["value"][0].strip().lower() if "UNITS" in point else "mm"
    return {
        "points": np.asarray(c["data"]["points"])[:3].transpose(2, 1, 0) * UNITS[unit],
        "labels": [s.strip() for s in point["LABELS"]["value"]],
        "rate": float(point["RATE"]["value"][0]) if "RATE" in point else float(c["header"]["points"]["frame_rate"]),
        "first": int(c["header"]["points"]["first_frame"]),
    }


def test_the_corpus_covers_every_processor_type_and_point_format() -> None:
    kinds = set()
    for name, (_, processor, fmt) in {**CORPUS, **MARKERLESS}.items():
        lay = parse(DATA / name, (DATA / name).read_bytes())
        assert (PROCESSORS[lay.processor], "float" if lay.floating else "int") == (processor, fmt), name
        kinds.add((processor, fmt))
    assert kinds == {(p, f) for p in PROCESSORS.values() for f in ("int", "float")}
    assert len({v[0].split(" ")[0] for v in CORPUS.values()}) >= 6


@pytest.mark.parametrize("name", EZC3D_READS)
def test_reads_as_ezc3d_does(name: str) -> None:
    path = DATA / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", C3DWarning)  # Optotrak announces more frames than it holds
        r = read_c3d(path)
    ref = _ezc3d_reading(path)
    assert r.points.shape == ref["points"].shape
    assert list(r.labels) == ref["labels"][: r.n_points]
    assert r.rate == pytest.approx(ref["rate"], rel=1e-7)
    assert r.times[0] == pytest.approx(ref["first"] / r.rate)
    np.testing.assert_array_equal(np.isnan(r.points), np.isnan(ref["points"]))
    np.testing.assert_allclose(r.points, ref["points"], atol=1e-6, rtol=0)


def test_optotrak_is_read_up_to_its_last_whole_frame() -> None:
    with pytest.warns(C3DWarning, match="announces 1149 frames but holds 29"):
        r = read_c3d(DATA / "c3d/ezc3d/Optotrak.c3d")
    assert (r.n_frames, r.n_points, r.rate) == (29, 54, 30.0)


@pytest.mark.parametrize("fmt", ["int", "real"])
def test_sgi_mips_files_read_as_their_intel_and_dec_twins(fmt: str) -> None:
    sample = DATA / "c3d/c3d_org/sample_02"
    sgi, pc, dec = (read_c3d(sample / f"{cpu}_{fmt}.c3d") for cpu in ("sgi", "pc", "dec"))
    # dec_int stores 59 of its 8928 integers one unit (0.28 mm) off the others (ezc3d reads it so)
    lsb = parse(sample / "pc_int.c3d", (sample / "pc_int.c3d").read_bytes()).scale * 1e-3 if fmt == "int" else 0.0
    for twin, atol in ((pc, 0.0), (dec, lsb * 1.000001)):
        assert sgi.labels == twin.labels and sgi.rate == twin.rate
        np.testing.assert_array_equal(sgi.times, twin.times)
        np.testing.assert_array_equal(np.isnan(sgi.points), np.isnan(twin.points))
        np.testing.assert_allclose(sgi.points, twin.points, atol=atol, rtol=0)


def test_integer_and_float_variants_agree_to_the_integer_resolution() -> None:
    sample = DATA / "c3d/c3d_org/sample_02"
    ints, reals = read_c3d(sample / "pc_int.c3d"), read_c3d(sample / "pc_real.c3d")
    scale = parse(sample / "pc_int.c3d", (sample / "pc_int.c3d").read_bytes()).scale
    np.testing.assert_array_equal(np.isnan(ints.points), np.isnan(reals.points))
    np.testing.assert_allclose(ints.points, reals.points, atol=scale * 1e-3, rtol=0)


def test_a_file_without_markers_is_refused_in_words() -> None:
    path = DATA / "c3d/ezc3d/Kistler.c3d"
    with pytest.raises(C3DError, match="has no marker data") as info:
        read_c3d(path)
    assert str(path) in str(info.value) and info.value.argument == "path"
    assert "index" not in str(info.value)


def test_units_in_metres_are_kept() -> None:
    r = read_c3d(DATA / "c3d/ezc3d/FP_Type1.c3d")
    ref = ezc3d.c3d(str(DATA / "c3d/ezc3d/FP_Type1.c3d"))
    assert ref["parameters"]["POINT"]["UNITS"]["value"][0].strip() == "m"
    np.testing.assert_allclose(r.points, np.asarray(ref["data"]["points"])[:3].transpose(2, 1, 0), atol=1e-9)


_CHILD = """
import sys, numpy as np, ezc3d
c = ezc3d.c3d(sys.argv[1])
p = c["parameters"]["POINT"]
u = p["UNITS"]["value"][0].strip().lower() if "UNITS" in p and len(p["UNITS"]["value"]) else "mm"
np.savez(sys.argv[2], points=np.asarray(c["data"]["points"])[:3].transpose(2, 1, 0), unit=u,
         labels=np.array([s.strip() for s in p["LABELS"]["value"]] if "LABELS" in p else []))
"""

# Files of the c3d.org suite that ezc3d misreads: it takes POINT:USED (12) over the header's 11
# points that the labels and the file size confirm, or drops the header's analog words when
# ANALOG:RATE is missing; its points then jump by metres between frames.
EZC3D_MISREADS = {"kyowadengyo.c3d", "dynamic.C3D", "standing.C3D", "type1.C3D"}


def _median_step(points: np.ndarray) -> float:
    return float(np.nanmedian(np.linalg.norm(np.diff(points, axis=0), axis=2)))


@pytest.mark.slow
def test_whole_corpus_against_ezc3d(tmp_path: Path) -> None:
    """Every file under $CLOTHFOLD_C3D_CORPUS: read as ezc3d reads it (ezc3d in a child with a
    time limit, as it crashes or spins on some), or refused with a C3DError naming it."""
    root = os.environ.get("CLOTHFOLD_C3D_CORPUS")
    if not root:
        pytest.skip("set CLOTHFOLD_C3D_CORPUS to a directory of C3D files")
    files = sorted(p for p in Path(root).rglob("*") if p.suffix.lower() == ".c3d")
    assert files
    for path in files:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", C3DWarning)
                r = read_c3d(path)
        except C3DError as exc:
            assert str(path) in str(exc)
            continue
        out = tmp_path / "ref.npz"
        try:
            run = subprocess.run([sys.executable, "-c", _CHILD, str(path), str(out)], capture_output=True, timeout=60)
        except subprocess.TimeoutExpired:
            continue  # ezc3d spins on it: nothing to compare with
        if run.returncode != 0:
            continue  # ezc3d refuses (MIPS, odd parameters) or crashes
        ref = np.load(out)
        unit = {"mete": 1.0}.get(str(ref["unit"]), UNITS.get(str(ref["unit"]), 1e-3))
        pts = ref["points"] * unit
        if path.name in EZC3D_MISREADS:
            assert _median_step(r.points) < _median_step(pts) / 10, path
            continue
        assert pts.shape == r.points.shape, path
        np.testing.assert_array_equal(np.isnan(r.points), np.isnan(pts), err_msg=str(path))
        np.testing.assert_allclose(r.points, pts, atol=1e-6, rtol=0, err_msg=str(path))
        assert list(r.labels) == list(ref["labels"])[: r.n_points], path


@pytest.mark.slow
def test_the_six_variants_of_c3d_org_sample_01_agree() -> None:
    """Eb015{p,s,v}{i,r}: one capture in Intel, SGI/MIPS and DEC, integer and float."""
    root = os.environ.get("CLOTHFOLD_C3D_CORPUS")
    files = sorted(Path(root).rglob("Eb015??.c3d")) if root else []
    if len(files) != 6:
        pytest.skip("set CLOTHFOLD_C3D_CORPUS to a directory holding c3d.org's sample_01")
    ref = read_c3d(files[0])
    for path in files[1:]:
        r = read_c3d(path)
        assert r.labels == ref.labels and r.rate == ref.rate, path
        np.testing.assert_array_equal(np.isnan(r.points), np.isnan(ref.points), err_msg=str(path))
        np.testing.assert_allclose(r.points, ref.points, atol=1e-6, rtol=0, err_msg=str(path))
