"""Compile every kernel module for a CUDA architecture ahead of time (NVRTC; no GPU needed) and time it.

    python -m bench.compile_cuda [--arch 90] [--into-cache] [--skip-built] [--part K/N]

Checks that the device code builds for the GPU where no GPU is at hand, and shows what a GPU's first use costs.
By default the cubins go to a temporary folder; ``--into-cache`` writes them into Warp's kernel cache instead
(``WARP_CACHE_PATH`` or ~/.cache/warp), laid out as a GPU process looks them up, so that a cache folder built
here and copied to a GPU machine with the same Warp version saves the first-use compile there (block_dim 256,
the default; other block sizes still compile on first use).
"""
import argparse
import importlib
import os
import pkgutil
import tempfile
import time


def kernel_modules():
    """The Warp modules of the kernels in every file of quadproj.kernels (float32 kernels live in a module of
    their own; files without kernels, such as parameters.py with its structs, add none)."""
    import warp as wp

    import quadproj.kernels

    modules = {}
    for info in pkgutil.iter_modules(quadproj.kernels.__path__):
        file = importlib.import_module(f"quadproj.kernels.{info.name}")
        for value in vars(file).values():
            if isinstance(value, wp.Kernel):
                modules[value.module.name] = value.module
    return list(modules.values())


def built_path(wp, module, arch):
    """Where Warp's cache keeps this module's cubin for ``arch`` (a private Warp helper: the layout is Warp's)."""
    from warp._src.context import _get_module_artifact_path

    return _get_module_artifact_path(module, None, arch, None, False)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arch", type=int, default=90, help="CUDA compute capability x 10 (90: H100/H200)")
    parser.add_argument("--into-cache", action="store_true", help="write into Warp's kernel cache")
    parser.add_argument("--skip-built", action="store_true",
                        help="with --into-cache: leave modules whose cubin is already in the cache")
    parser.add_argument("--part", default="1/1", metavar="K/N",
                        help="compile only every N-th module starting at the K-th (run N processes side by side)")
    args = parser.parse_args(argv)
    try:
        part, parts = (int(v) for v in args.part.split("/"))
        if not 1 <= part <= parts:
            raise ValueError
    except ValueError:
        parser.error(f"--part must be K/N with 1 <= K <= N, got {args.part!r}")
    import quadproj

    wp = quadproj.core.device.warp()
    with tempfile.TemporaryDirectory() as scratch:
        out = None if args.into_cache else scratch
        for index, module in enumerate(kernel_modules()):
            if index % parts != part - 1:
                continue
            if args.into_cache and args.skip_built and built_path(wp, module, args.arch).exists():
                print(f"{module.name:36s} sm_{args.arch}: already in the cache", flush=True)
                continue
            t0 = time.perf_counter()
            paths = wp.compile_aot_module(module, arch=args.arch, module_dir=out, use_ptx=False)
            size = sum(os.path.getsize(p) for p in paths)
            print(f"{module.name:36s} sm_{args.arch}: {time.perf_counter() - t0:6.1f} s, {size / 1e6:.2f} MB",
                  flush=True)
    if args.into_cache:
        print("cache:", wp.config.kernel_cache_dir)


if __name__ == "__main__":
    main()
