"""``quadproj.views``, as documented: the module now lives in quadproj/maps/views.py (docs/architecture.md)."""
from .maps.views import look_rotation, PerspectiveView, EquirectangularView, CylindricalView, StereographicView  # noqa: F401
