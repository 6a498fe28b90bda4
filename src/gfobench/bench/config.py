"""What a run measures: the grid's configuration (stored in the run metadata)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from gfobench.bench.settings import DEFAULT_SETTINGS, Setting
from gfobench.bench.settings import effective as effective_setting

GRID_SETS: tuple[str, ...] = ("paper", "random", "singular", "infeasible", "scaling",
                               "near-singular")
ALL_SETS: tuple[str, ...] = GRID_SETS + ("trajectory",)
#: algorithms whose per-iteration forces make the convergence plots (paper Figs. 7-8)
CONVERGENCE_ALGORITHMS: tuple[str, ...] = ("htl", "bhm-liqin", "maxdet-kkt")
USER_SET = "user"  # the set of the problems read from --problems files
#: the A/A control: the reference algorithm timed a second time under this suffix, its
#: ratio to itself the run's noise floor (bench/stats.py)
AA_SUFFIX = " (A/A)"
AA_REFERENCE = "htl"
LIQIN_REPEAT = 21  # Li-Qin's table: interleaved calls per median (bench/liqin.py)
PUBLIC_ROUNDS = 30  # the public calls' rounds (bench/public_calls.py)


def base_algorithm(name: str) -> str:
    """The registered algorithm behind a grid name (``htl (A/A)`` -> ``htl``)."""
    return name.removesuffix(AA_SUFFIX)


def is_aa(name: str) -> bool:
    return name.endswith(AA_SUFFIX)


def with_aa(algs: list[str]) -> list[str]:
    """``algs`` with the A/A copy of the reference (``htl``, else the first) right after it."""
    if not algs or any(is_aa(a) for a in algs):
        return list(algs)
    ref = AA_REFERENCE if AA_REFERENCE in algs else algs[0]
    i = algs.index(ref)
    return [*algs[:i + 1], ref + AA_SUFFIX, *algs[i + 1:]]


@dataclass(frozen=True)
class RunConfig:
    """Everything that decides what a run measures (stored in the run metadata)."""

    sets: tuple[str, ...] = ALL_SETS
    algorithms: tuple[str, ...] = ()  # empty: every registered algorithm
    fingers: tuple[int, ...] = (2, 3, 4, 5, 6)
    count: int = 10  # problems per set and number of fingers
    scaling_count: int = 2  # scaling set: grasps per number of contacts
    near_singular_count: int = 2  # near-singular set: singular grasps, each at every distance
    repeat: int = 5
    settings: tuple[str, ...] = DEFAULT_SETTINGS
    seed: int = 0
    out: str = "results"
    rerun: bool = False
    warmup: int = 1
    #: trajectory experiment: Table I's control period [s] (the paper's 70 ms loop; the
    #: 1 kHz loop is always run beside it) and the wall-time cap of one pass [s]
    control_period_s: float = 0.070
    trajectory_cap_s: float = 8.0
    time_limit_cap: float | None = None  # caps every setting's time limit (--quick)
    liqin_repeat: int = LIQIN_REPEAT
    public_rounds: int = PUBLIC_ROUNDS
    quick: bool = False
    #: the user's problem files or directories of them (``--problems``): the set "user"
    problems: tuple[str, ...] = ()
    #: the grid on dask.distributed (``gfobench.bench.workers.distributed``): a LocalCluster of
    #: this many single-threaded worker processes, or the cluster at ``scheduler``; 0 and
    #: None: serial, in this process.  Not part of the run key (a run resumes with others)
    workers: int = 0
    scheduler: str | None = None
    #: a distributed task holds at least this many (estimated) seconds of solves
    chunk_s: float = 0.5
    #: the serial grid's solves in this process (debugging), not in a worker process per
    #: algorithm under a hard limit (``gfobench.bench.workers.isolation``); not in the run key
    in_process: bool = False

    @property
    def distributed(self) -> bool:
        return bool(self.workers) or self.scheduler is not None

    def setting(self, name: str) -> Setting:
        """The tolerance setting as this run uses it."""
        return effective_setting(name, self.time_limit_cap)

    def to_dict(self) -> dict:
        return asdict(self)
