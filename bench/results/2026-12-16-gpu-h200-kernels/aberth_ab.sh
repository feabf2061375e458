#!/usr/bin/env bash
# one-off record: the full solve on the GPU with the Aberth of before 2026-12-16 (old) and after (new), same points.
# Needs the old file first: git show f72ca91:kernels/roots.py > bench/_old_roots.py.txt; run from the repository root.
out=$1; mkdir -p $out
export WARP_CACHE_PATH=/tmp/cudacache PYTHONUNBUFFERED=1
for v in new old; do
  rm -rf /tmp/ab_$v && mkdir -p /tmp/ab_$v && cp -r quadproj /tmp/ab_$v/ && cp -r kernels /tmp/ab_$v/quadproj/kernels
  [ $v = old ] && cp bench/_old_roots.py.txt /tmp/ab_$v/quadproj/kernels/roots.py
  (cd /tmp/ab_$v && PYTHONPATH=/tmp/ab_$v:$PYTHONPATH timeout 100 python3 - <<'PY'
import time, numpy as np, warp as wp, quadproj
from quadproj.forward import forward_project_warp
from quadproj.groundtruth import trace_backward
import os
cases = {"hyperboloid": (quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), (0.2, 0.3, 2.0)),
         "sphere": (quadproj.Mirror.sphere(1.0), (0.3, 0.2, 3.0)),
         "paraboloid_concave": (quadproj.Mirror.paraboloid(0.5, z_max=2.0), (0.3, 0.1, 4.0))}
for name, (m, cop) in cases.items():
    pts, _ = trace_backward(m, cop, 4000000, seed=0)
    p = wp.array(pts, dtype=wp.vec3d, device="cuda:0")
    t = time.perf_counter(); forward_project_warp(p, cop, m, fast_path=False); wp.synchronize(); first = time.perf_counter() - t
    ts = []
    for _ in range(5):
        t = time.perf_counter(); r = forward_project_warp(p, cop, m, fast_path=False); wp.synchronize(); ts.append(time.perf_counter() - t)
    mp = r["mirror_points"].numpy()
    np.save(f"/tmp/ab_{os.path.basename(os.getcwd())}_{name}.npy", mp)
    print(f"{os.getcwd()} {name} full solve {len(pts)/np.median(ts):.3g} pts/s first {first:.1f}s", flush=True)
PY
  ) 2>&1 | grep -v "^Module\|^Warp\|^   " | tee -a $out/aberth_ab.txt
done
python3 -c "
import numpy as np
for n in ['hyperboloid','sphere','paraboloid_concave']:
    a=np.load(f'/tmp/ab_ab_new_{n}.npy'); b=np.load(f'/tmp/ab_ab_old_{n}.npy')
    print(n, 'same NaN', np.array_equal(np.isnan(a),np.isnan(b)), 'max diff', np.nanmax(np.abs(a-b)))" | tee -a $out/aberth_ab.txt
