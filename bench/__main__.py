"""The whole benchmark suite in one command (the same as ``quadproj bench``), from the repository root:

    python -m bench                      # N = 1e3, 1e4, 1e5; sphere, paraboloid, hyperboloid; off-axis and axial
    python -m bench --quick --out /tmp/b # seconds-long smoke run
    python -m bench --help

The suite itself lives in the package (quadproj/benchmark/) so that the installed CLI can run it.
"""
import sys

from quadproj.benchmark.suite import main

if __name__ == "__main__":
    sys.exit(main(prog="python -m bench"))
