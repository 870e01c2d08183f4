"""Brute-force sweeps: steady states by simulation, chained up and down as on the rig, with
transitions refined by bisection, run serially, on a local process pool or on Dask."""
