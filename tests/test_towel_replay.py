"""The direct replay's statistics and the results page's paired tests."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import binomtest

from clothfold.exceptions import InvalidArgumentError
from clothfold.tasks.towel.replay import replay_demonstrations, wilson
from clothfold.tasks.towel.results import collect_runs, method_table, paired_tests, results_page


def test_wilson_interval_covers_and_matches_its_formula() -> None:
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and 0.25 < hi < 0.35  # the rule of three's neighbourhood: 3.84 / 13.84
    assert hi == pytest.approx(3.8416 / 13.8416, rel=1e-4)
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(1 - hi)
    # Close to the exact (Clopper-Pearson) interval for a moderate n.
    ci = binomtest(40, 80).proportion_ci(0.95)
    assert abs(wilson(40, 80)[0] - ci.low) < 0.01 and abs(wilson(40, 80)[1] - ci.high) < 0.01


def _run(method: str, seed: int, rate: float, executions: int = 30) -> dict:
    n = 10
    k = round(rate * n)
    ex = [{"reward": 0.9, "fold_quality": 1.0}] * k + [{"reward": 0.7, "fold_quality": 0.5}] * (n - k)
    return {
        "method": method,
        "seed": seed,
        "executions": executions,
        "converged_at": executions - 10 if method == "full" else None,
        "returned": {"executions": ex, "fold_rate": k / n},
    }


def test_paired_test_finds_a_consistent_improvement() -> None:
    runs = [_run("full", s, 0.9) for s in range(8)] + [_run("replay", s, 0.1 * (s % 4)) for s in range(8)]
    rows = {r["method"]: r for r in method_table(runs)}
    assert rows["full"]["returned_fold_rate_pooled"] == pytest.approx(0.9)
    assert rows["full"]["converged"] == 8 and rows["replay"]["converged"] == 0
    (t,) = paired_tests(runs)
    assert t["method"] == "replay" and t["seeds"] == 8 and t["p"] < 0.01
    # No difference: no test result, not a spurious p.
    same = [_run("full", s, 0.5) for s in range(5)] + [_run("explore", s, 0.5) for s in range(5)]
    assert paired_tests(same)[0]["p"] is None


def test_results_page_is_written_from_the_runs(tmp_path) -> None:
    for r in [_run("full", s, 0.9) for s in range(3)] + [_run("replay", s, 0.2) for s in range(3)]:
        d = tmp_path / "sweep" / r["method"] / f"seed_{r['seed']:02d}"
        d.mkdir(parents=True)
        (d / "summary.json").write_text(json.dumps(r))
    text = results_page(tmp_path / "sweep", tmp_path / "docs" / "towel_results.md", command="clothfold towel results")
    assert "| best direct replay (no learning) | 3 | 20 %" in text
    assert (tmp_path / "docs" / "towel_results.png").stat().st_size > 0
    assert len(collect_runs(tmp_path / "sweep")) == 6
    with pytest.raises(InvalidArgumentError, match="sweep"):
        collect_runs(tmp_path / "docs")


def test_replay_rejects_bad_arguments(tmp_path) -> None:
    with pytest.raises(InvalidArgumentError, match="executions"):
        replay_demonstrations(tmp_path, tmp_path / "out", executions=0)
    with pytest.raises(InvalidArgumentError, match="demos"):
        replay_demonstrations(tmp_path / "missing", tmp_path / "out")
    assert np.isfinite(wilson(3, 7)).all()


def test_commands_name_the_bad_argument(tmp_path, capsys) -> None:
    from clothfold.cli import main

    assert main(["towel", "replay", "--demos", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 2
    assert "demos" in capsys.readouterr().err
    assert main(["towel", "learn", "--demos", str(tmp_path), "--out", str(tmp_path / "o"), "--budget", "0"]) == 2
    assert "budget" in capsys.readouterr().err
    assert main(["towel", "replay", "--demos", str(tmp_path), "--out", str(tmp_path / "o"), "--hang-tilt", "-1"]) == 2
    assert "hang_tilt" in capsys.readouterr().err
    assert main(["towel", "replay", "--demos", str(tmp_path), "--out", str(tmp_path / "o"), "--executions", "0"]) == 2
    assert "executions" in capsys.readouterr().err
    assert (
        main(["towel", "learn", "--demos", str(tmp_path), "--out", str(tmp_path / "o"), "--returned-executions", "0"])
        == 2
    )
    assert "returned_executions" in capsys.readouterr().err
    assert main(["towel", "results", "--sweep", str(tmp_path), "--page", str(tmp_path / "p.md")]) == 2
    assert "sweep" in capsys.readouterr().err
