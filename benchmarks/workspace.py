"""Workspace map speed and memory: a 10^7-sample PUMA 560 map (target <= 10 s on 2 cores).

Prints, measured in the same run:
* the wall time of ``kinsim.workspace_map(puma560, samples=10**7, voxel=0.02)`` (the
  compiled kernel loaded first, as ``kinsim workspace`` does), ns per sample, and the
  same per-sample time of the map with the numpy kernel (the fallback; 10^6 samples) as
  the baseline ratio;
* peak memory (resident set) of fresh processes mapping 10^6 and 10^7 samples: streaming
  keeps it flat in the sample count (the grid and one chunk);
* the other built-ins' default maps, for scale.

    python benchmarks/workspace.py [--samples 10000000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import kinsim
from kinsim.model import fastfk
from kinsim.workspace.build import workspace_map

TARGET_S = 10.0


def best(fn: object, repeat: int) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def peak_rss_mb(samples: int) -> float:
    """Peak resident memory [MB] of a fresh process mapping the PUMA 560 at ``samples``."""
    code = (
        "import resource, kinsim\n"
        "from kinsim.workspace.build import workspace_map\n"
        f"workspace_map(kinsim.load_robot('puma560'), samples={samples}, voxel=0.02)\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip()) / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=10_000_000)
    parser.add_argument("--repeat", type=int, default=3, help="timed runs; the best is kept")
    args = parser.parse_args()
    if fastfk.kernels() is None:
        raise SystemExit("numba is not installed: no compiled kernel to time")
    robot = kinsim.load_robot("puma560")
    workspace_map(robot, samples=100_000, voxel=0.02)  # loads every kernel once
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    t_map = best(lambda: workspace_map(robot, samples=args.samples, voxel=0.02), args.repeat)
    os.environ[fastfk.DISABLE_ENV] = "1"
    base_n = max(1, args.samples // 10)
    t_base = best(lambda: workspace_map(robot, samples=base_n, voxel=0.02), 1)
    del os.environ[fastfk.DISABLE_ENV]
    per, per_base = t_map / args.samples * 1e9, t_base / base_n * 1e9
    verdict = "PASS" if t_map <= TARGET_S else "MISS"
    wmap = workspace_map(robot, samples=args.samples, voxel=0.02)
    s = wmap.summary()
    print(
        f"puma560 map, {args.samples:,} samples, voxel 20 mm ({s['reachable_voxels']:,} "
        f"reached of {wmap.grid.size:,}): {t_map:.2f} s = {per:.0f} ns/sample; numpy "
        f"kernel {per_base:.0f} ns/sample (x{per_base / per:.2f}); target <= {TARGET_S:.0f} s: "
        f"{verdict}"
    )
    print(
        f"  volume {s['volume_m3']:.3f} m^3, max reach {s['max_reach_m']:.4f} m, branches "
        + ", ".join(f"{k}: {100 * v:.1f}%" for k, v in s["branch_fractions"].items())
    )
    small, large = peak_rss_mb(args.samples // 10), peak_rss_mb(args.samples)
    print(
        f"peak memory (fresh process): {small:.0f} MB at {args.samples // 10:,} samples, "
        f"{large:.0f} MB at {args.samples:,} (x{large / small:.2f} for 10x the samples)"
    )
    for name in ("planar_3r", "planar_rpr", "stanford", "ur5e", "panda", "fivebar", "doggy"):
        mech = kinsim.load_mechanism(name)
        start = time.perf_counter()
        m = workspace_map(mech)
        wall = time.perf_counter() - start
        sm = m.summary()
        measure = f"{sm['volume_m3']:.3f} m^3" if "volume_m3" in sm else f"{sm['area_m2']:.3f} m^2"
        print(
            f"  {name:<11} default map: {m.samples:>10,} samples, voxel "
            f"{m.grid.voxel * 1e3:6.2f} mm, {measure}, {wall:5.2f} s"
        )


if __name__ == "__main__":
    main()
