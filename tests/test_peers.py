"""The peer methods (quadproj.reference.peers) do what they claim (their speed is measured by bench/bench_peers.py
and the suite only)."""
import numpy as np

from quadproj.benchmark.cases import CASES
from quadproj.reference.groundtruth import trace_backward
from quadproj.reference.peers import iterative_project, toolbox_project


def test_toolbox_root_choice_is_often_wrong_on_a_sphere_and_iterative_converges():
    mirror, cop = CASES["sphere"].mirror_and_cop
    points, true_m = trace_backward(mirror, cop, 150, seed=2)
    toolbox = np.linalg.norm(toolbox_project(points, cop, mirror) - true_m, axis=1) <= 1e-9
    assert 0.2 < np.mean(toolbox) < 0.9  # the first root passing the angle test is often the sphere's far side
    iterative = np.linalg.norm(iterative_project(points[:40], cop, mirror) - true_m[:40], axis=1) <= 1e-9
    assert np.mean(iterative) >= 0.9
