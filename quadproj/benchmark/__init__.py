"""The benchmark suite behind ``quadproj bench`` and ``python -m bench``, one job a module: cases (the mirrors,
cameras, configurations and their ground truth), methods (what is timed), accuracy (how the answers are scored),
memory and machine (what the numbers depend on), cold_compile (a first use in a fresh process), options (the
command line), suite (the run) and report (bench.json, bench.md, plots).
"""
