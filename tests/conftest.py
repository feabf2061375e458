"""Shared test configurations, an independent check of reflection points (no solver code involved) and the CLI's
camera file."""
import numpy as np
import pytest
from hypothesis.internal.conjecture import providers as _hypothesis_providers

import quadproj
from quadproj.benchmark.cases import CASES
from quadproj.geometry.rays import first_hit, mirror_normals


def _shared(name):
    """A configuration of the benchmark cases (quadproj.benchmark.cases.CASES: the benchmarks' mirrors)."""
    case = CASES[name]
    return name, case.mirror, case.cop, case.convex


# (name, mirror, off-axis COP, convex as seen from that COP); axial tests move the COP to (0, 0, AXIAL_Z[name])
CONFIGURATIONS = [
    _shared("sphere"),
    ("sphere_shifted", quadproj.Mirror.sphere(0.7, center_z=0.4), (1.9, -0.5, 1.0), True),
    _shared("ellipsoid"),
    _shared("paraboloid_convex"),
    _shared("paraboloid_concave"),
    _shared("hyperboloid_convex"),
    _shared("hyperboloid_concave"),
    ("cone_convex", quadproj.Mirror.cone(0.5, nappe="lower", z_rim=-2.0), (0.3, 0.2, 1.5), True),
    ("cone_concave", quadproj.Mirror.cone(0.5, z_rim=2.0), (0.2, 0.1, 4.0), False),
    ("cylinder", quadproj.Mirror(0.0, 0.0, 1.0, z_min=-1.0, z_max=1.0), (2.5, 0.4, 0.3), True),
    # within 1e-9 of the special cases: the leading coefficients are tiny but not zero
    ("near_sphere", quadproj.Mirror(1.0 + 1e-9, 0.0, 1.0), (0.3, 0.2, 3.0), True),
    ("near_paraboloid", quadproj.Mirror(1e-9, 1.0, 0.0, z_min=-2.0), (0.3, 0.1, 3.0), True),
]
IDS = [c[0] for c in CONFIGURATIONS]


def _pin_hypothesis_constants():
    """Hypothesis (>= 6.131) also draws literals read from the source of every local module in sys.modules, a
    pool that grows with each test file collected and each module imported: the same derandomized test drew
    other examples after other tests had run (issue 12: test_fuzz.py failed only after test_fuzz_findings.py and
    test_reliability.py). An empty local pool makes a test's examples depend on that test alone; Hypothesis's
    own constants (nasty floats, boundaries) stay. Private API: tests/test_fuzz_findings.py
    ::test_fuzz_examples_do_not_depend_on_imported_modules fails if it stops working."""
    empty = _hypothesis_providers.Constants()
    _hypothesis_providers._get_local_constants = lambda: empty
    _hypothesis_providers.CONSTANTS_CACHE.cache.clear()


_pin_hypothesis_constants()
GRAZING_COP = {"hyperboloid_convex": (3.0, 0.5, -1.0)}  # from above, the lower sheet shows no silhouette
AXIAL_Z = {"sphere_shifted": 2.0}  # its off-axis COP is level with the sphere: on the axis it would be inside
AXIAL_CONCAVE = {"cylinder"}  # the axis runs inside the cylinder: seen from there it is concave


@pytest.fixture
def camera_file(tmp_path):
    """The shipped default camera saved as tmp_path / camera.toml (for the CLI's --camera)."""
    from quadproj.camera.files import save_camera
    from quadproj.cli.demo import default_camera

    path = tmp_path / "camera.toml"
    save_camera(path, default_camera())
    return path


def check_reflections(mirror_points, points, cop, mirror, tol=1e-8):
    """Boolean (N,) : M on the clipped mirror, law of reflection with both rays on one side, first hit of the
    camera ray, and M -> P not blocked. Every test re-derives these from the definitions."""
    m, p, cop = np.asarray(mirror_points), np.asarray(points), np.asarray(cop, float)
    size = mirror.size
    f = m[:, 0] ** 2 + m[:, 1] ** 2 + mirror.A * m[:, 2] ** 2 + mirror.B * m[:, 2] - mirror.C
    grad = np.linalg.norm(np.stack([2 * m[:, 0], 2 * m[:, 1], 2 * mirror.A * m[:, 2] + mirror.B], 1), axis=1)
    on_surface = np.abs(f) <= tol * size * grad
    in_clip = (m[:, 2] >= mirror.z_min - tol * size) & (m[:, 2] <= mirror.z_max + tol * size)
    n = mirror_normals(m, mirror)
    to_cop = (cop - m) / np.linalg.norm(cop - m, axis=1, keepdims=True)
    to_p = (p - m) / np.linalg.norm(p - m, axis=1, keepdims=True)
    cos_in, cos_out = np.einsum("ij,ij->i", to_cop, n), np.einsum("ij,ij->i", to_p, n)
    equal_angles = np.abs(cos_in - cos_out) <= 1e-7
    coplanar = np.abs(np.einsum("ij,ij->i", np.cross(to_cop, to_p), n)) <= 1e-7
    same_side = cos_in * cos_out > 0
    d = m - cop
    t = first_hit(np.broadcast_to(cop, m.shape), d, mirror)
    first = np.abs(t - 1.0) <= 1e-7
    reflected_t = first_hit(m + 1e-7 * size * to_p, to_p, mirror)
    unblocked = ~(reflected_t < np.linalg.norm(p - m, axis=1) - 2e-7 * size)
    return on_surface & in_clip & equal_angles & coplanar & same_side & first & unblocked


@pytest.fixture(scope="session", autouse=True)
def _quiet_warp():
    quadproj.core.device.warp()
