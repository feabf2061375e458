"""Benchmarks of quadproj, run from the repository root as modules: ``python -m bench.NAME`` (for example
``python -m bench.bench_forward --help``); ``python -m bench`` runs the whole suite (``quadproj bench``)."""
