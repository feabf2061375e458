"""The peer methods now live in the package (quadproj.reference.peers), so that ``quadproj bench`` can run them."""
from quadproj.reference.peers import iterative_project, toolbox_project  # noqa: F401
