"""What the workers' fork server (process.context) imports first: every registered
algorithm and its kernels (loaded from numba's cache, or compiled), so that a worker forked
from it starts warm: its own warm-up then only builds its solver.  A caller adds the modules
of its requests (``process.preload``).

Imported for that side effect only, by multiprocessing's fork server; a failure here
leaves the workers to load what they need themselves.
"""

from __future__ import annotations

import gfobench.algorithms.worker.process  # noqa: F401  (the worker's loop)
from gfobench import algorithms
from gfobench.threads import limit_children, limit_threads


def warm_every_algorithm() -> None:
    """``algorithms.warm`` of every registered algorithm (each solves two small grasps)."""
    limit_children()
    limit_threads()
    for name in algorithms.available():
        try:
            algorithms.warm(name)
        except Exception:  # noqa: BLE001 - a worker of this algorithm warms up itself
            pass
    limit_threads()


warm_every_algorithm()
