"""Host access to the per-point polynomial kernels: the forward projection polynomial and the root finder.

Both are building blocks of ``forward_project``; they are exposed for tests, benchmarks and the derivation
check (docs/derive_forward_polynomial.py).
"""
import numpy as np

from ..core.device import resolve_device, warp
from ..core.tables import SOLVER_NAMES


def forward_polynomial(A, B, C, d_y, d_z, u, v, w, *, device="cpu"):
    """FP(z) = c1(z)^2 F8(z) and c1(z) in the rotated mirror frame (COP = (0, d_y, d_z), P = (u, v, w)).

    Arguments broadcast to (N,). Returns (fp, c1): (N, 11) and (N, 2) float64, ascending powers of z.
    """
    wp = warp()
    from ..kernels.polynomial import forward_polynomial_kernel

    params = np.ascontiguousarray(np.stack(np.broadcast_arrays(*map(np.asarray, (A, B, C, d_y, d_z, u, v, w))),
                                           axis=-1).reshape(-1, 8), dtype=np.float64)
    device = resolve_device(device)
    from ..kernels.types import vec11d

    n = len(params)
    fp = wp.empty(n, dtype=vec11d, device=device)
    c1 = wp.empty(n, dtype=vec11d, device=device)
    if n:
        wp.launch(forward_polynomial_kernel, dim=n, inputs=[wp.array(params, dtype=wp.float64, device=device)],
                  outputs=[fp, c1], device=device)
    return fp.numpy().reshape(n, 11), c1.numpy().reshape(n, 11)[:, :2]


def polynomial_roots(coeffs, *, solver="qr", device="cpu"):
    """All complex roots of each row of ``coeffs`` ((N, d+1), ascending, d <= 8) by a per-thread solver.

    solver: "qr" (balanced companion matrix, Francis double-shift QR), "aberth" (Aberth-Ehrlich) or "realroots"
        (the real roots and nearly real pairs only, NaN after them; kernels/real_roots.py).

    Leading zero coefficients lower a row's degree. Returns (N, 8) complex with NaN past each degree (and for
    rows whose iteration failed, or constant rows).
    """
    wp = warp()
    from ..kernels.roots import polynomial_roots_kernel
    from ..kernels.types import vec8d, vec11d

    if not isinstance(solver, str) or solver not in SOLVER_NAMES:
        raise ValueError(f"solver must be one of {sorted(SOLVER_NAMES)}; got {solver!r}")
    coeffs = np.asarray(coeffs, dtype=np.float64)
    if coeffs.ndim != 2 or not 2 <= coeffs.shape[1] <= 9:
        raise ValueError(f"coeffs must have shape (N, d + 1) with 1 <= d <= 8; got {coeffs.shape}")
    n = len(coeffs)
    nonzero = coeffs != 0
    degrees = np.where(nonzero.any(axis=1), coeffs.shape[1] - 1 - np.argmax(nonzero[:, ::-1], axis=1), 0)
    padded = np.zeros((n, 11))
    padded[:, :coeffs.shape[1]] = coeffs
    device = resolve_device(device)
    re = wp.zeros(n, dtype=vec8d, device=device)
    im = wp.zeros(n, dtype=vec8d, device=device)
    ok = wp.zeros(n, dtype=wp.int32, device=device)
    solvable = degrees >= 1
    if n:
        safe_degrees = np.where(solvable, degrees, 1).astype(np.int32)
        safe_coeffs = np.where(solvable[:, None], padded, np.eye(1, 11, 1))
        wp.launch(polynomial_roots_kernel, dim=n,
                  inputs=[wp.array(safe_coeffs, dtype=vec11d, device=device),
                          wp.array(safe_degrees, dtype=wp.int32, device=device), SOLVER_NAMES[solver]],
                  outputs=[re, im, ok], device=device)
    roots = re.numpy().reshape(n, 8) + 1j * im.numpy().reshape(n, 8)
    roots[np.arange(8)[None, :] >= degrees[:, None]] = np.nan
    roots[(ok.numpy() == 0) | ~solvable] = np.nan
    return roots
