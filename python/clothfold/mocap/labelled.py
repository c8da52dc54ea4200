"""Gap filling of a capture whose markers are already labelled, as a vendor's processed C3D is.

Such a file has its markers in fixed slots with gaps where a marker was not seen; tracking
them again by nearest neighbour (:func:`clothfold.mocap.clean`) would cut its fast markers
into pieces, so :func:`fill_labelled` only fills: a polynomial in time across short gaps, then
principal components of the other markers across gaps up to ``max_gap`` frames. What neither
can fill with enough support stays absent, and the result says how many samples and why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.clean import CleaningReport, _report, fill_pca, fill_spline, initial_methods
from clothfold.mocap.recording import Recording, check_times

__all__ = ["UNFILLED_REASONS", "LabelledFill", "fill_labelled"]

#: Why samples stay absent, in the order the reasons are tried on each gap.
UNFILLED_REASONS = (
    "marker never observed",
    "gap longer than max_gap",
    "gap at the start or end of the recording",
    "too few complete frames nearby for a trustworthy fill",
)
_MISSING = 4


@dataclass(frozen=True, eq=False)
class LabelledFill:
    """A filled capture: the recording, per-sample methods, the report and what stayed absent.

    ``unfilled[reason]`` counts the samples left absent for each of :data:`UNFILLED_REASONS`.
    """

    recording: Recording
    report: CleaningReport
    methods: NDArray[np.uint8]
    unfilled: dict[str, int]

    def summary(self) -> str:
        """One line: gaps, fills by method, and the samples left absent with their reasons."""
        r = self.report
        fills = ", ".join(f"{r.samples_by_method[m]} by {m}" for m in ("spline", "pca"))
        why = "; ".join(f"{n} {reason}" for reason, n in self.unfilled.items() if n)
        left = f"{r.unfilled_samples} left absent" + (f" ({why})" if why else "")
        return f"{r.n_frames} frames, {r.n_markers} markers, {len(r.gaps)} gaps, filled {fills}, {left}"


def _reasons(missing_before: NDArray[np.bool_], methods: NDArray[np.uint8], max_gap: int, report) -> dict[str, int]:
    out = dict.fromkeys(UNFILLED_REASONS, 0)
    t = methods.shape[0]
    for g in report.gaps:
        left = int(g.filled_by.get("missing", 0))
        if not left:
            continue
        if missing_before[:, g.marker].all():
            out[UNFILLED_REASONS[0]] += left
        elif g.length > max_gap:
            out[UNFILLED_REASONS[1]] += left
        elif g.start == 0 or g.start + g.length == t:
            out[UNFILLED_REASONS[2]] += left
        else:
            out[UNFILLED_REASONS[3]] += left
    return out


def fill_labelled(
    recording: Recording,
    *,
    spline_max_gap: int = 12,
    max_gap: int = 120,
    degree: int = 3,
    context: int = 4,
    pca_variance: float = 0.9999,
    pca_window: int = 240,
    pca_min_complete: int = 20,
) -> LabelledFill:
    """Fills the gaps of a labelled capture (markers in fixed slots, NaN where absent).

    ``"spline"`` fills gaps of at most ``spline_max_gap`` frames from ``context`` frames either
    side; ``"pca"`` then fills gaps of at most ``max_gap`` frames from the other markers when
    ``pca_min_complete`` complete frames lie within ``pca_window``. Nothing is extrapolated from
    one side only, and a marker never seen is not invented. The arguments are checked as in
    :func:`clothfold.mocap.fill_spline` and :func:`clothfold.mocap.fill_pca`.

    Example:
        >>> import numpy as np
        >>> from clothfold.mocap import Recording
        >>> t = np.arange(60) / 100
        >>> pts = np.stack([np.column_stack([t, np.full(60, y), t**2]) for y in (0, .1, .2)], 1)
        >>> pts[20:26, 1] = np.nan
        >>> pts[:3, 2] = np.nan
        >>> fill_labelled(Recording(t, pts)).summary()
        '60 frames, 3 markers, 2 gaps, filled 6 by spline, 3 by pca, 0 left absent'
    """
    if not isinstance(recording, Recording):
        raise InvalidArgumentError(f"recording: must be a Recording, got {type(recording).__name__}", "recording")
    times = check_times(recording.times, min_frames=2)
    before = initial_methods(recording.points)
    pts, methods = recording.points.copy(), before.copy()
    seen = ~(before == _MISSING).all(axis=0)  # a marker never seen has nothing to fill from
    if seen.any():
        sub, codes, _ = fill_spline(
            times, pts[:, seen], before[:, seen], degree=degree, context=context, max_gap=spline_max_gap
        )
        sub, codes, _ = fill_pca(
            sub, codes, variance=pca_variance, max_gap=max_gap, window=pca_window, min_complete=pca_min_complete
        )
        pts[:, seen], methods[:, seen] = sub, codes
    missing_before = before == _MISSING
    report = _report(missing_before, methods, np.zeros(recording.n_frames, dtype=np.int64), 0, 0, None)
    filled = Recording(recording.times, pts, recording.labels, recording.rate)
    return LabelledFill(filled, report, methods, _reasons(missing_before, methods, max_gap, report))
