"""The benchmark harness: schema, storage (atomic, journaled, resumable), metrics, the run
and the report rebuilt from stored results."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gfobench import metrics, runner, storage
from gfobench.cli import main
from gfobench.schema import RESULTS, TRAJECTORY, SchemaError


def _row(i: int = 0, **over) -> dict:
    row = {
        "problem": f"p{i}", "set": "random", "fingers": 3, "models": "PCWF,PCWF,PCWF",
        "algorithm": "htl", "settings": "mid", "repetition": 0, "status": "optimal",
        "verified": True, "iterations": 5, "time_s": 1e-3, "setup_s": 0.0, "solve_s": 1e-3,
        "objective": 15.07, "gap": 1e-9, "balance_residual": 1e-12, "cone_margin": 0.1,
        "seed": 0, "message": "",
    }
    row.update(over)
    return row


# -- schema ---------------------------------------------------------------------------
def test_schema_rejects_wrong_dtype_and_missing_or_extra_column():
    assert RESULTS.check_row(_row())["time_s"] == 1e-3
    assert RESULTS.check_row(_row(iterations=np.int64(3)))["iterations"] == 3
    with pytest.raises(SchemaError, match="time_s"):
        RESULTS.check_row(_row(time_s="fast"))
    with pytest.raises(SchemaError, match="iterations"):
        RESULTS.check_row(_row(iterations=2.5))
    with pytest.raises(SchemaError, match="verified"):
        RESULTS.check_row(_row(verified="yes"))
    with pytest.raises(SchemaError, match="fingers"):
        RESULTS.check_row(_row(fingers=True))
    bad = _row()
    del bad["gap"]
    with pytest.raises(SchemaError, match="gap"):
        RESULTS.check_row(bad)
    with pytest.raises(SchemaError, match="extra"):
        RESULTS.check_row(_row(extra=1))


def test_schema_checks_frames_on_write(tmp_path):
    df = RESULTS.frame([_row(0), _row(1)])
    storage.write_parquet(df, RESULTS, tmp_path / "ok.parquet")
    assert pq.read_table(tmp_path / "ok.parquet").schema.names == RESULTS.names
    wrong = df.assign(iterations=df["iterations"].astype(float) + 0.5)
    with pytest.raises(SchemaError, match="iterations"):
        storage.write_parquet(wrong, RESULTS, tmp_path / "bad.parquet")
    with pytest.raises(SchemaError, match="seed"):
        storage.write_parquet(df.drop(columns="seed"), RESULTS, tmp_path / "bad.parquet")
    assert not (tmp_path / "bad.parquet").exists()


def test_table_rejects_a_bad_row_without_writing_it(tmp_path):
    with storage.Table(tmp_path, RESULTS) as t:
        t.add([_row(0)])
        with pytest.raises(SchemaError):
            t.add([_row(1), _row(2, time_s=None)])
    assert sorted(storage.read_table(tmp_path, RESULTS)["problem"]) == ["p0"]


# -- storage --------------------------------------------------------------------------
def test_table_round_trip_keeps_values_and_dtypes(tmp_path):
    rows = [_row(0), _row(1, gap=math.nan, objective=math.inf, cone_margin=-math.inf,
                         status="failed", verified=False)]
    with storage.Table(tmp_path, RESULTS) as t:
        t.add(rows)
    df = storage.read_table(tmp_path, RESULTS)
    assert list(df.columns) == RESULTS.names
    assert df["fingers"].dtype == np.int64 and df["verified"].dtype == bool
    assert math.isnan(df["gap"][1]) and df["objective"][1] == math.inf
    assert not (tmp_path / ".results.journal.jsonl").exists()


def test_journal_keeps_rows_not_yet_in_the_parquet_file(tmp_path):
    t = storage.Table(tmp_path, RESULTS, flush_every=math.inf)
    t.add([_row(0)])
    t.flush()
    t.add([_row(1)])
    t.add([_row(2)])  # then the process dies: no flush, no close
    with open(tmp_path / ".results.journal.jsonl", "a") as f:
        f.write('{"problem": "p3", "set": "ran')  # a line torn by the kill
    again = storage.Table(tmp_path, RESULTS)
    assert sorted(r["problem"] for r in again.rows()) == ["p0", "p1", "p2"]
    again.close()
    assert len(pq.read_table(tmp_path / "results.parquet")) == 3


def test_atomic_write_keeps_the_previous_file_when_writing_fails(tmp_path, monkeypatch):
    with storage.Table(tmp_path, RESULTS) as t:
        t.add([_row(0)])
    before = (tmp_path / "results.parquet").read_bytes()

    def broken(table, where, *a, **k):
        Path(where).write_bytes(b"PAR1 half a file")
        raise OSError("disk full")

    monkeypatch.setattr(storage.pq, "write_table", broken)
    t = storage.Table(tmp_path, RESULTS)
    t.add([_row(1)])
    with pytest.raises(OSError):
        t.flush()
    assert (tmp_path / "results.parquet").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []
    monkeypatch.undo()
    assert sorted(storage.read_table(tmp_path, RESULTS)["problem"]) == ["p0", "p1"]


def test_rows_are_unique_per_key_newest_wins(tmp_path):
    with storage.Table(tmp_path, RESULTS) as t:
        t.add([_row(0, time_s=1.0)])
        t.add([_row(0, time_s=2.0)])
    df = storage.read_table(tmp_path, RESULTS)
    assert len(df) == 1 and df["time_s"][0] == 2.0


# -- metrics --------------------------------------------------------------------------
def test_shifted_geometric_mean_against_a_hand_computation():
    # exp(mean(log([2, 3, 5]))) - 1 = 30 ** (1/3) - 1
    assert metrics.shifted_geometric_mean([1, 2, 4], 1.0) == pytest.approx(30 ** (1 / 3) - 1)
    assert metrics.shifted_geometric_mean([2, 8], 0.0) == pytest.approx(4.0)
    norm = metrics.normalized_sgm({"a": [2, 8], "b": [4, 16]}, 0.0)
    assert norm == pytest.approx({"a": 1.0, "b": 2.0})
    for bad in ([], [1, -1], [1, math.nan], [1, math.inf]):
        with pytest.raises(ValueError):
            metrics.shifted_geometric_mean(bad, 1.0)
    with pytest.raises(ValueError):
        metrics.shifted_geometric_mean([0, 1], 0.0)
    with pytest.raises(ValueError):
        metrics.shifted_geometric_mean([1], -1.0)


def test_percentile_matches_numpy_and_handles_inf():
    v = [3.0, 1.0, 2.0, 10.0]
    for q in (0, 50, 95, 100):
        assert metrics.percentile(v, q) == pytest.approx(np.percentile(v, q))
    assert metrics.percentile([1.0, math.inf], 100) == math.inf
    assert metrics.percentile([1.0, 2.0, math.inf], 50) == 2.0
    with pytest.raises(ValueError):
        metrics.percentile(v, 101)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.one_of(st.floats(1e-3, 1e3), st.just(math.inf)),
                         min_size=3, max_size=3), min_size=1, max_size=12))
def test_performance_profile_properties(costs):
    prof = metrics.performance_profile(np.array(costs), ["a", "b", "c"])
    r = prof.ratios
    assert (r >= 1).all()
    solved_by_some = np.isfinite(np.array(costs)).any(axis=1)
    assert r.shape[0] == solved_by_some.sum()  # problems nobody solved are dropped
    if r.shape[0] == 0:
        return
    taus = np.array([1.0, 1.5, 3.0, 10.0, 1e7])
    rho = prof.rho(taus)
    assert ((rho >= 0) & (rho <= 1)).all()
    assert (np.diff(rho, axis=0) >= 0).all()  # nondecreasing in tau
    assert rho[0].sum() >= 1 - 1e-12  # every problem has a best solver
    assert rho[-1] == pytest.approx(np.isfinite(r).mean(axis=0))  # limit: share solved
    for j, name in enumerate("abc"):
        t, rh = prof.steps(name)
        assert t[0] == 1.0 and (np.diff(t) >= 0).all() and (np.diff(rh) >= 0).all()
        assert rh[-1] == pytest.approx(rho[-1, j])


def test_performance_profile_validates_input():
    with pytest.raises(ValueError):
        metrics.performance_profile(np.array([[1.0, 0.0]]), ["a", "b"])
    with pytest.raises(ValueError):
        metrics.performance_profile(np.array([[1.0, math.nan]]), ["a", "b"])
    with pytest.raises(ValueError):
        metrics.performance_profile(np.array([[1.0, 2.0]]), ["a"])


# -- the run ----------------------------------------------------------------------------
SMALL = dict(sets=("paper",), algorithms=("htl", "socp-clarabel"), repeat=2,
             settings=("mid",))


def _keys(df: pd.DataFrame) -> list[tuple]:
    return [tuple(r) for r in df[list(RESULTS.key)].itertuples(index=False)]


def test_resume_skips_completed_rows_and_rerun_measures_again(tmp_path):
    cfg = runner.RunConfig(out=str(tmp_path), **SMALL)
    first = runner.run(cfg, show_progress=False)
    assert first.rows == 2 * 2 * 2 and first.skipped == 0
    df1 = storage.read_table(tmp_path, RESULTS)
    again = runner.run(cfg, show_progress=False)
    assert again.rows == 0 and again.skipped == 8
    pd.testing.assert_frame_equal(storage.read_table(tmp_path, RESULTS), df1)
    more = runner.run(runner.RunConfig(out=str(tmp_path), **(SMALL | {"repeat": 3})),
                      show_progress=False)
    assert more.rows == 4  # only the new repetition
    rerun = runner.run(runner.RunConfig(out=str(tmp_path), rerun=True, **SMALL),
                       show_progress=False)
    assert rerun.rows == 8
    df = storage.read_table(tmp_path, RESULTS)
    assert len(df) == 12 and len(set(_keys(df))) == 12
    assert len(storage.read_metadata(tmp_path)) == 4


def test_an_interrupted_run_keeps_every_measured_row(tmp_path, monkeypatch):
    measured: list = []
    real = runner.measure

    def flaky(solver, problem, setting, **kw):
        if len(measured) == 5:
            raise KeyboardInterrupt
        res = real(solver, problem, setting, **kw)
        measured.append(res)
        return res

    monkeypatch.setattr(runner, "measure", flaky)
    cfg = runner.RunConfig(out=str(tmp_path), **SMALL)
    with pytest.raises(KeyboardInterrupt):
        runner.run(cfg, show_progress=False)
    kept = storage.read_table(tmp_path, RESULTS)
    # 5 solves: warm-up + 2 rows, warm-up + 1 row -> 3 rows measured, 3 kept
    assert len(kept) == 3
    assert storage.read_metadata(tmp_path)[-1]["finished"] is False
    monkeypatch.setattr(runner, "measure", real)
    runner.run(cfg, show_progress=False)
    df = storage.read_table(tmp_path, RESULTS)
    assert len(df) == 8 and len(set(_keys(df))) == 8
    merged = kept.merge(df, on=list(RESULTS.key), suffixes=("", "_after"))
    assert (merged["time_s"] == merged["time_s_after"]).all()  # measured once, kept


def test_an_interrupted_trajectory_pass_resumes_where_it_stopped(tmp_path, monkeypatch):
    cfg = runner.RunConfig(out=str(tmp_path), sets=("trajectory",), algorithms=("htl",),
                           settings=("mid",), trajectory_budget_s=0.3, quick=True)
    calls: list = []
    real = runner.measure

    def flaky(*a, **k):
        calls.append(1)
        if len(calls) == 150:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(runner, "measure", flaky)
    with pytest.raises(KeyboardInterrupt):
        runner.run(cfg, show_progress=False)
    kept = storage.read_table(tmp_path, TRAJECTORY)
    assert len(kept) > 50
    monkeypatch.undo()
    runner.run(cfg, show_progress=False)
    df = storage.read_table(tmp_path, TRAJECTORY).sort_values("step")
    stride = round(1000 / df["rate_hz"].iloc[0])
    assert df["step"].tolist() == list(range(0, 8001, stride))
    merged = kept.merge(df, on=list(TRAJECTORY.key), suffixes=("", "_after"))
    assert len(merged) == len(kept) and (merged["latency_s"] == merged["latency_s_after"]).all()
    assert df["warm"].sum() == len(df) - 1  # only the first step is cold, resume included


_CHILD = """
import sys
from gfobench import runner
cfg = runner.RunConfig(out=sys.argv[1], sets=("paper", "random"), fingers=(3,), count=2,
                       algorithms=("htl", "socp-clarabel", "cvxpy-clarabel"), repeat=3,
                       settings=("mid",))
runner.run(cfg, show_progress=False)
"""


def test_a_killed_run_loses_nothing_and_resumes_without_duplicates(tmp_path):
    journal = tmp_path / ".results.journal.jsonl"
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, str(tmp_path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t_end = time.monotonic() + 60
        while time.monotonic() < t_end and proc.poll() is None:
            if journal.exists() and journal.read_text().count("\n") >= 6:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    lines = journal.read_text().splitlines() if journal.exists() else []
    journaled = {json.loads(x)["problem"] + "/" + json.loads(x)["algorithm"]
                 + "/" + str(json.loads(x)["repetition"]) for x in lines if x.endswith("}")}
    kept = storage.read_table(tmp_path, RESULTS)
    kept_ids = {f"{p}/{a}/{r}" for p, a, r in zip(kept["problem"], kept["algorithm"],
                                                kept["repetition"], strict=True)}
    assert len(kept) >= 6 and journaled <= kept_ids
    cfg = runner.RunConfig(out=str(tmp_path), sets=("paper", "random"), fingers=(3,),
                           count=2, algorithms=("htl", "socp-clarabel", "cvxpy-clarabel"),
                           repeat=3, settings=("mid",))
    summary = runner.run(cfg, show_progress=False)
    df = storage.read_table(tmp_path, RESULTS)
    assert summary.skipped == len(kept)
    assert len(df) == 4 * 3 * 3 and len(set(_keys(df))) == len(df)


# -- end to end: gfobench run, gfobench report ------------------------------------------
E2E = ["--sets", "paper", "random", "singular", "infeasible", "trajectory", "--fingers", "3",
       "--count", "1", "--repeat", "2", "--settings", "mid", "--algorithms", "liu-li", "htl",
       "gradient", "cvxpy-clarabel", "socp-clarabel", "--trajectory-budget", "0.2",
       "--no-progress"]


@pytest.fixture(scope="module")
def e2e(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", *E2E, "--quick", "--out", str(out)]) == 0
    return out


def test_run_writes_results_report_and_figures(e2e):
    df = storage.read_table(e2e, RESULTS)
    assert set(df["set"]) == {"paper", "random", "singular", "infeasible"}
    assert set(df["algorithm"]) == {"liu-li", "htl", "gradient", "cvxpy-clarabel",
                                    "socp-clarabel"}
    assert (df.groupby(list(RESULTS.key)).size() == 1).all()
    assert df.loc[df["set"] == "infeasible", "gap"].isna().all()
    e1 = df[(df["problem"] == "example1") & (df["algorithm"] == "liu-li")]
    assert e1["verified"].all()  # Example 1 is singular: liu-li solves it
    assert (df[(df["problem"] == "example1") & (df["algorithm"] == "htl")]["status"]
            == "singular").all()
    traj = storage.read_table(e2e, TRAJECTORY)
    assert set(traj["algorithm"]) == set(df["algorithm"])
    assert (traj["latency_s"] >= traj["kinematics_s"]).all()
    report = (e2e / "report.md").read_text()
    assert "## Table I" in report and "LMI (HTL max-det)" in report
    assert "### 3 fingers, setting `mid`" in report
    assert "## Singular set" in report and "## Infeasible set" in report
    pngs = sorted(p.name for p in e2e.glob("*.png"))
    assert len(pngs) >= 6
    for name in pngs:
        assert f"]({name})" in report
    meta = storage.read_metadata(e2e)[-1]
    for key in ("date", "command", "git_commit", "python", "cpu", "versions"):
        assert key in meta
    assert meta["versions"]["numpy"] == np.__version__


def test_report_rebuilt_from_stored_results_equals_the_original(e2e, capsys):
    before = (e2e / "report.md").read_text()
    pngs = {p.name: p.read_bytes() for p in e2e.glob("*.png")}
    for p in e2e.glob("*.png"):
        p.unlink()
    (e2e / "report.md").unlink()
    assert main(["report", str(e2e)]) == 0
    assert (e2e / "report.md").read_text() == before
    assert {p.name: p.read_bytes() for p in e2e.glob("*.png")} == pngs


@pytest.mark.parametrize("argv, message", [
    (["run", "--fingers", "7-x"], "--fingers"),
    (["run", "--fingers", "1-3"], "--fingers"),
    (["run", "--sets", "nope"], "unknown set"),
    (["run", "--algorithms", "nope"], "unknown algorithm"),
    (["run", "--settings", "ultra"], "unknown setting"),
    (["run", "--repeat", "0"], "--repeat"),
    (["report", "/nonexistent/dir"], "no such results directory"),
])
def test_bad_options_are_one_line_errors_with_exit_2(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_list_names_algorithms_sets_and_settings(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for word in ("liu-li", "bhm-liqin", "trajectory", "infeasible", "low", "mid", "high"):
        assert word in out


def test_normalized_sgm_among_a_subset_uses_its_best():
    from gfobench.metrics import normalized_sgm

    groups = {"fast-baseline": [1.0, 1.0], "maxdet-a": [2.0, 2.0], "maxdet-b": [4.0, 4.0]}
    out = normalized_sgm(groups, 0.0, among=["maxdet-a", "maxdet-b"])
    assert out == {"fast-baseline": 0.5, "maxdet-a": 1.0, "maxdet-b": 2.0}
    assert normalized_sgm(groups, 0.0)["fast-baseline"] == 1.0
