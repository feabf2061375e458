"""Reflection points on the mirror x^2 + y^2 + A z^2 + B z - C = 0: seeds from a root z, a geometric polish, and
the validity tests. All in one frame (any frame in which the mirror has that equation), float64, lengths
normalised by the mirror size.
"""
import warp as wp

# validity tolerances shared by the full solve (kernels/forward.py) and the fast path (kernels/fast_path.py)
SURFACE_TOL = wp.constant(wp.float64(1e-10))  # |F(M)| / |grad F(M)|: distance to the surface
REFLECTION_TOL = wp.constant(wp.float64(1e-8))  # reflection_residual
CLIP_TOL = wp.constant(wp.float64(1e-12))  # beyond z_min, z_max


@wp.func
def mirror_value(m: wp.vec3d, A: wp.float64, B: wp.float64, C: wp.float64):
    """F(M) = x^2 + y^2 + A z^2 + B z - C."""
    return m[0] * m[0] + m[1] * m[1] + A * m[2] * m[2] + B * m[2] - C


@wp.func
def mirror_gradient(m: wp.vec3d, A: wp.float64, B: wp.float64):
    """grad F = 2 (x, y, A z + B/2): twice the outward normal n of the seed."""
    two = wp.float64(2.0)
    return wp.vec3d(two * m[0], two * m[1], two * A * m[2] + B)


@wp.func
def reflection_residual(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64):
    """|(unit(COP - M) + unit(P - M)) x unit(n)|: 0 when the bisector of the two rays is the normal."""
    to_cop = wp.normalize(cop - m)
    to_point = wp.normalize(point - m)
    n = wp.normalize(mirror_gradient(m, A, B))
    return wp.length(wp.cross(to_cop + to_point, n))


@wp.func
def seeds_on_circle(z: wp.float64, rho2: wp.float64, c1: wp.float64, c2: wp.float64, c3: wp.float64,
                    cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64):
    """The two points of height z on the mirror and in the plane c1 x + c2 y + c3 = 0, best first.

    The plane meets the circle x^2 + y^2 = rho2 in two points; the one with the smaller reflection residual
    comes first. The flag is 0 when the line misses the circle or the plane is degenerate.
    """
    norm = wp.sqrt(c1 * c1 + c2 * c2)
    if norm <= wp.float64(1e-12) * (wp.abs(c3) + wp.float64(1.0)):
        return wp.vec3d(), wp.vec3d(), int(0)
    n1 = c1 / norm
    n2 = c2 / norm
    offset = -c3 / norm
    chord2 = rho2 - offset * offset
    if chord2 < wp.float64(-1e-9):
        return wp.vec3d(), wp.vec3d(), int(0)
    half = wp.sqrt(wp.max(chord2, wp.float64(0.0)))
    m_plus = wp.vec3d(offset * n1 - half * n2, offset * n2 + half * n1, z)
    m_minus = wp.vec3d(offset * n1 + half * n2, offset * n2 - half * n1, z)
    if reflection_residual(m_plus, cop, point, A, B) <= reflection_residual(m_minus, cop, point, A, B):
        return m_plus, m_minus, int(1)
    return m_minus, m_plus, int(1)


@wp.func
def lagrange_system(m: wp.vec3d, lam: wp.float64, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64,
                    C: wp.float64):
    """The reflection constraints G(M, lambda) = (grad |M - COP| + grad |M - P| + lambda grad F, F) and their 4x4
    Jacobian dG/d(M, lambda). Returns (kkt, G as vec4d, (I - a a^T)/|M - COP|, (I - b b^T)/|M - P|), the last two
    being minus dG/dCOP and dG/dP."""
    two = wp.float64(2.0)
    zero = wp.float64(0.0)
    d_cop = m - cop
    d_point = m - point
    len_cop = wp.length(d_cop)
    len_point = wp.length(d_point)
    a = d_cop / len_cop
    b = d_point / len_point
    g = mirror_gradient(m, A, B)
    eye = wp.identity(n=3, dtype=wp.float64)
    proj_cop = (eye - wp.outer(a, a)) / len_cop
    proj_point = (eye - wp.outer(b, b)) / len_point
    hess = proj_cop + proj_point + lam * wp.mat33d(two, zero, zero, zero, two, zero, zero, zero, two * A)
    kkt = wp.mat44d(hess[0, 0], hess[0, 1], hess[0, 2], g[0],
                    hess[1, 0], hess[1, 1], hess[1, 2], g[1],
                    hess[2, 0], hess[2, 1], hess[2, 2], g[2],
                    g[0], g[1], g[2], zero)
    r = a + b + lam * g
    return kkt, wp.vec4d(r[0], r[1], r[2], mirror_value(m, A, B, C)), proj_cop, proj_point


@wp.func
def least_squares_multiplier(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64):
    """lambda minimising |unit(M - COP) + unit(M - P) + lambda grad F|."""
    g = mirror_gradient(m, A, B)
    return -wp.dot(wp.normalize(m - cop) + wp.normalize(m - point), g) / wp.dot(g, g)


@wp.func
def fermat_system(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64, C: wp.float64):
    """The reflection constraints at M and their Jacobian (Fermat: |M - COP| + |M - P| stationary on F = 0),
    with lambda by least squares. Returns the 4x4 KKT matrix, G (vec4d), lambda and the two projections of
    lagrange_system."""
    lam = least_squares_multiplier(m, cop, point, A, B)
    kkt, residual, proj_cop, proj_point = lagrange_system(m, lam, cop, point, A, B, C)
    return kkt, residual, lam, proj_cop, proj_point


@wp.func
def polish_reflection(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64,
                      C: wp.float64, iterations: int):
    """Newton on the stationarity of the path length |M - COP| + |M - P| on the mirror (Fermat).

    Unknowns M and a Lagrange multiplier (re-estimated by least squares each step); equations
    grad L + lambda grad F = 0, F = 0. Stops early once the step is below 1e-14 (1 + |M|). Returns M.
    """
    for it in range(iterations):
        kkt, residual, lam, proj_cop, proj_point = fermat_system(m, cop, point, A, B, C)
        step = wp.inverse(kkt) * (-residual)
        dm = wp.vec3d(step[0], step[1], step[2])
        m = m + dm
        if wp.length(dm) <= wp.float64(1e-14) * (wp.float64(1.0) + wp.length(m)):
            break
    return m


@wp.func
def other_intersection(m: wp.vec3d, d: wp.vec3d, A: wp.float64, B: wp.float64):
    """The parameter t != 0 where the line M + t d meets the quadric again (M on it); 0 when there is none."""
    q = d[0] * d[0] + d[1] * d[1] + A * d[2] * d[2]
    lin = wp.dot(mirror_gradient(m, A, B), d)
    if wp.abs(q) <= wp.float64(1e-14) * wp.dot(d, d):
        return wp.float64(0.0)
    return -lin / q


@wp.func
def segment_blocked(m: wp.vec3d, target: wp.vec3d, A: wp.float64, B: wp.float64,
                    z_min: wp.float64, z_max: wp.float64):
    """1 when the open segment from M to target crosses the clipped mirror again, else 0.

    The crossing must be more than 1e-10 mirror sizes from M (an absolute distance, so that a far-away target
    does not widen the tolerance) and short of the target.
    """
    d = target - m
    t = other_intersection(m, d, A, B)
    if t * wp.length(d) > wp.float64(1e-10) and t < wp.float64(1.0) - wp.float64(1e-12):
        z = m[2] + t * d[2]
        if z >= z_min and z <= z_max:
            return int(1)
    return int(0)


@wp.func
def reflection_jacobians(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64):
    """Derivatives of the reflection point M by the implicit function theorem on the reflection constraints.

    With G and J = dG/d(M, lambda) of fermat_system at the solved M, dM/dtheta = -(J^-1 dG/dtheta)[0:3]. Returns
    (dM/dP, dM/dCOP, dM/d(A, B, C)) as 3x3 matrices (columns: the parameter's components).
    """
    two = wp.float64(2.0)
    zero = wp.float64(0.0)
    kkt, residual, lam, proj_cop, proj_point = fermat_system(m, cop, point, A, B, zero)
    kkt_inv = wp.inverse(kkt)
    # the 3x3 block of J^-1 acting on the first three equations, and its column for the F equation
    block = wp.mat33d(kkt_inv[0, 0], kkt_inv[0, 1], kkt_inv[0, 2],
                      kkt_inv[1, 0], kkt_inv[1, 1], kkt_inv[1, 2],
                      kkt_inv[2, 0], kkt_inv[2, 1], kkt_inv[2, 2])
    f_column = wp.vec3d(kkt_inv[0, 3], kkt_inv[1, 3], kkt_inv[2, 3])
    d_m_d_point = block * proj_point  # dG/dP = -proj_point, so -J^-1 dG/dP = +block proj_point
    d_m_d_cop = block * proj_cop
    # dG/dA = (lambda (0, 0, 2z), z^2), dG/dB = (lambda (0, 0, 1), z), dG/dC = (0, -1)
    col_a = -(block * wp.vec3d(zero, zero, two * lam * m[2]) + f_column * m[2] * m[2])
    col_b = -(block * wp.vec3d(zero, zero, lam) + f_column * m[2])
    col_c = f_column
    d_m_d_abc = wp.mat33d(col_a[0], col_b[0], col_c[0], col_a[1], col_b[1], col_c[1], col_a[2], col_b[2], col_c[2])
    return d_m_d_point, d_m_d_cop, d_m_d_abc
