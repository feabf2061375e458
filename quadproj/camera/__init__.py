"""Whole cameras: CatadioptricCamera (world -> mirror -> pixel, and back), CatadioptricRig, camera files.
"""
