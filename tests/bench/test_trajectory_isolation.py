"""The trajectory experiment in worker processes: a step that hangs or kills its worker is
a ``time_limit`` / ``crashed`` row, the pass goes on (or stops at its cap) and an isolated
pass measures what an in-process pass does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfobench import algorithms
from gfobench.algorithms import alarm
from gfobench.bench.config import RunConfig
from gfobench.bench.measure import ReferenceCache
from gfobench.bench.store import storage
from gfobench.bench.store.schema import TRAJECTORY
from gfobench.bench.trajectory import Pass, TrajectoryPlan, in_process, run_pass
from gfobench.bench.workers.isolation import HardLimits, Isolation
from gfobench.problems.trajectory import Trajectory
from oracles import hang_solver

LIMITS = HardLimits(floor_s=0.5, factor=1.0, setup_s=2.0, stop_late=False)  # the parent's kill
ROOMY = HardLimits(floor_s=30.0, factor=5.0, setup_s=120.0)  # no kill on a loaded machine
PERIOD = 0.1  # s: a short trajectory (0.3 s: 4 steps)


@pytest.fixture
def test_solvers(monkeypatch):
    monkeypatch.setitem(algorithms._REGISTRY, "hang", "oracles.hang_solver:HangSolver")
    monkeypatch.setitem(algorithms._REGISTRY, "crash", "oracles.hang_solver:CrashSolver")
    monkeypatch.setitem(algorithms._REGISTRY, "late-hang", "oracles.hang_solver:LateHangSolver")


def _plan(tmp_path, cap_s: float) -> TrajectoryPlan:
    setting = RunConfig().setting("mid")
    plan = TrajectoryPlan(setting, storage.Table(tmp_path, TRAJECTORY), [], cap_s)
    plan.trajectories[PERIOD] = Trajectory(rate=1.0 / PERIOD, duration=0.3)
    return plan


def _rows(plan: TrajectoryPlan, tmp_path) -> list[dict]:
    plan.table.close()
    df = storage.read_table(tmp_path, TRAJECTORY)
    return df.sort_values(["algorithm", "mode", "step"]).to_dict("records")


def _faulty_pass(tmp_path, name: str, mode: str, cap_s: float):
    """One pass of the test solver ``name`` in its worker: (rows measured, pass, rows, plan)."""
    plan = _plan(tmp_path, cap_s)
    p = Pass(name, PERIOD, mode)
    with Isolation(hang_solver.factory, LIMITS) as iso:
        count = run_pass(plan, p, iso.steps, ReferenceCache())
    return count, p, _rows(plan, tmp_path), plan


def test_a_hung_step_is_killed_recorded_and_the_pass_stops_at_its_cap(tmp_path, test_solvers):
    count, p, rows, _ = _faulty_pass(tmp_path, "hang", "warm", cap_s=0.01)
    assert count == 1 and not p.done and len(rows) == 1
    assert rows[0]["status"] == "time_limit" and rows[0]["step"] == 0
    assert len(rows[0]["x"]) == 0 and math.isinf(rows[0]["objective"])


@pytest.mark.skipif(not alarm.AVAILABLE, reason="no interval timer")
def test_a_late_step_is_stopped_by_the_alarm_and_the_pass_goes_on(tmp_path, test_solvers):
    """T = 1 s: the worker's alarm ends a step still running at 1.2 T + 5 ms, long before
    the parent's hard limit (30 s; the pass's warm-up step, the oracle's first real call,
    returns); each step is a time_limit row, its worker gone, not killed."""
    plan = _plan(tmp_path, cap_s=600.0)
    p = Pass("late-hang", PERIOD, "cold")
    with Isolation(hang_solver.factory, ROOMY) as iso:
        count = run_pass(plan, p, iso.steps, ReferenceCache())
        restarts = iso.workers["late-hang"].restarts if "late-hang" in iso.workers else -1
    rows = _rows(plan, tmp_path)
    n = len(plan.trajectory(PERIOD))
    assert count == n and p.done and [r["step"] for r in rows] == list(range(n))
    assert {r["status"] for r in rows} == {"time_limit"} and restarts == 0  # died, not killed
    assert all(r["solve_s"] == pytest.approx(1.205) for r in rows)  # the alarm's time


def test_a_dead_worker_is_a_crashed_step_and_the_pass_goes_on(tmp_path, test_solvers):
    count, p, rows, plan = _faulty_pass(tmp_path, "crash", "cold", cap_s=600.0)
    n = len(plan.trajectory(PERIOD))
    assert count == n and p.done and [r["step"] for r in rows] == list(range(n))
    assert {r["status"] for r in rows} == {"crashed"}


def test_an_isolated_pass_measures_what_an_in_process_pass_does(tmp_path):
    out = {}
    for where in ("iso", "local"):
        plan = _plan(tmp_path / where, cap_s=600.0)
        p = Pass("htl", PERIOD, "warm")
        if where == "iso":
            with Isolation(limits=ROOMY) as iso:
                run_pass(plan, p, iso.steps, ReferenceCache())
        else:
            run_pass(plan, p, in_process({"htl": algorithms.get("htl")}), ReferenceCache())
        assert p.done
        out[where] = _rows(plan, tmp_path / where)
    a, b = out["iso"], out["local"]
    assert [r["status"] for r in a] == [r["status"] for r in b] == ["optimal"] * len(a)
    assert all(r["verified"] for r in a) and all(r["warm"] for r in a[1:])
    np.testing.assert_allclose([r["objective"] for r in a], [r["objective"] for r in b],
                               rtol=1e-9)


def test_a_pass_cut_at_its_cap_resumes_in_the_same_worker(tmp_path):
    """The cap stops a pass mid-way ("stop" to the worker, which stays up); the resumed
    pass runs in the same worker, warm from the stored x, and completes."""
    plan = _plan(tmp_path, cap_s=0.0)
    p = Pass("htl", PERIOD, "warm")
    with Isolation(limits=ROOMY) as iso:
        assert run_pass(plan, p, iso.steps, ReferenceCache()) == 1 and not p.done
        assert "htl" in iso.workers
        pid = iso.workers["htl"].process.pid
        rows = list(plan.table.rows())
        p.resume_at, p.x_prev = 1, np.asarray(rows[-1]["x"], float)
        plan.cap_s = 600.0
        assert run_pass(plan, p, iso.steps, ReferenceCache()) == len(plan.trajectory(PERIOD)) - 1
        assert p.done and iso.workers["htl"].process.pid == pid
        assert iso.workers["htl"].restarts == 0
    rows = _rows(plan, tmp_path)
    assert [r["step"] for r in rows] == list(range(len(rows)))
    assert {r["status"] for r in rows} == {"optimal"} and rows[1]["warm"]


def test_a_run_starts_each_algorithms_worker_once(tmp_path, monkeypatch):
    """Every algorithm in one worker for the whole run: the interleaved grid, then the
    interleaved trajectory passes; and one twin for the public calls' two-process
    ceiling (bench/public_calls.py)."""
    from collections import Counter

    from gfobench.algorithms.worker import process as worker
    from gfobench.bench import trajectory
    from gfobench.bench.orchestrate import run

    starts: Counter[str] = Counter()
    real_start = worker.WorkerProcess.start

    def counted(self):
        starts[self.name] += 1
        real_start(self)

    monkeypatch.setattr(worker.WorkerProcess, "start", counted)
    monkeypatch.setattr(trajectory, "REALTIME_PERIOD_S", 0.05)  # a short 1 kHz stand-in
    algs = ("htl", "maxdet-kkt")
    cfg = RunConfig(out=str(tmp_path), sets=("random", "trajectory"), fingers=(3,), count=1,
                    algorithms=algs, repeat=1, settings=("mid",), trajectory_cap_s=0.3,
                    quick=True)
    summary = run(cfg)
    assert starts == Counter({**{a: 1 for a in algs}, "twin": 1})
    assert summary.rows > 0 and summary.trajectory_rows > 0
    steps = storage.read_table(tmp_path, TRAJECTORY)
    assert set(steps["algorithm"]) == set(algs)
    assert set(steps["status"]) <= {"optimal", "singular"}  # htl: the trajectory's last second
    solved = steps[steps["status"] == "optimal"]
    assert not solved["verified"].eq(False).any()
