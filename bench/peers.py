"""The peer methods now live in the package (quadproj.peers), so that ``quadproj bench`` can run them."""
from quadproj.peers import iterative_project, toolbox_project  # noqa: F401
