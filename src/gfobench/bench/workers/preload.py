"""What the benchmark adds to the workers' fork server (``process.preload``): after every
algorithm's kernels (algorithms/worker/preload.py), the benchmark's requests (what a child
unpickles: ``serve``, ``fuzz`` and their imports) and one control step (the trajectory's
compiled fast path), so that a worker forked from it starts warm.

Imported for that side effect only, by multiprocessing's fork server; a failure here
leaves the workers to load what they need themselves.
"""

from __future__ import annotations

import numpy as np

import gfobench.algorithms.worker.preload  # noqa: F401  (every algorithm, warm)
import gfobench.bench.workers.fuzz  # noqa: F401  (the requests a child unpickles)
import gfobench.bench.workers.serve  # noqa: F401
from gfobench.problems.paper import experiment
from gfobench.realtime.controller import GraspController
from gfobench.threads import limit_threads


def warm_control_step() -> None:
    """One control step: the trajectory's compiled fast path."""
    try:
        p = experiment()
        ctl = GraspController(p.models, p.mu.tolist(), [c.mu_torsion for c in p.contacts])
        ctl.step(p.positions, np.stack([c.normal for c in p.contacts]), p.wrench)
    except Exception:  # noqa: BLE001 - the trajectory's worker compiles it itself
        pass
    limit_threads()


warm_control_step()
