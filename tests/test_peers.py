"""The peer methods of bench/bench_peers.py do what they claim (their speed is measured in bench/ only)."""
import sys
from pathlib import Path

import numpy as np

import quadproj
from quadproj.reference.groundtruth import trace_backward

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench.peers import iterative_project, toolbox_project  # noqa: E402


def test_toolbox_root_choice_is_often_wrong_on_a_sphere_and_iterative_converges():
    mirror, cop = quadproj.Mirror.sphere(1.0), np.array([0.3, 0.2, 3.0])
    points, true_m = trace_backward(mirror, cop, 150, seed=2)
    toolbox = np.linalg.norm(toolbox_project(points, cop, mirror) - true_m, axis=1) <= 1e-9
    assert 0.2 < np.mean(toolbox) < 0.9  # the first root passing the angle test is often the sphere's far side
    iterative = np.linalg.norm(iterative_project(points[:40], cop, mirror) - true_m[:40], axis=1) <= 1e-9
    assert np.mean(iterative) >= 0.9
