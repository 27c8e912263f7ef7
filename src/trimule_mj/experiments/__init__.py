"""Experiments over many runs: the paper's reproduction, the benchmark and the Dask studies."""
