"""Mirrors, the pinhole camera and rays in numpy (no Warp): Mirror, PinholeCamera, first hits and normals.
"""
