"""Compiled (numba) kernels: closed forms per contact block and the null-space algorithms."""
