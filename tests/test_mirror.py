"""The named mirror constructors give the surfaces their parameters describe."""
import math

import numpy as np
import pytest

from quadproj import Mirror


def surface(mirror, x, y, z):
    return x * x + y * y + mirror.A * z * z + mirror.B * z - mirror.C


def test_sphere_points_at_radius_from_centre():
    mirror = Mirror.sphere(2.0, center_z=0.5)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(100, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p = 2.0 * d + [0.0, 0.0, 0.5]
    np.testing.assert_allclose(surface(mirror, *p.T), 0.0, atol=1e-12)
    assert mirror.kind == "sphere"


def test_ellipsoid_semi_axes():
    mirror = Mirror.ellipsoid(1.5, 0.5, center_z=-1.0)
    assert surface(mirror, 1.5, 0.0, -1.0) == pytest.approx(0.0, abs=1e-12)
    assert surface(mirror, 0.0, 0.0, -0.5) == pytest.approx(0.0, abs=1e-12)
    assert surface(mirror, 0.0, 0.0, -1.5) == pytest.approx(0.0, abs=1e-12)
    assert mirror.kind == "ellipsoid"


@pytest.mark.parametrize("f", [0.25, -0.7])
def test_paraboloid_focus_reflects_axial_rays(f):
    mirror = Mirror.paraboloid(f, vertex_z=0.3)
    assert mirror.kind == "paraboloid"
    # a ray parallel to the axis reflects through the focus (0, 0, vertex + f)
    x = 0.4
    z = 0.3 + x * x / (4 * f)
    assert surface(mirror, x, 0.0, z) == pytest.approx(0.0, abs=1e-12)
    n = np.array([x, 0.0, mirror.A * z + mirror.B / 2])
    n /= np.linalg.norm(n)
    d = np.array([0.0, 0.0, -np.sign(f)])
    r = d - 2 * d.dot(n) * n
    to_focus = np.array([0.0, 0.0, 0.3 + f]) - [x, 0.0, z]
    assert np.linalg.norm(np.cross(r, to_focus)) == pytest.approx(0.0, abs=1e-12)


def test_hyperboloid_vertex_foci_and_sheets():
    a, b, c0 = 1.2, 0.7, 0.4
    upper = Mirror.hyperboloid(a, b, center_z=c0)
    lower = Mirror.hyperboloid(a, b, center_z=c0, sheet="lower", z_rim=-5.0)
    assert surface(upper, 0.0, 0.0, c0 + a) == pytest.approx(0.0, abs=1e-12)
    assert surface(upper, 0.0, 0.0, c0 - a) == pytest.approx(0.0, abs=1e-12)
    assert upper.z_min == c0 and upper.z_max == math.inf
    assert lower.z_min == -5.0 and lower.z_max == c0
    # hyperbola property: | |M - F1| - |M - F2| | = 2a for M on the surface
    e = math.sqrt(a * a + b * b)
    z = c0 + 2.0
    rho = math.sqrt(upper.radius_squared(z))
    m = np.array([rho, 0.0, z])
    d1 = np.linalg.norm(m - [0, 0, c0 + e])
    d2 = np.linalg.norm(m - [0, 0, c0 - e])
    assert abs(d1 - d2) == pytest.approx(2 * a, rel=1e-12)
    assert upper.kind == "hyperboloid"


def test_cone_half_angle_and_apex():
    mirror = Mirror.cone(math.radians(30), apex_z=0.5, z_rim=2.0)
    assert mirror.is_cone and mirror.kind == "cone" and mirror.apex_z == pytest.approx(0.5)
    z = 1.5
    assert math.sqrt(mirror.radius_squared(z)) == pytest.approx((z - 0.5) * math.tan(math.radians(30)))
    assert (mirror.z_min, mirror.z_max) == (0.5, 2.0)


def test_size_is_positive_and_scales():
    for mirror in [Mirror.sphere(3.0), Mirror.cone(0.4), Mirror.paraboloid(0.1, z_max=1.0)]:
        assert mirror.size > 0
    assert Mirror.sphere(3.0).size == pytest.approx(3.0)
    assert Mirror.sphere(0.01).size == pytest.approx(0.01)


def test_the_cached_centred_frame_stays_out_of_pickles_and_equality():
    import copy
    import pickle

    mirror = Mirror.hyperboloid(1.0, 0.8, z_rim=2.0)
    fresh = Mirror(mirror.A, mirror.B, mirror.C, mirror.z_min, mirror.z_max)
    z0, centred = mirror.centred()
    assert mirror.centred() is mirror.centred() and mirror.size == fresh.size
    assert mirror == fresh and hash(mirror) == hash(fresh)
    assert len(pickle.dumps(mirror)) == len(pickle.dumps(fresh))  # the memo does not travel to Dask workers
    for other in (pickle.loads(pickle.dumps(mirror)), copy.deepcopy(mirror)):
        assert other == mirror and other.centred()[0] == z0 and other.centred()[1] == centred


def test_general_coefficients_kinds():
    assert Mirror(0.0, 0.0, 1.0).kind == "cylinder"
    assert Mirror(-1.0, 0.0, 0.0).kind == "cone"
    assert Mirror(-1.0, 0.0, -1.0).kind == "hyperboloid"
