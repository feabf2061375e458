"""The host side of the device code: the only importer of quadproj.kernels. Checks once per call, packs the
kernel parameters by name, chooses the precision and the schedule, runs the chunks, copies the answers back.
"""
