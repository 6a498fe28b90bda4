"""Compiled (numba) kernels: closed-form cone blocks and the max-det KKT Newton."""
