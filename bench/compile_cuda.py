"""Compile every kernel module for a CUDA architecture ahead of time (NVRTC; no GPU needed) and time it.

    python -m bench.compile_cuda [--arch 90] [--into-cache]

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


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arch", type=int, default=90, help="CUDA compute capability x 10 (90: H100/H200)")
    parser.add_argument("--into-cache", action="store_true", help="write into Warp's kernel cache")
    args = parser.parse_args(argv)
    import quadproj

    wp = quadproj.core.device.warp()
    with tempfile.TemporaryDirectory() as scratch:
        out = None if args.into_cache else scratch
        for module in kernel_modules():
            t0 = time.perf_counter()
            paths = wp.compile_aot_module(module, arch=args.arch, module_dir=out, use_ptx=False)
            size = sum(os.path.getsize(p) for p in paths)
            print(f"{module.name:36s} sm_{args.arch}: {time.perf_counter() - t0:6.1f} s, {size / 1e6:.2f} MB",
                  flush=True)
    if args.into_cache:
        print("cache:", wp.config.kernel_cache_dir)


if __name__ == "__main__":
    main()
