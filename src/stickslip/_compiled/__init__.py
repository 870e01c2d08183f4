"""Compiled (numba) kernels: the hot loop and what it calls. Private; cached on disk."""
