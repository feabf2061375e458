"""What quadproj is checked and measured against, never used by the product code: the numpy baseline,
the backward-traced ground truth and the peer methods (one-point-at-a-time toolbox, iterative least squares).
"""
