"""OUT/README.md and the public-calls section are rendered from stored metadata alone, and
the public calls' interleaving puts no call always after another."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np

from gfobench.bench import public_calls
from gfobench.report import provenance
from gfobench.report.public_calls import public_calls_section

RATIO = [1.5, 1.4, 1.6]


def _tables() -> dict:
    solve = {"gfobench.solve": 40.0, "Solver.solve": 39.0, "kernel": 25.0,
             "kernel (A/A)": 25.5, "cvxpy-clarabel": 8000.0, "A/A": [1.01, 0.98, 1.03],
             "wall / kernel": RATIO, "cvxpy / gfobench.solve": [200.0, 190.0, 210.0],
             "newton steps (median)": 7}
    solve["back-to-back"] = {**solve, "gfobench.solve": 30.0, "kernel": 20.0,
                             "wall / kernel": [1.25, 1.2, 1.3],
                             "cvxpy / gfobench.solve": [260.0, 250.0, 270.0]}
    step = {"step median": 16.0, "step p99": 40.0, "kernel median": 11.0,
            "wall / kernel": RATIO, "newton steps (median)": 0.0,
            "cvxpy solve / step median": 500.0, "cvxpy solve / step p99": 200.0}
    batch = {"per grasp, kernel us": 30.0, "per grasp, solve_batch us": 33.0,
             "per grasp, parallel us": 20.0, "solve_batch / kernel": [1.1, 1.0, 1.2],
             "parallel speed-up": [1.65, 1.6, 1.7], "threads": 2,
             "two-process ceiling": [1.8, 1.7, 1.9], "parallel / ceiling": [0.92, 0.9, 0.95]}
    return {"3 PCWF solve": solve, "6 SFCE solve": solve, "3 PCWF step": step,
            "6 SFCE step": step, "batch 1000 x 3": batch}


def test_the_provenance_names_every_command_and_commit(tmp_path):
    (tmp_path / "metadata.json").write_text(json.dumps({"runs": [
        {"command": "gfobench run --out X", "git_commit": "abcdef1234567", "date": "d",
         "finished": True, "elapsed_s": 1200.0, "cpu": "cpu", "cpu_count": 2,
         "python": "3.11", "rows": 10, "trajectory_rows": 20}]}))
    (tmp_path / "fuzz-7").mkdir()
    (tmp_path / "fuzz-7" / "run.json").write_text(json.dumps(
        {"command": "scripts/fuzz.py -n 7", "git_commit": "1234567890ab", "rows": 7,
         "elapsed_s": 60.0, "algorithms": ["maxdet-kkt"]}))
    (tmp_path / "public_calls.json").write_text(json.dumps(
        {"rounds": 5, "tol": 1e-6, "tables": _tables()}))
    (tmp_path / "timings.json").write_text(json.dumps({"timings": [
        {"what": "CI", "command": "bash .ci/run", "git_commit": "fedcba987654",
         "seconds": 600.0}]}))
    text = provenance.render(tmp_path)
    for want in ("gfobench run --out X", "abcdef1234", "20 min", "scripts/fuzz.py -n 7",
                 "1234567890", "bash .ci/run", "10.0 min", "1.50 [1.40, 1.60]",
                 "200 [190, 210]x faster", "1.65 [1.60, 1.70]x on 2 threads",
                 "| `gfobench.solve`, 3 PCWF (cold start, back-to-back) | 30.0 | 20.0 | 10.0 | "
                 "1.25 [1.20, 1.30] | 260 [250, 270]x faster |",
                 "| `gfobench.solve`, 6 SFCE (cold start, after other calls) | 40.0 | 25.0 |",
                 "two processes at once: 1.80 [1.70, 1.90]x", "ceiling 0.92 [0.90, 0.95]"):
        assert want in text, want
    assert provenance.render(tmp_path / "missing").startswith("# Where")  # nothing stored
    line = "- noise floor (A/A, `htl (A/A)` / `htl`, median [95 %]): grid 1 [0.99, 1.01]"
    assert line in provenance.render(tmp_path, line)  # the run's A/A, when given


def test_the_public_calls_section_reads_the_stored_tables(tmp_path):
    assert public_calls_section(tmp_path) == ""
    t = _tables()
    (tmp_path / "public_calls.json").write_text(json.dumps(
        {"rounds": 5, "tol": 1e-6, "tables": t}))
    text = public_calls_section(tmp_path)
    assert ("| 3 PCWF | after other calls | 40.0 | 39.0 | 25.0 | 15.0 | 1.50 [1.40, 1.60] | "
            "8.00 | 200 [190, 210] | 7 |") in text  # wall, reused, kernel, harness
    assert "| 6 SFCE | back-to-back | 30.0 | 39.0 | 20.0 | 10.0 | 1.25 [1.20, 1.30] |" in text
    assert "The solves twice" in text and "the faster of its two timings" in text
    for k in ("3 PCWF solve", "6 SFCE solve"):  # a run from before the back-to-back timing
        t[k].pop("back-to-back", None)
    (tmp_path / "public_calls.json").write_text(json.dumps({"rounds": 5, "tol": 1e-6,
                                                            "tables": t}))
    old = public_calls_section(tmp_path)
    assert "back-to-back |" not in old and "faster of its two timings" not in old
    assert "The solves twice" not in old and "as timed above" in old
    assert "(cold start, back-to-back)" not in provenance.render(tmp_path)
    assert "| 1.65 [1.60, 1.70] | 2 | 1.80 [1.70, 1.90] | 0.92 [0.90, 0.95] |" in text
    del t["batch 1000 x 3"]["two-process ceiling"]  # a run from before the ceiling
    (tmp_path / "public_calls.json").write_text(json.dumps({"rounds": 5, "tol": 1e-6,
                                                            "tables": t}))
    assert "| 1.65 [1.60, 1.70] | 2 | - | - |" in public_calls_section(tmp_path)


def test_the_interleaving_order_is_fresh_for_every_call():
    """No name always follows another (a fixed rotation would: the A/A bias)."""
    seen: list[str] = []
    calls = {n: [lambda n=n: seen.append(n)] * 3 for n in "abcd"}
    times = public_calls.interleaved(calls, rounds=40)
    seen = seen[4 * 3:]  # after the warm-up
    pairs = Counter(zip(seen[::4], seen[1::4], strict=True))
    assert all(times[n].shape == (40, 3) for n in "abcd")
    assert len({a for a, _ in pairs}) == 4 and len(pairs) >= 10  # every name leads


def test_back_to_back_times_each_call_on_all_its_inputs_in_a_row():
    """Every round runs one name's calls consecutively, the names in a fresh order."""
    seen: list[str] = []
    calls = {n: [lambda n=n: seen.append(n)] * 3 for n in "abcd"}
    times = public_calls.interleaved(calls, rounds=30, back_to_back=True)
    seen = seen[4 * 3:]
    rounds = [seen[i:i + 12] for i in range(0, len(seen), 12)]
    assert all(times[n].shape == (30, 3) for n in "abcd") and len(rounds) == 30
    for r in rounds:
        assert all(r[i] == r[i - i % 3] for i in range(12))  # runs of three
    assert len({"".join(r[::3]) for r in rounds}) >= 10  # the order changes


def test_the_ratio_interval_covers_its_median():
    rng = np.random.default_rng(0)
    a = rng.lognormal(0.0, 0.05, (30, 5)) * 2.0
    b = rng.lognormal(0.0, 0.05, (30, 5))
    mid, lo, hi = public_calls.ratio(a, b, rng)
    assert lo <= mid <= hi and 1.9 < mid < 2.1 and hi - lo < 0.2


def test_the_batch_table_measures_the_host_ceiling_with_a_twin_process():
    """``batch``'s two-process row runs the serial batch here and in a twin process at
    once: every figure it returns is a positive ratio, and the twin has ended (a hung twin
    would hold the run)."""
    import multiprocessing as mp

    res = public_calls.batch(2, np.random.default_rng(0))
    for key in ("parallel speed-up", "two-process ceiling", "parallel / ceiling"):
        mid, lo, hi = res[key]
        assert 0.0 < lo <= mid <= hi < 4.0, key
    assert res["per grasp, solve_batch us"] > 0.0
    assert not [p for p in mp.active_children() if p.name == "gfobench-twin" and p.is_alive()]


def test_a_lost_twin_reply_leaves_the_ceiling_out_and_keeps_the_rest(monkeypatch):
    """A twin reply that is not its time (its worker died or hung: ``Lost``) must not turn
    into a ceiling of 2 (this process's batch timed alone): the ceiling is left out, the
    batch's other figures stay."""
    from gfobench.algorithms.base import Status
    from gfobench.algorithms.worker.messages import Lost

    real, calls = public_calls.WorkerProcess.receive, []

    def receive(self, limit_s, time_limit):
        reply = real(self, limit_s, time_limit)
        calls.append(reply)
        return reply if len(calls) == 1 else Lost(Status.CRASHED, "gone", 0.0)

    monkeypatch.setattr(public_calls.WorkerProcess, "receive", receive)
    res = public_calls.batch(2, np.random.default_rng(0))
    assert len(calls) > 1  # the warm-up's reply, then the timed ones
    assert "two-process ceiling" not in res and "parallel / ceiling" not in res
    assert res["parallel speed-up"][0] > 0.0 and res["per grasp, solve_batch us"] > 0.0
