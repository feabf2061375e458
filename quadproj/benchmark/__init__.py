"""The benchmark suite behind ``quadproj bench`` and ``python -m bench``.
"""
