"""Fixed-size vector and matrix types shared by the kernels, in float64 (d) and float32 (f)."""
import warp as wp

vec8d = wp.types.vector(length=8, dtype=wp.float64)
"""Up to 8 roots (real or imaginary parts) of one polynomial."""
vec11d = wp.types.vector(length=11, dtype=wp.float64)
"""Coefficients of a polynomial of degree <= 10, index = power of z."""
mat88d = wp.types.matrix(shape=(8, 8), dtype=wp.float64)
"""A companion matrix of a polynomial of degree <= 8."""
mat83d = wp.types.matrix(shape=(8, 3), dtype=wp.float64)
"""Up to 8 points, one per row."""

vec8f = wp.types.vector(length=8, dtype=wp.float32)
vec11f = wp.types.vector(length=11, dtype=wp.float32)
mat88f = wp.types.matrix(shape=(8, 8), dtype=wp.float32)
mat83f = wp.types.matrix(shape=(8, 3), dtype=wp.float32)
