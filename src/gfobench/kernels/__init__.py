"""Compiled (numba) kernels: arrays in, arrays out; the Python drivers validate and name."""
