"""Bounded memory at any N: CatadioptricCamera.project_chunks (with Jacobians) over a memory-mapped .npy of points.

    python -m bench.bench_chunks [--points 1e8] [--chunk 262144] [--no-jacobians] [--file points.npy]

Writes the points to a .npy file chunk by chunk (never whole in memory), then projects them through the demo
camera in chunks, reading the file with ``np.load(mmap_mode="r")`` and dropping each chunk's page cache once
read (posix_fadvise), and prints points/s, the peak resident memory of the process (ru_maxrss) and the valid
fraction. Timing is the projection alone; writing the file is apart.
"""
import argparse
import os
import resource
import tempfile
import time


def write_points(path, count, chunk, seed=0):
    """count uniform points in a 10 m box about the demo camera, to a .npy file, chunk by chunk."""
    import numpy as np

    out = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(count, 3))
    rng = np.random.default_rng(seed)
    for start in range(0, count, chunk):
        stop = min(start + chunk, count)
        out[start:stop] = rng.uniform(-5.0, 5.0, (stop - start, 3))
        out.flush()
    del out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=float, default=1e8, help="how many points (default 1e8)")
    parser.add_argument("--chunk", type=int, default=1 << 18, help="rows per chunk (default 2^18)")
    parser.add_argument("--no-jacobians", action="store_true", help="project without Jacobians")
    parser.add_argument("--file", default=None, help="the .npy to write and read (default: a temporary file)")
    args = parser.parse_args(argv)
    import numpy as np

    from quadproj.cli.demo import default_camera

    count = int(args.points)
    folder = None if args.file else tempfile.TemporaryDirectory()
    path = args.file or os.path.join(folder.name, "points.npy")
    t0 = time.perf_counter()
    write_points(path, count, args.chunk)
    print(f"wrote {count:.3g} points ({os.path.getsize(path) / 2**30:.2f} GiB) in {time.perf_counter() - t0:.1f} s",
          flush=True)
    camera = default_camera()
    camera.project(np.zeros((10, 3)), jacobians=not args.no_jacobians)  # compile apart
    points = np.load(path, mmap_mode="r")
    descriptor = os.open(path, os.O_RDONLY)
    valid = 0
    checksum = 0.0
    t0 = time.perf_counter()
    for start, stop, part in camera.project_chunks(points, chunk_points=args.chunk, jacobians=not args.no_jacobians):
        valid += int(part.valid.sum())
        checksum += float(np.nansum(part.pixels))
        if not args.no_jacobians:
            checksum += float(np.nansum(part.d_pixels_d_params[:, :, 0]))
        os.posix_fadvise(descriptor, start * 24, (stop - start) * 24 + 128, os.POSIX_FADV_DONTNEED)
    seconds = time.perf_counter() - t0
    os.close(descriptor)
    peak_gib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    print(f"projected {count:.3g} points{'' if args.no_jacobians else ' with Jacobians'} in {seconds:.1f} s: "
          f"{count / seconds:.3g} points/s, peak RSS {peak_gib:.2f} GiB, valid {valid / count:.4f} "
          f"(checksum {checksum:.6g})", flush=True)
    if folder:
        folder.cleanup()


if __name__ == "__main__":
    main()
