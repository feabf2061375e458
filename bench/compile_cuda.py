"""Compile every kernel module for a CUDA architecture ahead of time (NVRTC; no GPU needed) and time it.

    python bench/compile_cuda.py [--arch 90]

Checks that the device code builds for the GPU where no GPU is at hand, and shows what a GPU's first use costs
(Warp caches the result). Writes the cubins to a temporary folder.
"""
import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arch", type=int, default=90, help="CUDA compute capability x 10 (90: H100/H200)")
    args = parser.parse_args(argv)
    import quadproj

    wp = quadproj.device.warp()
    from quadproj.kernels import camera, forward, polynomial, roots

    with tempfile.TemporaryDirectory() as out:
        for module in (forward, camera, polynomial, roots):
            t0 = time.perf_counter()
            paths = wp.compile_aot_module(module, arch=args.arch, module_dir=out, use_ptx=False)
            size = sum(os.path.getsize(p) for p in paths)
            print(f"{module.__name__:28s} sm_{args.arch}: {time.perf_counter() - t0:6.1f} s, {size / 1e6:.2f} MB", flush=True)


if __name__ == "__main__":
    main()
