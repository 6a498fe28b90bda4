"""Compiled (numba) kernels: arrays in, arrays out; the Python layers validate and name.

Importing the package first drops cached machine code compiled from older sources
(numba keys its cache on each function's own file only; see ``cache``).
"""

from gfobench.kernels.cache import ensure_fresh_dir

ensure_fresh_dir()
