"""quadproj.kernels in a source checkout: the device code lives in the top-level kernels/ folder.

A wheel installs kernels/ itself as quadproj/kernels/ (pyproject.toml maps the package there), so this file is
never installed. In a checkout, though, the folder quadproj/ shadows any installed quadproj for a Python started
in the repository root; this stand-in then points the subpackage's search path at ../../kernels and runs that
folder's own __init__.py, so that ``import quadproj.kernels.forward`` finds the same files either way
(docs/architecture.md, "Packaging").
"""
from pathlib import Path as _Path

_KERNELS = _Path(__file__).resolve().parents[2] / "kernels"
if not (_KERNELS / "__init__.py").is_file():
    raise ImportError(f"quadproj.kernels: expected the device code in {_KERNELS} (a source checkout of quadproj)")
__path__ = [str(_KERNELS)]
__file__ = str(_KERNELS / "__init__.py")
exec(compile((_KERNELS / "__init__.py").read_text(), __file__, "exec"))
