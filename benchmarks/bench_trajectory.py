"""One control step of a rolling trajectory: rebuild the grasp (kinematics) and solve it
warm-started from the previous step's forces, for the paper's 3-finger run and a 6-finger
hand.  The target is one step inside a 1 ms control cycle; no timing assertion here: the
numbers go to ``--benchmark-json``."""

from __future__ import annotations

import numpy as np
import pytest

from gfobench import algorithms
from gfobench.problems.trajectory import Trajectory

TOL = 1e-6  # the "mid" setting
SIX = np.array([(0.3 * (-1) ** i, v) for i, v in enumerate(
    (0.0, 1.2, 2.0, 3.3, 4.1, 5.3))])  # six fingers alternating above and below the equator


def _trajectory(fingers: int) -> Trajectory:
    return Trajectory() if fingers == 3 else Trajectory(start=SIX, mass=1.2)


@pytest.mark.parametrize("fingers", [3, 6])
@pytest.mark.parametrize("name", ["liu-li", "htl", "bhm-liqin", "maxdet-kkt"])
def test_trajectory_step(benchmark, name, fingers):
    traj = _trajectory(fingers)
    solver = algorithms.get(name)
    x_prev = solver.solve(traj.problem(0), tol=TOL).x  # the first step: initial point
    steps = iter(range(1, len(traj)))
    state = {"x": x_prev}

    def step():
        p = traj.problem(next(steps))  # kinematics: G, x0, V of the new contacts
        r = solver.solve(p, start=state["x"], tol=TOL)
        state["x"] = r.x if r.x is not None else state["x"]
        return r

    r = benchmark.pedantic(step, rounds=200, iterations=1, warmup_rounds=5)
    benchmark.extra_info.update(status=r.status, iterations=r.iterations, fingers=fingers)
    assert r.status == "optimal"  # a correctness check of the last step, not a timing one
