"""``clothfold shirt sweep`` and ``clothfold pilco SYSTEM --seeds`` on the sweep runner, driven
through ``main`` on the local pool with the learning scripted (test_cli_sweeps_support): the
tables and figures rebuilt from the summaries on disk, a failed run giving exit 1 and listed, a
resume redoing only the incomplete runs."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pytest

from clothfold.cli import main
from clothfold.cli.pilco import sweep_table
from clothfold.cli.shirt import table_ii, table_markdown
from clothfold.sweeps import read_summary, studies
from test_cli_sweeps_support import PILCO, SHIRT, scripted_e_m

SHIRT_ARGS = ["--pilco-episodes", "6", "--q-episodes", "7", "--quiet"]
PILCO_ARGS = ["--episodes", "3", "--horizon", "1", "--basis", "3", "--iterations", "2", "--quiet"]


@pytest.fixture
def scripted(monkeypatch: pytest.MonkeyPatch) -> None:
    """The commands' specs name the scripted run functions (which a pool worker imports)."""
    monkeypatch.setattr(studies, "shirt_specs", functools.partial(studies.shirt_specs, function=SHIRT))
    monkeypatch.setattr(studies, "pilco_specs", functools.partial(studies.pilco_specs, function=PILCO))


def _calls(root: Path) -> list[str]:
    return sorted((root / "calls.txt").read_text().split())


def test_shirt_sweep_runs_on_the_pool_and_builds_table_ii(tmp_path: Path, scripted, capsys) -> None:
    out = tmp_path / "shirt"
    argv = ["shirt", "sweep", "--methods", "pilco,qlearning", "--seeds", "2", "--first-seed", "3"]
    assert main([*argv, "--out", str(out), *SHIRT_ARGS, "--workers", "2"]) == 0
    names = ["pilco-3", "pilco-4", "qlearning-3", "qlearning-4"]
    assert _calls(out) == names
    summaries = [read_summary(out / n) for n in names]
    for name, s in zip(names, summaries, strict=True):
        method, seed = name.rsplit("-", 1)
        assert s["complete"] and s["method"] == method and s["seed"] == int(seed)
        assert s["E_m"] == scripted_e_m(int(seed), 6 if method == "pilco" else 7)
        assert s["run_spec"]["function"] == SHIRT and s["settings"]["task"]["n_moves"] == 10
    table = json.loads((out / "table.json").read_text())
    assert table == table_ii(summaries) and table["pilco"]["seeds"] == table["qlearning"]["seeds"] == 2
    assert table["qlearning"]["N_mean"] == 7.0 and table["pilco"]["successes"] == 0  # 5 below 0.15 from the 3rd
    assert (out / "table.md").read_text() == table_markdown(table)
    assert (out / "e_m.png").read_bytes()[:4] == b"\x89PNG"
    assert table_markdown(table) in capsys.readouterr().out


def test_shirt_sweep_lists_a_failed_run_and_resumes_it(tmp_path: Path, scripted, capsys) -> None:
    out = tmp_path / "shirt"
    out.mkdir()
    (out / "fail").write_text("qlearning-1\n")
    argv = ["shirt", "sweep", "--methods", "pilco-no-marker,qlearning", "--seeds", "2", "--out", str(out), *SHIRT_ARGS]
    assert main([*argv, "--workers", "1"]) == 1
    err = capsys.readouterr().err
    assert "1 of 4 runs failed" in err and "shirt qlearning seed 1" in err and "scripted failure of qlearning-1" in err
    assert json.loads((out / "table.json").read_text())["qlearning"]["seeds"] == 1  # the complete runs only
    kept = {n: (out / n / "summary.json").read_bytes() for n in ("pilco-no-marker-0", "pilco-no-marker-1")}

    (out / "fail").unlink()
    assert main([*argv, "--workers", "1"]) == 2  # complete runs in OUT: refused without --resume
    assert "--resume" in capsys.readouterr().err
    assert main([*argv, "--workers", "1", "--resume"]) == 0
    assert (out / "calls.txt").read_text().split().count("qlearning-1") == 2 and len(_calls(out)) == 5
    assert all((out / n / "summary.json").read_bytes() == b for n, b in kept.items())
    table = json.loads((out / "table.json").read_text())
    assert table["qlearning"]["seeds"] == table["pilco-no-marker"]["seeds"] == 2
    assert (out / "e_m.png").exists()


def test_pilco_seeds_run_on_the_pool_fail_and_resume(tmp_path: Path, scripted, capsys) -> None:
    out = tmp_path / "pendulum"
    out.mkdir()
    (out / "fail").write_text("seed-5\n")
    argv = ["pilco", "pendulum", "--seeds", "3-5", "--out", str(out), *PILCO_ARGS, "--workers", "2"]
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert "pilco pendulum seed 5" in captured.err and "scripted failure of seed-5" in captured.err
    assert captured.out.strip().endswith("pendulum seeds 3 succeeded 2, 1 failed")
    rows = json.loads((out / "sweep.json").read_text())
    assert [r["seed"] for r in rows] == [3, 4] and (out / "table.md").read_text() == sweep_table(rows)

    (out / "fail").unlink()
    assert main([*argv, "--resume"]) == 0
    assert _calls(out) == ["seed-3", "seed-4", "seed-5", "seed-5"]
    rows = json.loads((out / "sweep.json").read_text())
    assert [r["seed"] for r in rows] == [3, 4, 5] and all(r["complete"] for r in rows)
    assert rows[0]["cost"] == [10.0 / (k + 1) + 3 for k in range(4)] and rows[0]["episodes"] == 3
    assert rows[0]["config"]["max_episodes"] == 3 and rows[0]["run_spec"]["function"] == PILCO
    table = (out / "table.md").read_text().splitlines()
    assert [line.split(" | ")[0] for line in table[2:5]] == ["| 3", "| 4", "| 5"]
    assert "3 of 3 seeds succeeded" in table[-1]
    assert all((out / f"seed-{s}" / "cost.png").exists() for s in (3, 4, 5))
    assert capsys.readouterr().out.strip().endswith("pendulum seeds 3 succeeded 3")


def test_sweep_options_need_a_sweep_and_sound_arguments(tmp_path: Path, capsys) -> None:
    assert main(["pilco", "pendulum", "--seed", "1", "--out", str(tmp_path / "one"), "--workers", "2"]) == 2
    assert "need --seeds" in capsys.readouterr().err and not (tmp_path / "one").exists()
    bad = ["pilco", "pendulum", "--seeds", "1,1", "--out", str(tmp_path / "twice"), "--quiet"]
    assert main(bad) == 2 and "share the directory" in capsys.readouterr().err
    shirt = ["shirt", "sweep", "--methods", "sarsa", "--out", str(tmp_path / "s"), "--quiet"]
    assert main(shirt) == 2 and "methods" in capsys.readouterr().err
    ray = ["shirt", "sweep", "--out", str(tmp_path / "s"), "--ray", "--ray-address", "auto", "--quiet"]
    assert main(ray) == 2 and "ray_address" in capsys.readouterr().err
