"""Experiments above the closed loop and the analysis: one run with its outputs (``job``), the
paper's Section IV (``reproduce``), controllers x disturbances x teams (``compare``), grids of
fields (``sweep``) and the benchmarks (``bench``)."""
