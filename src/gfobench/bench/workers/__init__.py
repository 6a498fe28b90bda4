"""How the benchmark's solves are run on the one worker (algorithms/worker/): the requests
of the grid and the trajectory (``serve``) and of the fuzz (``fuzz``), a worker per
algorithm (``isolation``), what the warm fork server loads for them (``preload``), and the
grid on dask (``distributed``, its chunks ``chunks``)."""

from gfobench.algorithms.worker.process import preload

preload("gfobench.bench.workers.preload")  # the fork server also loads the bench's requests
