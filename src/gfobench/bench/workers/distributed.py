"""The grid on dask.distributed: ``gfobench run --workers N`` (a ``LocalCluster`` of N
single-threaded worker processes) or ``--scheduler ADDRESS`` (an existing cluster).
The client (this process) builds the grid's cases and keys as the serial run does, skips
the rows the table holds, probes the algorithms' costs and cuts the jobs into chunks
(``gfobench.bench.workers.chunks``: the rule is there), submits them and adds the rows of every
finished chunk to the same journaled table (``Table.add``) as they come back
(``as_completed``): same resume key, same journal, same parquet snapshot.  A run killed at
any point loses at most the chunks in flight and resumes, with any number of workers or
serially, without a row lost or duplicated; a worker that dies has its chunk run again
elsewhere by dask.

A worker draws each problem again from (seed, set, index), keeps per thread a solver per
algorithm and a reference cache, and times a problem's jobs as the serial grid does (in
rounds, a fresh algorithm order each: ``chunks.interleaved_rows``), BLAS single-threaded.
Each row records the worker's hostname (``host``) and the threads of every worker on that
host when the chunk was submitted (``host_workers``); the run metadata records each host's
cores (``hosts``), so the report can tell oversubscribed timings.  dask is imported only
here, only for a distributed run (``pip install "gfobench[dask]"``)."""

from __future__ import annotations

import itertools
import logging
import os
import socket
import threading
import time
import uuid
from collections import Counter, OrderedDict
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from gfobench.algorithms.base import Solver
from gfobench.algorithms.worker.process import can_isolate, thread_env
from gfobench.bench.config import RunConfig
from gfobench.bench.grid import (
    Case,
    Progress,
    RunSummary,
    isolated_rows,
    pending_tasks,
    task_rows,
)
from gfobench.bench.measure import ReferenceCache
from gfobench.bench.store import storage
from gfobench.bench.store.metadata import update_last_run
from gfobench.bench.workers.chunks import (
    CaseRef,
    Chunk,
    Planner,
    case_groups,
    case_refs,
    draw,
    interleaved_rows,
    probe,
)
from gfobench.bench.workers.isolation import Isolation, isolation_setup
from gfobench.errors import GfobenchError
from gfobench.threads import limit_threads
from gfobench.version import __version__

MISSING = ('--workers and --scheduler need dask.distributed, which is not installed: '
           'pip install "gfobench[dask]"')
#: per thread, at most this many problems kept drawn, references kept computed
_MAX_CASES, _MAX_REFERENCES = 64, 10_000


def require() -> Any:
    """The ``distributed`` module, or a one-line GfobenchError saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise GfobenchError(MISSING) from None
    return distributed


# -- hosts ---------------------------------------------------------------------------------
def physical_cores() -> int:
    """Physical cores of this machine (``/proc/cpuinfo``, else psutil, else logical CPUs)."""
    try:
        cores, phys = set(), "0"
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "physical id":
                phys = value.strip()
            elif key.strip() == "core id":
                cores.add((phys, value.strip()))
        if cores:
            return len(cores)
    except OSError:
        pass
    try:
        import psutil

        return int(psutil.cpu_count(logical=False) or os.cpu_count() or 1)
    except ImportError:
        return os.cpu_count() or 1


def host_info() -> dict:
    """What the report needs about the host a worker runs on."""
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count() or 1
    return {"host": socket.gethostname(), "physical_cores": physical_cores(),
            "logical_cpus": os.cpu_count(), "usable_cpus": usable, "gfobench": __version__,
            "isolated": can_isolate()}


# -- the worker side -----------------------------------------------------------------------
class _WorkerState:
    """One thread's solvers, drawn problems and reference optima, kept across tasks, and
    a worker process per foreign algorithm (``Solver.foreign``) to solve in."""

    def __init__(self) -> None:
        self.setup = isolation_setup()
        self.solvers: dict[str, Solver] = {}
        self.isolations: dict[str, Isolation] = {}
        self.refs = ReferenceCache()
        self.cases: OrderedDict[CaseRef, Case] = OrderedDict()
        self.drawn = 0  # problems drawn since the references were last dropped

    def solver(self, name: str) -> Solver:
        s = self.solvers.get(name)
        if s is None:
            s = self.solvers[name] = self.setup.factory(name)
            limit_threads()  # after its libraries are loaded, so the limit reaches them
        return s

    def close(self) -> None:
        """End the children (they are daemonic: they also end with this process)."""
        for iso in self.isolations.values():
            iso.close()
        self.isolations.clear()

    def rows(self, task: tuple, warmup: int) -> Iterator[dict]:
        """A task's rows: a foreign algorithm's solves in its own child process (killed
        at the hard limit: a ``time_limit`` row), the others here (they poll deadlines)."""
        solver = self.solver(task[0])
        if solver.foreign and can_isolate():
            iso = self.isolations.get(task[0])
            if iso is None:
                iso = self.isolations[task[0]] = Isolation(self.setup.factory,
                                                           self.setup.limits)
            return isolated_rows(task, iso.results, self.refs, warmup)
        return task_rows(task, solver, self.refs, warmup)

    def case(self, ref: CaseRef) -> Case:
        c = self.cases.get(ref)
        if c is None:
            c = self.cases[ref] = draw(ref)
            self.drawn += 1
            if len(self.cases) > _MAX_CASES:
                self.cases.popitem(last=False)
            if self.drawn > _MAX_REFERENCES:
                self.refs, self.drawn = ReferenceCache(), 0
        else:
            self.cases.move_to_end(ref)
        return c


_local = threading.local()


def _state() -> _WorkerState:
    st = getattr(_local, "state", None)
    if st is None or st.setup is not isolation_setup():  # configure_isolation was called
        if st is not None:
            st.close()
        st = _local.state = _WorkerState()
    return st


def _worker_ip() -> str:
    try:
        from distributed import get_worker
        from distributed.comm import get_address_host

        return str(get_address_host(get_worker().address))
    except (ImportError, ValueError):
        return ""


def run_chunk(chunk: Chunk, warmup: int, host_workers: Mapping[str, int]) -> dict:
    """A dask task: a chunk's jobs, each problem's interleaved (chunks.interleaved_rows),
    no problem started after the deadline; the rows, the jobs done (a prefix), the time."""
    t0, st, rows, done = time.perf_counter(), _state(), [], 0
    n = int(host_workers.get(_worker_ip(), 1))
    for group in case_groups(chunk.jobs):
        if done and time.perf_counter() - t0 >= chunk.deadline_s:
            break
        case = st.case(chunk.cases[chunk.jobs[group[0]].case])
        for row in interleaved_rows(st.rows, case, [chunk.jobs[i] for i in group], warmup):
            row["host_workers"] = n
            rows.append(row)
        done += len(group)
    return {"rows": rows, "done": done, "elapsed_s": time.perf_counter() - t0}


# -- the client side -----------------------------------------------------------------------
def _workers_per_host(client: Any) -> dict[str, int]:
    """Host IP -> threads of every worker on it."""
    out: Counter = Counter()
    for w in client.scheduler_info(n_workers=-1)["workers"].values():
        out[w["host"]] += int(w.get("nthreads", 1))
    return dict(out)


class _Session:
    """A client on a new LocalCluster (``workers``) or on the cluster at ``scheduler``."""

    def __init__(self, config: RunConfig) -> None:
        self.config = config
        self.cluster: Any = None
        self.client: Any = None
        self.dask_config: Any = None  # the dask config set while the session lasts

    def __enter__(self) -> Any:
        dd = require()
        cfg = self.config
        try:
            if cfg.scheduler is not None:
                self.client = dd.Client(cfg.scheduler, timeout="20s")
            else:
                import dask

                # non-daemonic workers may start children; kept for the whole session, as
                # the nanny reads it again at every worker (re)start
                self.dask_config = dask.config.set({"distributed.worker.daemon": False})
                self.dask_config.__enter__()
                self.cluster = dd.LocalCluster(
                    n_workers=cfg.workers, threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=logging.ERROR, env=thread_env())
                self.client = dd.Client(self.cluster)
            self.client.wait_for_workers(1, timeout=120)
        except (OSError, TimeoutError, RuntimeError) as exc:
            self.__exit__()
            if cfg.scheduler is not None:
                raise GfobenchError(f"dask: cannot reach {cfg.scheduler} ({exc})") from None
            raise GfobenchError(f"dask: cannot start a LocalCluster of {cfg.workers} workers "
                                f"({exc}); from a script, run under "
                                "if __name__ == '__main__':") from None
        return self.client

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self.dask_config is not None:
            self.dask_config.__exit__(None, None, None)
            self.dask_config = None


def _hosts(client: Any) -> dict[str, dict]:
    info = client.run(host_info)
    hosts = {i["host"]: {k: v for k, v in i.items() if k != "host"} for i in info.values()}
    other = sorted({i["gfobench"] for i in info.values()} - {__version__})
    if other:
        raise GfobenchError(f"dask workers run gfobench {', '.join(other)}, this client "
                            f"{__version__}: install the same version on every worker")
    return hosts


def run_grid(config: RunConfig, table: storage.Table, cases: Sequence[Case],
             algs: Sequence[str], solvers: dict[str, Solver], refs: ReferenceCache, *,
             progress: Progress | None = None, summary: RunSummary | None = None
             ) -> RunSummary:
    """``grid.run_grid`` on dask: every missing row of the grid measured on the workers
    and added to ``table`` as its chunk finishes."""
    summary = summary or RunSummary()
    require()
    tasks = pending_tasks(config, table, cases, algs, summary)
    if not tasks:
        return summary
    settings = list(dict.fromkeys(t[1] for t in tasks))
    est = probe(cases, algs, solvers, settings[len(settings) // 2])
    t0 = time.perf_counter()
    with _Session(config) as client:
        hosts = _hosts(client)
        threads = sum(client.nthreads().values())
        info = {"scheduler": config.scheduler or "LocalCluster",
                "workers": len(client.nthreads()), "threads": threads,
                # False: daemonic workers, foreign solves in-process (not killable)
                "isolated": all(h.get("isolated", False) for h in hosts.values())}
        update_last_run(table.out, hosts=hosts, dask=info)
        planner = Planner(tasks, case_refs(config, cases), est, config.warmup, threads,
                          config.chunk_s)
        t_start = time.perf_counter()
        walls = _stream(client, planner, config.warmup, table, summary, progress, threads)
        t_grid = time.perf_counter() - t_start
    walls.sort()
    update_last_run(table.out, dask=info | {
        "tasks": len(walls), "task_s_median": round(walls[len(walls) // 2], 3),
        "task_s_min": round(walls[0], 3), "task_s_max": round(walls[-1], 3),
        "busy_s": round(sum(walls), 1), "grid_s": round(t_grid, 1),
        "setup_and_teardown_s": round(time.perf_counter() - t0 - t_grid, 1)})
    return summary


def _stream(client: Any, planner: Planner, warmup: int, table: storage.Table,
            summary: RunSummary, progress: Progress | None, threads: int) -> list[float]:
    """Submit chunks (a bounded window in flight, each cut when it is submitted) and store
    each one's rows as it finishes; the chunks' wall times on the workers."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    tag = uuid.uuid4().hex[:8]
    per_host = _workers_per_host(client)
    checked = time.monotonic()
    walls: list[float] = []
    issued: dict[str, list] = {}  # future key -> the chunk's tasks
    numbers = itertools.count()

    def submit() -> Any:
        nxt = planner.next_chunk()
        if nxt is None:
            return None
        key = f"gfobench-chunk-{tag}-{next(numbers):06d}"
        issued[key] = nxt[1]
        return client.submit(run_chunk, nxt[0], warmup, per_host, pure=False, key=key)

    first = [f for f in (submit() for _ in range(max(2 * threads, 4))) if f is not None]
    ac = as_completed(first)
    for fut in ac:
        try:
            out = fut.result()
        except KilledWorker as exc:
            raise GfobenchError(f"dask: a chunk killed its workers again and again ({exc}); "
                                "the rows measured so far are stored, run again to resume"
                                ) from None
        rows = out["rows"]
        table.add(rows)  # journaled at once, with the serial run's key
        walls.append(float(out["elapsed_s"]))
        planner.observe(rows)
        planner.give_back(issued.pop(fut.key)[out["done"]:])  # past the deadline
        for r in rows:
            summary.rows += 1
            summary.statuses.setdefault(r["algorithm"], Counter())[r["status"]] += 1
        if progress and rows:
            last = rows[-1]
            progress(f"{last['algorithm']} [{last['settings']}] {last['set']}", len(rows))
        if time.monotonic() - checked > 2.0:  # workers come and go
            per_host, checked = _workers_per_host(client), time.monotonic()
        nxt = submit()
        if nxt is not None:
            ac.add(nxt)
    return walls
