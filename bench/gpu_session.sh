#!/usr/bin/env bash
# Every GPU measurement of docs/perf.md in one or two device calls (see ../shared/tools/GPU.md for bringing Warp
# over). Run from the repository root on the GPU machine, with Warp importable (PYTHONPATH):
#
#     bash bench/gpu_session.sh kernels OUTDIR   # register budget, SoA, fast paths, split schedule (77 s on an H200)
#     bash bench/gpu_session.sh suite OUTDIR     # the whole suite on CUDA, and the maps (~3 min on an H200)
#     bash bench/gpu_session.sh fast OUTDIR      # the fast paths and split schedule alone (no register variants)
#     bash bench/gpu_session.sh dense OUTDIR     # issue 13/15: fused project + maps, device renders, plane sweep,
#                                                # float64 / float32 end to end, the CUDA tests of the dense kernels
#     bash bench/gpu_session.sh dask OUTDIR      # issue 16/17: dask-cuda workers (needs dask, distributed,
#                                                # dask-cuda, cupy importable: see ../shared/tools/GPU.md)
#     bash bench/gpu_session.sh dask-cpu OUTDIR  # issue 16: 1e8 points from Zarr on 4 CPU workers vs one process
#     bash bench/gpu_session.sh first OUTDIR     # issues 13 + 16 in one call of <= 560 s, most wanted first:
#                                                # transfers 1e7, dense, renders, Dask GPU workers 3e7, full solve
#     bash bench/gpu_session.sh second OUTDIR    # the rest, <= 560 s: transfers 2e7, Dask 1e8, plane sweep,
#                                                # float64 / float32 end to end
#
# The package is copied to /tmp/qp (kernels/ as quadproj/kernels in place of the checkout's stand-in, as an
# installed wheel lays it out); the scripts run as modules (python3 -m bench.NAME) from there. A Warp kernel
# cache built here beforehand (`WARP_CACHE_PATH=.gpu/cudacache python -m bench.compile_cuda --into-cache` and
# `... -m bench.bench_gpu_registers --compile-only 90`) is used when present, so the device does not compile;
# bench/gpu_prepare.sh builds it and everything else a session carries, and lists the device calls.
set -u
part=${1:?part: kernels or suite}
out=${2:?output folder}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
if [ -d .gpu/cudacache ] && [ ! -d /tmp/cudacache ]; then cp -r .gpu/cudacache /tmp/cudacache; fi
[ -d /tmp/cudacache ] && export WARP_CACHE_PATH=/tmp/cudacache
rm -rf /tmp/qp && mkdir -p /tmp/qp && cp -r quadproj bench /tmp/qp/ && rm -rf /tmp/qp/quadproj/kernels \
    && cp -r kernels /tmp/qp/quadproj/kernels
export PYTHONPATH=/tmp/qp:${PYTHONPATH:-}
cd /tmp/qp
nvidia-smi --query-gpu=name,clocks.max.sm,memory.total --format=csv > "$out/gpu.txt" 2>&1
step() {  # name, time limit (s), command...
    local name=$1 limit=$2; shift 2
    echo "== $name ($(date -u +%H:%M:%S))"
    timeout "$limit" "$@" > "$out/$name.txt" 2>&1
    echo "   rc=$? $(tail -n 1 "$out/$name.txt")"
}
case $part in
kernels)
    step registers 200 python3 -m bench.bench_gpu_registers --size 4e6 --out "$out"
    step fast 240 python3 -m bench.bench_gpu_fast --sizes 4e6 --large 0 --out "$out"
    ;;
fast)
    step fast 240 python3 -m bench.bench_gpu_fast --sizes 4e6 --large 0 --out "$out"
    ;;
suite)
    step suite 330 python3 -m bench --device cuda --sizes 1e4 1e5 1e6 --numpy-max 1e5 --no-cold-compile \
        --methods warp-cuda-kernel warp-cuda-fast-kernel warp-cuda warp-cuda-f32 numpy --out "$out/suite"
    step maps 240 python3 -m bench.bench_maps --device cuda:0 --json "$out/maps.json"
    ;;
transfer)  # issue 13 item 3: the pinned, double-buffered pipeline against the old path, with the copy limits
    step transfer 300 python3 -m bench.bench_transfer --device cuda --points 2e7 --json "$out/transfer.json"
    ;;
dense)
    step dense 150 python3 -m bench.bench_dense --device cuda --repeats 3 --json "$out/dense.json"
    step render 120 python3 -m bench.bench_render --device cuda --repeats 3 --json "$out/render.json"
    step stereo 90 python3 -m bench.bench_stereo --device cuda:0 --width 640 --height 480 --depths 128 \
        --loop-depths 0 --json "$out/stereo.json"
    step endtoend 150 python3 -m bench --device cuda --sizes 1e6 1e7 --numpy-max 1e5 --no-cold-compile \
        --methods warp-cuda warp-cuda-f32 numpy --out "$out/endtoend"
    ;;
dask)
    step dask 300 python3 -m bench.bench_dask_gpu --points 1e8 --zarr /tmp --json "$out/dask.json"
    ;;
dask-cpu)  # issue 16 item 5 on the GPU machine's CPU cores: 1e8 points from Zarr, 4 workers against one process
    step dask_cpu 420 python3 -m bench.bench_dask_gpu --cpu-workers 4 --gpus 4 --points 1e8 --sources zarr \
        --zarr /tmp --baseline --json "$out/dask_cpu.json"
    ;;
first)  # one device call (<= 560 s) for issues 13 and 16, most wanted first
    step transfer 130 python3 -m bench.bench_transfer --device cuda --points 1e7 --json "$out/transfer.json"
    step dense 120 python3 -m bench.bench_dense --device cuda --repeats 3 --json "$out/dense.json"
    step render 90 python3 -m bench.bench_render --device cuda --repeats 3 --json "$out/render.json"
    step dask 130 python3 -m bench.bench_dask_gpu --points 3e7 --zarr /tmp --json "$out/dask.json"
    step full_solve 80 python3 -m bench.bench_full_solve --device cuda --points 2e6 --json "$out/full_solve.json"
    ;;
second)  # the rest of the GPU figures, one call (<= 560 s)
    step transfer_2e7 150 python3 -m bench.bench_transfer --device cuda --points 2e7 --json "$out/transfer_2e7.json"
    step dask_1e8 170 python3 -m bench.bench_dask_gpu --points 1e8 --sources memory,memory-cupy --json "$out/dask_1e8.json"
    step stereo 80 python3 -m bench.bench_stereo --device cuda:0 --width 640 --height 480 --depths 128 \
        --loop-depths 8 --json "$out/stereo.json"
    step endtoend 120 python3 -m bench --device cuda --sizes 1e6 1e7 --numpy-max 1e5 --no-cold-compile \
        --methods warp-cuda warp-cuda-f32 numpy --out "$out/endtoend"
    ;;
*) echo "unknown part $part"; exit 2 ;;
esac
tail -n 12 "$out"/*.txt
