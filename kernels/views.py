"""Virtual views on the device: target pixel -> unit viewing direction (world), the arithmetic of
quadproj/maps/views.py written again per pixel (same operations in the same order, so the same directions to
rounding).

Pixels follow OpenCV (0, 0 = centre of the top-left pixel). Longitude (panoramas) increases to the right:
direction (cos lat cos lon, -cos lat sin lon, sin lat) in the view frame (docs/conventions.md, "Views"). Host
side: quadproj/engine/dense.py fills ViewParameters from a view object.
"""
import warp as wp

VIEW_PERSPECTIVE = wp.constant(0)
VIEW_EQUIRECTANGULAR = wp.constant(1)
VIEW_CYLINDRICAL = wp.constant(2)
VIEW_STEREOGRAPHIC = wp.constant(3)


@wp.struct
class ViewParameters:
    """One virtual view by name. ``kind``: a VIEW_* code. R (world -> view, x_view = R (X - center)), center
    (world, metres); width, height (pixels); K_inv (perspective: inverse intrinsics); horizontal = lon_range
    (equirectangular, cylindrical; radians); vertical = lat_range (equirectangular, radians) or tan_range
    (cylindrical); f (stereographic, pixels)."""

    kind: int
    width: int
    height: int
    R: wp.mat33d
    center: wp.vec3d
    K_inv: wp.mat33d
    horizontal: wp.vec2d
    vertical: wp.vec2d
    f: wp.float64


@wp.func
def unit(d: wp.vec3d):
    """d / |d|, component by component (as numpy's d / norm(d))."""
    length = wp.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    return wp.vec3d(d[0] / length, d[1] / length, d[2] / length)


@wp.func
def perspective_direction(u: wp.float64, v: wp.float64, K_inv: wp.mat33d):
    """PerspectiveView: K^-1 (u, v, 1), normalised (view frame: x right, y down, z forward)."""
    return unit(K_inv * wp.vec3d(u, v, wp.float64(1.0)))


@wp.func
def longitude(u: wp.float64, width: int, lon_range: wp.vec2d):
    """Longitude (radians) of column u: lon_range[0] at the left edge (u = -0.5), lon_range[1] at the right."""
    return lon_range[0] + (u + wp.float64(0.5)) / wp.float64(width) * (lon_range[1] - lon_range[0])


@wp.func
def equirectangular_direction(u: wp.float64, v: wp.float64, width: int, height: int, lon_range: wp.vec2d,
                              lat_range: wp.vec2d):
    """EquirectangularView: (cos lat cos lon, -cos lat sin lon, sin lat), latitude lat_range[1] at the top edge."""
    lon = longitude(u, width, lon_range)
    lat = lat_range[1] - (v + wp.float64(0.5)) / wp.float64(height) * (lat_range[1] - lat_range[0])
    cos_lat = wp.cos(lat)
    return wp.vec3d(cos_lat * wp.cos(lon), cos_lat * -wp.sin(lon), wp.sin(lat))


@wp.func
def cylindrical_direction(u: wp.float64, v: wp.float64, width: int, height: int, lon_range: wp.vec2d,
                          tan_range: wp.vec2d):
    """CylindricalView: (cos lon, -sin lon, h) normalised, h = tan(latitude) from tan_range[1] at the top edge."""
    lon = longitude(u, width, lon_range)
    h = tan_range[1] - (v + wp.float64(0.5)) / wp.float64(height) * (tan_range[1] - tan_range[0])
    return unit(wp.vec3d(wp.cos(lon), -wp.sin(lon), h))


@wp.func
def stereographic_direction(u: wp.float64, v: wp.float64, width: int, height: int, f: wp.float64):
    """StereographicView: about view -z, (x, -y, -(1 - r2)) / (1 + r2), (x, y) = (pixel - centre) / f,
    r2 = |(x, y)|^2 / 4."""
    x = (u - wp.float64(width - 1) / wp.float64(2.0)) / f
    y = (v - wp.float64(height - 1) / wp.float64(2.0)) / f
    r2 = (x * x + y * y) / wp.float64(4.0)
    s = wp.float64(1.0) + r2
    return wp.vec3d(x / s, -y / s, -(wp.float64(1.0) - r2) / s)


@wp.func
def view_direction(view: ViewParameters, u: wp.float64, v: wp.float64):
    """Unit viewing direction (world) of target pixel (u, v): R^T times the view-frame direction."""
    d = wp.vec3d()
    if view.kind == VIEW_PERSPECTIVE:
        d = perspective_direction(u, v, view.K_inv)
    elif view.kind == VIEW_EQUIRECTANGULAR:
        d = equirectangular_direction(u, v, view.width, view.height, view.horizontal, view.vertical)
    elif view.kind == VIEW_CYLINDRICAL:
        d = cylindrical_direction(u, v, view.width, view.height, view.horizontal, view.vertical)
    else:
        d = stereographic_direction(u, v, view.width, view.height, view.f)
    return wp.transpose(view.R) * d
