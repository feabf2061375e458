"""Benchmarks of quadproj (run as scripts or ``python -m bench.bench_forward``)."""
