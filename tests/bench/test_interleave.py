"""The comparison machinery itself (not the machine): the rotation of the interleaved grid
and trajectory, the A/A control against a drift injected by a controllable clock, and the
bootstrap interval's coverage."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

from gfobench.bench import calibration
from gfobench.bench import trajectory as traj_mod
from gfobench.bench.calibration import allowed_cpus, pinned, released
from gfobench.bench.config import AA_SUFFIX, base_algorithm, with_aa
from gfobench.bench.grid import Case, grid_rounds, grid_tasks
from gfobench.bench.settings import SETTINGS
from gfobench.bench.stats import (
    FASTER,
    SLOWER,
    TIE,
    Ratio,
    paired_ratio,
    ratio_text,
    rotation,
    turn_order,
)
from gfobench.bench.trajectory import Pass, StepOut
from gfobench.problems.generators import generate

ALGS = ["htl", "htl" + AA_SUFFIX, "liu-li", "maxdet-kkt"]


def _cases(n: int) -> list[Case]:
    return [Case("random", f"p{i}", p, 0) for i, p in
            enumerate(generate("random", n, 0, fingers=(3,)))]


def test_rotation_puts_every_item_in_every_position():
    items = list("ABCDE")
    seen = Counter((x, rotation(items, k).index(x)) for k in range(len(items)) for x in items)
    assert set(seen.values()) == {1} and len(seen) == len(items) ** 2
    assert rotation(list("ABC"), 1) == list("BCA") and rotation(list("ABC"), 5) == list("CAB")


def test_turn_order_balances_positions_and_changes_neighbours():
    items = list("ABCDE")
    n = len(items)
    for block in range(20):
        orders = [turn_order(items, block * n + i) for i in range(n)]
        assert all(sorted(o) == items for o in orders)
        seen = Counter((x, o.index(x)) for o in orders for x in items)
        assert set(seen.values()) == {1}  # every item in every position once per block
    assert turn_order(items, 7) == turn_order(items, 7)  # seeded: reproducible
    assert turn_order(items, 7, seed=1) != turn_order(items, 7, seed=2) or \
        turn_order(items, 8, seed=1) != turn_order(items, 8, seed=2)
    after_a = Counter(o[(o.index("A") + 1) % n] for o in (turn_order(items, k)
                                                          for k in range(100 * n)))
    assert len(after_a) == n - 1  # A's successor varies (a plain rotation: always one)
    assert max(after_a.values()) < 0.5 * sum(after_a.values())
    before = sum(o.index("A") < o.index("B") for o in (turn_order(items, k)
                                                        for k in range(100 * n)))
    assert 0.35 < before / (100 * n) < 0.65  # A before B about half the time


def test_turn_order_changes_neighbours_from_round_to_round():
    """Within a block too (a block's shuffle, rotated, kept each item's successor)."""
    items = list("ABCDEFGH")
    n, changed = len(items), 0
    for k in range(1, 50 * n):
        prev, cur = turn_order(items, k - 1), turn_order(items, k)
        succ = {x: prev[prev.index(x) + 1] for x in prev[:-1]}
        changed += sum(succ.get(x) != cur[i + 1] for i, x in enumerate(cur[:-1]))
    assert changed > 0.7 * (50 * n - 1) * (n - 1)  # random: 1 - 1/(n-1) ~ 86 %


@pytest.mark.parametrize("n", [2, 3, 4])
def test_turn_order_covers_every_order_about_uniformly(n):
    items = list("ABCD")[:n]
    rounds = 600 * math.factorial(n)
    seen = Counter(tuple(turn_order(items, k)) for k in range(rounds))
    assert len(seen) == math.factorial(n)  # every order occurs
    expected = rounds / math.factorial(n)
    assert all(abs(c - expected) < 6 * math.sqrt(expected) for c in seen.values())


def _neighbour_aa(orders: list[list[str]], rng: np.random.Generator) -> Ratio:
    """The A/A ratio when a solve is 10 % faster right after one of its own algorithm
    (a neighbour-dependent cost: warm caches of the shared code)."""
    logs: dict[str, list[float]] = {"htl": [], "htl (A/A)": []}
    for order in orders:
        prev = None
        for a in order:
            warm = 0.9 if prev is not None and base_algorithm(prev) == base_algorithm(a) else 1
            if a in logs:
                logs[a].append(1e-3 * warm * float(np.exp(rng.normal(0.0, 0.02))))
            prev = a
    return paired_ratio(logs["htl (A/A)"], logs["htl"])


def test_a_neighbour_dependent_cost_does_not_bias_the_aa_ratio():
    algs = with_aa(["liu-li", "htl", "bhm", "maxdet-kkt", "gradient", "qp-osqp"])
    rounds = 400
    rotated = _neighbour_aa([rotation(algs, k) for k in range(rounds)],
                            np.random.default_rng(3))
    assert rotated.verdict() == FASTER  # the A/A copy always follows htl: biased
    shuffled = _neighbour_aa([turn_order(algs, k) for k in range(rounds)],
                             np.random.default_rng(3))
    assert shuffled.verdict() == TIE and abs(math.log(shuffled.value)) < 0.01


def test_grid_rounds_interleave_and_balance_positions():
    cases = _cases(len(ALGS))
    rounds = grid_rounds(cases, ALGS, [SETTINGS["mid"]], 2, set(), warmup=1)
    assert len(rounds) == 2 * len(cases)
    positions = Counter()
    for *_, turn in rounds:
        assert sorted(a for a, _ in turn) == sorted(ALGS)  # every algorithm in every round
        positions.update((a, i) for i, (a, _) in enumerate(turn))
    # each algorithm at each position equally often over the grid
    assert set(positions.values()) == {2 * len(cases) // len(ALGS)}
    # the warm-up belongs to an algorithm's first round on a problem only
    warm = Counter((c.name, a) for _, c, _, turn in rounds for a, w in turn if w)
    assert set(warm.values()) == {1} and len(warm) == len(cases) * len(ALGS)
    # and the rows are the grid's: the same keys as the algorithm-major tasks
    keys = {(c.name, a, r) for _, c, r, turn in rounds for a, _ in turn}
    tasks = grid_tasks(cases, ALGS, [SETTINGS["mid"]], 2, set())
    assert keys == {(c.name, a, r) for a, _, c, reps in tasks for r in reps}


def test_grid_rounds_skip_stored_rows():
    cases = _cases(2)
    done = {(cases[0].name, "random", "htl", "mid", 0)}
    rounds = grid_rounds(cases, ALGS, [SETTINGS["mid"]], 2, done, warmup=1)
    first = [t for _, c, r, t in rounds if c.name == cases[0].name and r == 0][0]
    assert "htl" not in [a for a, _ in first]
    second = [t for _, c, r, t in rounds if c.name == cases[0].name and r == 1][0]
    assert dict(second)["htl"] == 1  # its warm-up moves to its first round still to run


def test_with_aa_adds_the_reference_once():
    assert with_aa(["liu-li", "htl", "bhm"]) == ["liu-li", "htl", "htl (A/A)", "bhm"]
    assert with_aa(["bhm"]) == ["bhm", "bhm (A/A)"]
    assert with_aa(with_aa(["htl"])) == ["htl", "htl (A/A)"]
    assert base_algorithm("htl (A/A)") == "htl" and base_algorithm("htl") == "htl"


class Clock:
    """A controllable clock: a solve of ``work`` seconds takes work x the machine's slowdown
    at the time it starts (a drift injected over a window of the run)."""

    def __init__(self, window: tuple[float, float], factor: float, seed: int = 1) -> None:
        self.now, self.window, self.factor = 0.0, window, factor
        self.rng = np.random.default_rng(seed)

    def solve(self, work: float) -> float:
        slow = self.factor if self.window[0] <= self.now < self.window[1] else 1.0
        dt = work * slow * float(np.exp(self.rng.normal(0.0, 0.03)))
        self.now += dt
        return dt


def _aa_ratio(order: list[tuple[str, str, int]], work: dict[str, float], clock: Clock,
              reps: int) -> Ratio:
    times: dict[tuple[str, str], list[float]] = {}
    for a, p, _ in order:
        times.setdefault((a, p), []).append(clock.solve(work[p]))
    probs = sorted(work)
    med = {a: [np.median(times[(a, p)]) for p in probs] for a in ("htl", "htl (A/A)")}
    return paired_ratio(med["htl (A/A)"], med["htl"])


def test_a_slowdown_in_one_pass_moves_an_interleaved_aa_ratio_less():
    algs, reps = ["htl", "htl (A/A)"], 5
    cases = _cases(30)
    rng = np.random.default_rng(0)
    work = {c.name: float(rng.uniform(1e-4, 1e-3)) for c in cases}
    total = reps * 2 * sum(work.values())
    window = (0.5 * total, 2 * total)  # the machine slows by 30 % half-way through
    sequential = [(a, c.name, r) for a, _, c, rr in
                  grid_tasks(cases, algs, [SETTINGS["mid"]], reps, set()) for r in rr]
    interleaved = [(a, c.name, r) for _, c, r, turn in
                   grid_rounds(cases, algs, [SETTINGS["mid"]], reps, set(), 0) for a, _ in turn]
    assert sorted(sequential) == sorted(interleaved)
    seq = _aa_ratio(sequential, work, Clock(window, 1.3), reps)
    inter = _aa_ratio(interleaved, work, Clock(window, 1.3), reps)
    assert abs(np.log(inter.value)) < abs(np.log(seq.value))
    assert seq.verdict() == SLOWER  # the sequential A/A "finds" a difference ...
    assert inter.verdict() == TIE  # ... the interleaved one does not
    assert inter.lo <= 1.0 <= inter.hi


@pytest.mark.parametrize("true", [1.0, 0.8])
def test_bootstrap_interval_covers_the_true_ratio_at_the_stated_rate(true):
    rng = np.random.default_rng(7)
    trials, n, covered = 200, 60, 0
    for i in range(trials):
        b = rng.uniform(1e-4, 1e-2, n)
        a = true * b * np.exp(rng.normal(0.0, 0.1, n))  # median of a / b is ``true``
        r = paired_ratio(a, b, resamples=400, seed=i)
        covered += r.lo <= true <= r.hi
    assert 0.89 <= covered / trials <= 0.99  # 95 % stated (binomial sd ~1.5 %)


def test_verdicts_read_the_interval_against_the_band():
    assert Ratio(0.8, 0.75, 0.85, 50).verdict() == FASTER
    assert Ratio(1.3, 1.2, 1.4, 50).verdict() == SLOWER
    assert Ratio(1.0, 0.9, 1.1, 50).verdict() == TIE
    assert Ratio(1.04, 1.02, 1.06, 50).verdict(band=1.07) == TIE  # inside the A/A band
    assert Ratio(1.04, 1.02, 1.06, 50).verdict(band=1.01) == SLOWER
    one = paired_ratio([9.0], [1e-4])  # a pass cut after one (compiling) step
    assert one.n == 1 and one.lo == one.hi and one.verdict() == TIE  # no interval, no verdict
    assert paired_ratio([2.0] * 5, [1.0] * 5).verdict() == SLOWER
    assert ratio_text(one).endswith("1 pair: no verdict")
    assert ratio_text(paired_ratio([2.0] * 5, [1.0] * 5)).endswith(", slower")
    with pytest.raises(ValueError, match="same length"):
        paired_ratio([1.0, 2.0], [1.0])


def test_trajectory_passes_are_interleaved_in_rotated_order(monkeypatch, tmp_path):
    calls: list[str] = []

    def steps(name, setting, traj, mode, start, x_prev):
        for k in range(start, 6):
            calls.append(name)
            yield StepOut(k, False, 0.0, 1e-4, None)

    class Plan:
        setting, cap_s = SETTINGS["mid"], 100.0

        class table:
            @staticmethod
            def flush():
                pass

        @staticmethod
        def trajectory(period):
            return range(6)

    monkeypatch.setattr(traj_mod, "_record", lambda *a: None)
    passes = [Pass(a, 0.07, "warm") for a in "ABC"]
    bar: Counter = Counter()
    n = traj_mod.run_passes(Plan, passes, steps, None,  # type: ignore[arg-type]
                            progress=lambda label, k: bar.update({label: k}))
    assert n == 18 and all(p.done for p in passes) and sum(bar.values()) == 18
    rounds = [calls[i:i + 3] for i in range(0, 18, 3)]
    assert rounds == [turn_order(list("ABC"), k) for k in range(6)]
    for block in (rounds[:3], rounds[3:]):  # each pass in each position once per block
        assert {(x, r.index(x)) for r in block for x in "ABC"} == {
            (x, i) for x in "ABC" for i in range(3)}
    Plan.cap_s = 0.0  # every pass cut after its first counted step: the bar still ends full
    bar.clear()
    cut = [Pass(a, 0.07, "warm") for a in "AB"]
    n = traj_mod.run_passes(Plan, cut, steps, None,  # type: ignore[arg-type]
                            progress=lambda label, k: bar.update({label: k}))
    assert n < 12 and not any(p.done for p in cut) and sum(bar.values()) == 12
    assert all(label.endswith("(cut)") for label in bar)


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity") or len(allowed_cpus()) < 2,
                    reason="needs CPU affinity and two CPUs")
def test_pinned_puts_this_process_and_its_children_on_one_cpu():
    before, was = allowed_cpus(), calibration._WORKERS_CPU[0]
    child = [sys.executable, "-c", "import os; print(sorted(os.sched_getaffinity(0)))"]
    with pinned(look_s=0.05) as cpu:
        assert cpu in before and allowed_cpus() == [cpu]
        out = subprocess.run(child, capture_output=True, text=True, check=True).stdout
        assert out.strip() == f"[{cpu}]"  # a worker started inside inherits the one CPU
    assert allowed_cpus() == before  # restored
    assert calibration.probe()["workers_cpu"] == cpu  # the workers stay: recorded
    calibration._WORKERS_CPU[0] = was
    busy = calibration._busy(before, 0.05)
    assert set(busy) <= set(before) and all(-1e-9 <= v <= 1 + 1e-9 for v in busy.values())


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity") or len(allowed_cpus()) < 2,
                    reason="needs CPU affinity and two CPUs")
def test_released_gives_the_public_calls_every_cpu_inside_a_pinned_run():
    before, was = allowed_cpus(), calibration._WORKERS_CPU[0]
    with released():  # outside a pinned run: nothing changes
        assert allowed_cpus() == before
    with pinned(look_s=0.05) as cpu:
        with released():
            assert allowed_cpus() == before  # solve_batch(parallel=True) gets every core
        assert allowed_cpus() == [cpu]  # ... and the run is pinned again after
    assert allowed_cpus() == before
    calibration._WORKERS_CPU[0] = was


def test_a_distributed_chunk_times_each_problem_interleaved():
    """chunks.interleaved_rows (the dask workers' order): per setting and repetition every
    algorithm once, a fresh order per round, each algorithm's warm-up before its first
    repetition only, and every job's repetitions timed (the rows the serial grid makes)."""
    from gfobench.bench.workers.chunks import Job, case_groups, interleaved_rows

    algs = ["a", "b", "c", "d"]
    settings = [SETTINGS["mid"], SETTINGS["low"]]
    jobs = [Job(0, a, s, tuple(range(12))) for s in settings for a in algs]
    jobs += [Job(1, a, settings[0], (0, 1)) for a in algs]
    assert case_groups(jobs) == [list(range(8)), list(range(8, 12))]
    calls = []

    def rows(task, warmup):
        calls.append((task[0], task[1].name, tuple(task[3]), warmup))
        yield {"algorithm": task[0], "rep": task[3][0]}

    case = _cases(1)[0]
    out = list(interleaved_rows(rows, case, jobs[:8], warmup=2))
    assert len(out) == 8 * 12 == len(calls)
    for s in settings:
        mine = [c for c in calls if c[1] == s.name]
        rounds = [mine[4 * i:4 * i + 4] for i in range(12)]
        for i, rnd in enumerate(rounds):  # each round: every algorithm at repetition i
            assert sorted(c[0] for c in rnd) == algs and {c[2] for c in rnd} == {(i,)}
        orders = {tuple(c[0] for c in rnd) for rnd in rounds}
        assert len(orders) > 3  # not one fixed order, not a plain rotation
        warm = Counter(c[0] for c in mine if c[3] == 2)
        assert warm == Counter(algs) and all(c[3] == 0 for c in mine if c[2] != (0,))
