"""The user's own grasps and tools: export a set, benchmark files no test generated, compare
two runs, CSV tables, warm starts and plots from `gfobench solve`."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from gfobench.bench.store import storage
from gfobench.bench.store.schema import RESULTS
from gfobench.commands.cli import main
from gfobench.commands.run_cmd import QUICK as QUICK_SIZES
from gfobench.problems.contact import Contact
from gfobench.problems.io import load_problem, save_problem, save_problems
from gfobench.problems.problem import GraspProblem

QUICK = ["--quick", "--algorithms", "liu-li", "socp-clarabel", "--no-progress"]


def _my_grasps(tmp_path):
    """Hand-made grasps (not from the generators): a 4-finger box, a 3-finger pinch set."""
    d = tmp_path / "my_grasps"
    d.mkdir()
    box = GraspProblem((Contact([0.04, 0, 0.01], [-1, 0, 0], "PCWF", 0.6),
                        Contact([-0.04, 0, -0.01], [1, 0, 0], "PCWF", 0.6),
                        Contact([0, 0.03, 0], [0, -1, 0.1], "SFCE", 0.5, 0.01),
                        Contact([0, -0.03, 0], [0, 1, 0.1], "FPC")),
                       [0, 0, -4.9, 0, 0, 0], name="box [4 fingers]")
    save_problem(box, d / "box.json")
    pinches = [GraspProblem((Contact([r, 0, 0], [-1, 0, 0], "SFCE", 0.8, 0.02),
                             Contact([-r, 0, 0], [1, 0, 0], "SFCE", 0.8, 0.02)),
                            [0, 0, -2.0, 0, 0, 0], name=f"pinch-{r}") for r in (0.02, 0.05)]
    save_problems(pinches, d / "pinches.json")
    return d


def test_run_benchmarks_the_users_own_files(tmp_path, capsys):
    grasps, out = _my_grasps(tmp_path), tmp_path / "run"
    assert main(["run", "--problems", str(grasps), "--out", str(out), *QUICK]) == 0
    df = storage.read_table(out, RESULTS)
    assert set(df["set"]) == {"user"}
    assert set(df["problem"]) == {"box [4 fingers]", "pinch-0.02", "pinch-0.05"}
    htl = df[df["algorithm"] == "liu-li"]
    assert htl["verified"].all() and (htl["status"] == "optimal").all()
    assert "## Your problems" in (out / "report.md").read_text()
    # a changed file is another run: refused
    (grasps / "box.json").write_text((grasps / "box.json").read_text().replace("4.9", "5.9"))
    assert main(["run", "--problems", str(grasps), "--out", str(out), *QUICK]) == 2
    assert "problem_files" in capsys.readouterr().err


def test_export_writes_problem_files_that_load_back(tmp_path):
    assert main(["export", "singular", "--count", "3", "--fingers", "3,4",
                 "--out", str(tmp_path)]) == 0
    files = sorted(tmp_path.glob("*.json"))
    assert len(files) == 3 and all(load_problem(f).singular for f in files)
    assert main(["export", "nope", "--out", str(tmp_path)]) == 2


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("cmp")
    for name, seed in (("a", "0"), ("b", "0")):
        assert main(["run", "--sets", "paper", "--out", str(base / name), "--seed", seed,
                     *QUICK]) == 0
    return base / "a", base / "b"


def test_compare_prints_ratios_and_status_changes(two_runs, capsys):
    a, b = two_runs
    assert main(["compare", str(a), str(b), "--json"]) == 0
    cmp = json.loads(capsys.readouterr().out)
    rows = {r["algorithm"]: r for r in cmp["rows"]}
    assert set(rows) == {"liu-li", "socp-clarabel"}
    # the two paper grasps, each repeated as often as --quick repeats
    assert rows["liu-li"]["common"] == 2 * QUICK_SIZES["repeat"]
    assert rows["liu-li"]["changes"] == []
    assert 0.1 < rows["liu-li"]["ratio"] < 10
    assert main(["compare", str(a), str(b)]) == 0
    assert "B / A" in capsys.readouterr().out


def test_report_csv_writes_the_tables(two_runs):
    a, _ = two_runs
    assert main(["report", str(a), "--csv"]) == 0
    summary = pd.read_csv(a / "summary.csv")
    assert {"algorithm", "median_s", "p99_s", "verified"} <= set(summary.columns)
    assert len(pd.read_csv(a / "results.csv")) == len(storage.read_table(a, RESULTS))


def test_solve_warm_start_plot_and_limits(tmp_path, capsys):
    grasps = _my_grasps(tmp_path)
    f = grasps / "box.json"
    assert main(["solve", str(f), "--json"]) == 0
    sol = tmp_path / "sol.json"
    sol.write_text(capsys.readouterr().out)
    assert main(["solve", str(f), "--start", str(sol), "--json", "--max-iter", "50"]) == 0
    warm = json.loads(capsys.readouterr().out)
    assert warm["iterations"] <= 1 and warm["verified"]
    np.testing.assert_allclose(warm["x"], json.loads(sol.read_text())["x"], atol=1e-6)
    png = tmp_path / "grasp.png"
    assert main(["solve", str(f), "--plot", str(png), "-a", "htl"]) == 0
    assert png.stat().st_size > 10_000
    assert main(["solve", str(f), "--start", str(f)]) == 2  # not a list of forces
    assert main(["solve", str(f), "--time-limit", "-1"]) == 2
    assert main(["solve", str(grasps / "pinches.json"), "--plot", str(png)]) == 2
