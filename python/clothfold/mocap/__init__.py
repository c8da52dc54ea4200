"""Motion capture: recordings, C3D files, cleaning (ghosts, labels, gaps) and simulated capture.

The towel paper's section IV turns raw captures of 28 edge markers into fixed-size vectors;
this package reads and writes the captures (:func:`read_c3d`, :func:`write_c3d`), cleans them
(:func:`clean`, in the native core; :func:`fill_labelled` for files already labelled) and
simulates an optical capture with its faults (:mod:`clothfold.mocap.capture`).
"""

from clothfold.mocap.c3d import C3DError, C3DWarning, read_c3d, write_c3d
from clothfold.mocap.clean import (
    METHOD_NAMES,
    Cleaned,
    CleaningReport,
    Gap,
    clean,
    fill_edges,
    fill_pca,
    fill_spline,
    initial_methods,
    towel_edges,
    track_markers,
)
from clothfold.mocap.labelled import LabelledFill, fill_labelled
from clothfold.mocap.npz import from_npz, to_npz
from clothfold.mocap.recording import Recording

__all__ = [
    "METHOD_NAMES",
    "C3DError",
    "C3DWarning",
    "Cleaned",
    "CleaningReport",
    "Gap",
    "LabelledFill",
    "Recording",
    "clean",
    "fill_edges",
    "fill_labelled",
    "fill_pca",
    "fill_spline",
    "from_npz",
    "initial_methods",
    "read_c3d",
    "to_npz",
    "towel_edges",
    "track_markers",
    "write_c3d",
]
