"""Scene surfaces on the device: the ray parameter t where a view ray meets the scene, the arithmetic of
quadproj/maps/remap.py's SceneSphere, ScenePlane and SceneRange written again per ray (same operations, same
order). NaN where the ray misses. World frame, metres. Host side: quadproj/engine/dense.py fills SceneParameters.
"""
import warp as wp

SCENE_SPHERE = wp.constant(0)
SCENE_PLANE = wp.constant(1)
SCENE_RANGE = wp.constant(2)


@wp.struct
class SceneParameters:
    """One scene surface by name. ``kind``: a SCENE_* code. Sphere: center, radius (seen from inside: the far
    intersection). Plane: point, unit normal. Range: the range image is a separate (H, W) array argument."""

    kind: int
    center: wp.vec3d
    radius: wp.float64
    point: wp.vec3d
    normal: wp.vec3d


@wp.func
def dot3(a: wp.vec3d, b: wp.vec3d):
    """a . b summed left to right (as numpy's sum over three components)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@wp.func
def sphere_distance(origin: wp.vec3d, d: wp.vec3d, center: wp.vec3d, radius: wp.float64):
    """t >= 0 of the far intersection of origin + t d with the sphere, in units of the radius (any finite
    radius); NaN where none."""
    oc = wp.vec3d((origin[0] - center[0]) / radius, (origin[1] - center[1]) / radius,
                  (origin[2] - center[2]) / radius)
    b = dot3(d, oc)
    disc = b * b - (dot3(oc, oc) - wp.float64(1.0))
    if not (disc >= wp.float64(0.0)):
        return wp.float64(wp.nan)
    t = (-b + wp.sqrt(disc)) * radius
    if not (t >= wp.float64(0.0)):
        return wp.float64(wp.nan)
    return t


@wp.func
def plane_distance(origin: wp.vec3d, d: wp.vec3d, point: wp.vec3d, normal: wp.vec3d):
    """t > 0 where origin + t d meets the plane; NaN where the ray is parallel or points away."""
    t = dot3(point - origin, normal) / dot3(d, normal)
    if wp.isfinite(t) and t > wp.float64(0.0):
        return t
    return wp.float64(wp.nan)


@wp.func
def range_distance(t: wp.float64):
    """A range image's value where it is finite and positive, else NaN."""
    if wp.isfinite(t) and t > wp.float64(0.0):
        return t
    return wp.float64(wp.nan)


@wp.func
def scene_distance(scene: SceneParameters, range_image: wp.array2d(dtype=wp.float64), origin: wp.vec3d,
                   d: wp.vec3d, row: int, column: int):
    """Ray parameter t (metres along the unit direction d from origin) where the ray of target pixel (row,
    column) meets the scene; NaN where it misses."""
    if scene.kind == SCENE_SPHERE:
        return sphere_distance(origin, d, scene.center, scene.radius)
    if scene.kind == SCENE_PLANE:
        return plane_distance(origin, d, scene.point, scene.normal)
    return range_distance(range_image[row, column])
