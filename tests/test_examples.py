"""Every example runs as a script (a subprocess) and ends with its summary line.

Each case names the script, its arguments (``{tmp}`` is the test's temporary directory) and a
check of the last printed line and of the files it wrote. A new example gets a case here;
:func:`test_every_example_has_a_case` fails until it does.
"""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def last_line(script: str, *args: str, timeout: float = 600) -> str:
    """Runs ``examples/<script>`` with ``args`` and returns the last line it printed."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=timeout, check=False
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines, f"{script} printed nothing"
    return lines[-1]


def _clean_capture(line: str, tmp: Path) -> None:
    m = re.search(r"removed (\d+)% \(true markers lost (\d+)\), label swaps (\d+)", line)
    assert m, line
    assert m.groups() == ("100", "0", "0")
    med = float(re.search(r"median ([\d.]+) mm", line).group(1))
    p95 = float(re.search(r"p95 ([\d.]+) mm", line).group(1))
    assert med <= 3.0 and p95 <= 10.0
    assert line.endswith("unfilled 0")


def _real_gaps(line: str, tmp: Path) -> None:
    m = re.fullmatch(
        r"real captures: best median in (\d+) .*: linear (\d+), cubic (\d+), quintic (\d+), pca (\d+)", line
    )
    assert m, line
    cells, *wins = map(int, m.groups())
    assert sum(wins) == cells and wins[0] < cells


def _compare_orders(line: str, tmp: Path) -> None:
    assert line.startswith("towel captures: ghosts kept 0, true markers lost 0, label swaps 0"), line


def _pendulum_swingup(line: str, tmp: Path) -> None:
    last = line.split()
    assert last[0] == "episodes" and last[2] == "success"
    assert last[3] == "True", line
    assert int(last[1]) <= 5
    assert float(last[5]) < 30.0


def _double_integrator(line: str, tmp: Path) -> None:
    last = line.split()
    assert last[0] == "episodes" and last[2] == "success" and last[4] == "final_distance"
    assert last[3] == "True", line
    assert float(last[5]) < 0.1


def _align_towel(line: str, tmp: Path) -> None:
    assert line.startswith("reward ")
    assert 0.95 < float(line.split()[1]) <= 1.0


def _follow_path(line: str, tmp: Path) -> None:
    assert line.startswith("follow_path: 181 frames x 2 arms, reachable ")
    assert "collisions 0 / 0" in line
    assert (tmp / "pose.png").stat().st_size > 1000


def _render_robots(line: str, tmp: Path) -> None:
    assert line == f"render_robots: wrote 2 PNG files to {tmp}"
    assert (tmp / "wam_torso.png").stat().st_size > 1000 and (tmp / "baxter.png").stat().st_size > 1000


def _fold_sleeve(line: str, tmp: Path) -> None:
    last = line.split()
    assert last[0] == "episodes" and last[2] == "success" and last[4] == "final_E_m"
    best, teacher = float(last[7]), float(last[9])
    assert teacher < 0.06
    assert best < 0.15  # PILCO folds within the paper's threshold at least once in six episodes
    assert (tmp / "e_m.png").stat().st_size > 1000
    assert (tmp / "fold_sleeve.gif").stat().st_size > 10000


def _swing_towel(line: str, tmp: Path) -> None:
    name, value = line.split("=")
    assert name == "fraction_on_table"
    assert 0.3 <= float(value) <= 1.0
    assert (tmp / "swing_towel.gif").stat().st_size > 0
    assert (tmp / "swing_towel_strip.png").stat().st_size > 0


def _demonstrate(line: str, tmp: Path) -> None:
    fields = dict(item.split("=") for item in line.split())
    assert int(fields["demonstrations"]) == 2
    assert float(fields["quality_min"]) >= 0.9
    assert (tmp / "demo_strip.png").exists()


Check = Callable[[str, Path], None]

#: script, arguments, check of the last line and the files written.


def _vendor_file(line: str, tmp: Path) -> None:
    m = re.search(r"(\d+) gaps, filled (\d+) by spline, (\d+) by pca, (\d+) left absent", line)
    assert m, line
    assert int(m.group(1)) > 0 and int(m.group(2)) + int(m.group(3)) > 0
    assert line.endswith("read back with the same gaps: True")


def _record_rollout(line: str, tmp: Path) -> None:
    m = re.fullmatch(
        r"record_rollout: (\d+) frames, reward ([\d.]+), .* and rollout\.(mp4|gif) \((\d+) frames, 160x90\)", line
    )
    assert m, line
    assert 0.0 < float(m[2]) <= 1.0
    assert (tmp / "rollout.rrd").stat().st_size > 10_000
    assert (tmp / f"rollout.{m[3]}").stat().st_size > 1000


CASES: list[tuple[str, tuple[str, ...], Check]] = [
    ("mocap/clean_capture.py", (), _clean_capture),
    ("mocap/real_gaps.py", ("--gaps", "5"), _real_gaps),
    ("mocap/compare_orders.py", ("--runs", "2"), _compare_orders),
    ("pilco/pendulum_swingup.py", (), _pendulum_swingup),
    ("pilco/double_integrator.py", (), _double_integrator),
    ("registration/align_towel.py", (), _align_towel),
    ("robot/follow_path.py", ("--out", "{tmp}/pose.png"), _follow_path),
    ("robot/render_robots.py", ("--out-dir", "{tmp}"), _render_robots),
    ("shirt/fold_sleeve.py", ("--out", "{tmp}"), _fold_sleeve),
    ("sim/swing_towel.py", ("--out", "{tmp}", "--frames-every", "24"), _swing_towel),
    ("towel/demonstrate.py", ("--n", "2", "--out", "{tmp}"), _demonstrate),
    ("mocap/vendor_file.py", (str(ROOT / "data/c3d/c3d_org/sample_02/sgi_int.c3d"),), _vendor_file),
    (
        "viz/record_rollout.py",
        ("--out-dir", "{tmp}", "--fps", "2", "--width", "160", "--height", "90"),
        _record_rollout,
    ),
]

#: Examples too slow for ``make test`` (run with ``-m slow``): the shirt's PILCO compiles its
#: 10-step long-term cost with JAX, about one to two minutes here; the recording example swings
#: the full towel twice and follows it with the robot's IK.
SLOW = {"shirt/fold_sleeve.py", "viz/record_rollout.py"}


@pytest.mark.parametrize(
    ("script", "args", "check"),
    [pytest.param(*case, id=case[0], marks=[pytest.mark.slow] if case[0] in SLOW else []) for case in CASES],
)
def test_example(script: str, args: tuple[str, ...], check: Check, tmp_path: Path) -> None:
    line = last_line(script, *(a.replace("{tmp}", str(tmp_path)) for a in args), timeout=1200)
    check(line, tmp_path)
    _LAST[script] = line


#: The last line of each example run above, for the determinism check.
_LAST: dict[str, str] = {}


def test_follow_path_is_deterministic(tmp_path: Path) -> None:
    """A second run prints the same line (against the run above, or two runs when run alone)."""
    first = _LAST.get("robot/follow_path.py") or last_line("robot/follow_path.py", "--out", str(tmp_path / "a.png"))
    assert last_line("robot/follow_path.py", "--out", str(tmp_path / "b.png")) == first


def test_every_example_has_a_case() -> None:
    scripts = {p.relative_to(EXAMPLES).as_posix() for p in EXAMPLES.rglob("*.py")}
    assert scripts == {case[0] for case in CASES}
