"""Warp device code of quadproj: ``@wp.func`` helpers and ``@wp.kernel`` s only.

Installed as the subpackage ``quadproj.kernels``. Host wrappers live in ``quadproj/``.
Modules:
    polynomial  coefficients of the forward projection polynomial, deflation of known factors
    roots       per-thread root finders (companion matrix + Francis QR; Aberth-Ehrlich)
    reflection  candidate reflection points, geometric polish, validity tests
    forward     the forward projection kernel that ties them together
"""
