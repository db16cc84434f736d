"""Acceleration kinematics benchmark: ``robot.accelerations`` against numpy and one thread.

For each built-in 6- and 7-joint arm and a batch of 100,000 random states: the time per
state of the accelerations of every frame and the tool through the public call, of the
compiled kernel alone (reused output, no validation), of a numpy baseline (the same
recursion vectorised over the batch, frames from an ``np.matmul`` chain, ``np.cross``),
and of ``robot.jacobian`` (the reference of earlier releases, target: accelerations <= 2x
the Jacobian), measured in the same run (best of interleaved runs); the baseline's numbers
are checked against kinsim's first. Then the public call on 1 thread against every thread
numba has (``NUMBA_NUM_THREADS``) for 10^4, 10^5 and 10^6 PUMA states (target >= x1.7).

Run: ``python benchmarks/acceleration.py`` (``--quick`` for a smaller batch).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fk import baseline_chain, best_times, threads

from kinsim.ik.robot import Robot, load_robot
from kinsim.model import accel_kernels

MATMUL_TARGET = 10.0
THREADS_TARGET = 1.7


def baseline_accelerations(
    robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """``[a; dw]`` of the tool ``(N, 6)``: the recursion of accel_kernels in numpy."""
    frames, tool = baseline_chain(robot, q)
    n = q.shape[0]
    w, dw, acc = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    o_prev = np.broadcast_to(robot.table.to_modified().base.matrix[:3, 3], (n, 3))
    for j, f in enumerate(frames):
        z, o = f[:, :3, 2], f[:, :3, 3]
        r = o - o_prev
        acc = acc + np.cross(dw, r) + np.cross(w, np.cross(w, r))
        s = np.cross(w, z)
        if robot.prismatic[j]:
            acc = acc + qdd[:, j : j + 1] * z + 2.0 * qd[:, j : j + 1] * s
        else:
            dw = dw + qdd[:, j : j + 1] * z + qd[:, j : j + 1] * s
            w = w + qd[:, j : j + 1] * z
        o_prev = o
    r = tool[:, :3, 3] - o_prev
    a_tool = acc + np.cross(dw, r) + np.cross(w, np.cross(w, r))
    return np.concatenate([a_tool, dw], axis=1)


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a batch of 10,000")
    n = 10_000 if ap.parse_args().quick else 100_000
    nthreads = numba.get_num_threads()
    print(
        f"batch of {n:,} states; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} "
        f"cores; numba threads {nthreads}"
    )
    for name in ("puma560", "stanford", "ur5e", "panda"):
        robot = load_robot(name)
        rng = np.random.default_rng(0)
        q = robot.random_q(n, rng)
        qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
        got = robot.accelerations(q, qd, qdd)[:, -1]
        err = np.abs(baseline_accelerations(robot, q, qd, qdd) - got).max()
        assert err < 1e-9, err
        robot.accelerations(q[:10], qd[:10], qdd[:10])
        consts = robot._accel
        assert consts is not None
        out = np.empty((n, robot.dof + 2, 6))
        t = best_times(
            {
                "public": lambda r=robot, a=q, b=qd, c=qdd: r.accelerations(a, b, c),
                "kernel": lambda a=q, b=qd, c=qdd, k=consts, o=out: accel_kernels.accelerations(
                    *k, a, b, c, o
                ),
                "numpy": lambda r=robot, a=q, b=qd, c=qdd: baseline_accelerations(r, a, b, c),
                "jacobian": lambda r=robot, a=q: r.jacobian(a),
            },
            5,
        )
        ns = {k: v / n * 1e9 for k, v in t.items()}
        ratio = ns["numpy"] / ns["public"]
        print(
            f"{name:9s} accelerations (every frame + tool): public {ns['public']:6.0f} ns/state"
            f"   kernel alone {ns['kernel']:6.0f}   numpy {ns['numpy']:6.0f}   "
            f"x{ratio:5.1f} vs numpy (target >= x{MATMUL_TARGET:.0f}: "
            f"{'PASS' if ratio >= MATMUL_TARGET else 'MISS'});   jacobian {ns['jacobian']:5.0f}"
            f", x{ns['public'] / ns['jacobian']:.2f} (target <= 2)"
        )
    robot = load_robot("puma560")
    rng = np.random.default_rng(1)
    print(f"public call on 1 thread against {nthreads} (ns/state, best of interleaved runs)")
    for m in (10_000, 100_000, 1_000_000):
        q = robot.random_q(m, rng)
        qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
        call = lambda a=q, b=qd, c=qdd: robot.accelerations(a, b, c)  # noqa: E731
        tn = best_times({"1": threads(1, call), "N": threads(nthreads, call)}, max(3, 10**6 // m))
        one, many = tn["1"] / m * 1e9, tn["N"] / m * 1e9
        print(
            f"  {m:>9,}: 1 thread {one:6.1f}   {nthreads} threads {many:6.1f}   "
            f"x{one / many:4.2f}   target >= x{THREADS_TARGET}: "
            f"{'PASS' if one / many >= THREADS_TARGET else 'MISS'}"
        )


if __name__ == "__main__":
    main()
