"""FK and Jacobian speed of the PUMA 560 on a batch of 200,000 configurations.

Prints nanoseconds per configuration for ``Robot.fk`` and ``Robot.jacobian`` through the
public call (the compiled program of kinsim.model.fastfk once loaded), the compiled kernel
alone (into a reused output: no validation, no allocation), the numpy kernel, and a
straightforward numpy chain of 4x4 matrix products (``np.matmul`` over ``(N, 4, 4)`` link
matrices, the lecture's ``i-1_T_i``), with the ratios, all measured in the same run on the
same inputs (each figure the best of interleaved runs). Every result is checked against
the baseline's before timing, so all compute the same thing. Then the public call on one
thread against every thread numba has (``NUMBA_NUM_THREADS``, by default every core) for
10^4, 10^5 and 10^6 configurations, two ways: calls alternated one by one between the
thread counts (the second core idles for the length of each one-thread call, and a virtual
machine's idle core takes tens of microseconds to wake: what a caller pays who calls now
and then), and steady, each count's calls back to back in blocks, the blocks alternated
(the throughput of a caller who calls in a loop; each block's first call, which wakes the
threads, left out). Then the one-time cost of loading the compiled kernel (numba's import
and its on-disk cache) in a fresh process.

    python benchmarks/fk.py [--n 200000] [--repeat 9]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Callable

import numba
import numpy as np

import kinsim
from kinsim.model import fastfk

FK_TARGET_NS = 100.0
MATMUL_TARGET = 10.0  # kinsim at least this many times faster than the matmul chain
THREADS_TARGET = 1.7  # 2 threads against 1, batches of 10^4 and more


def baseline_links(robot: kinsim.Robot, q: np.ndarray) -> list[np.ndarray]:
    """Modified-DH link matrices ``(N, 4, 4)``, one per joint, filled entry by entry."""
    links = []
    for i, row in enumerate(robot.table.to_modified().rows):
        theta = row.theta + (0.0 if row.is_prismatic else q[:, i])
        d = row.d + (q[:, i] if row.is_prismatic else 0.0)
        ct, st = np.cos(theta), np.sin(theta)
        ca, sa = np.cos(row.alpha), np.sin(row.alpha)
        m = np.zeros((q.shape[0], 4, 4))
        m[:, 0, 0], m[:, 0, 1], m[:, 0, 3] = ct, -st, row.a
        m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3] = st * ca, ct * ca, -sa, -sa * d
        m[:, 2, 0], m[:, 2, 1], m[:, 2, 2], m[:, 2, 3] = st * sa, ct * sa, ca, ca * d
        m[:, 3, 3] = 1.0
        links.append(m)
    return links


def baseline_fk(robot: kinsim.Robot, q: np.ndarray) -> np.ndarray:
    """``base @ A1 @ ... @ An @ tool`` with np.matmul over the batch."""
    table = robot.table.to_modified()
    t = np.broadcast_to(table.base.matrix, (q.shape[0], 4, 4))
    for link in baseline_links(robot, q):
        t = np.matmul(t, link)
    out: np.ndarray = t @ table.tool.matrix
    return out


def baseline_chain(robot: kinsim.Robot, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Frames 1..n (modified DH, joint axes on their z) and the tool pose, by np.matmul."""
    frames = []
    t = np.broadcast_to(robot.table.to_modified().base.matrix, (q.shape[0], 4, 4))
    for link in baseline_links(robot, q):
        t = np.matmul(t, link)
        frames.append(t)
    return frames, t @ robot.table.to_modified().tool.matrix


def baseline_jacobian(robot: kinsim.Robot, q: np.ndarray) -> np.ndarray:
    """Geometric Jacobian from the matmul chain: z_i x (p - o_i) and z_i (np.cross)."""
    frames, tool = baseline_chain(robot, q)
    p = tool[:, :3, 3]
    jac = np.zeros((q.shape[0], 6, robot.dof))
    for j, f in enumerate(frames):
        z, o = f[:, :3, 2], f[:, :3, 3]
        if robot.prismatic[j]:
            jac[:, :3, j] = z
        else:
            jac[:, :3, j] = np.cross(z, p - o)
            jac[:, 3:, j] = z
    return jac


def best_times(fns: dict[str, Callable[[], object]], repeat: int) -> dict[str, float]:
    """Fastest of ``repeat`` runs [s] of each function, the functions taking turns (so a
    burst of other load on the machine hits them alike)."""
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeat):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def steady_times(
    fns: dict[int, Callable[[], object]], repeat: int, rounds: int = 7
) -> dict[int, float]:
    """Fastest call [s] of each thread count's function run ``repeat`` times back to back
    (its first call of a block, which wakes the threads, not counted), the blocks taking
    turns for ``rounds`` rounds."""
    best = dict.fromkeys(fns, float("inf"))
    before = numba.get_num_threads()
    try:
        for _ in range(rounds):
            for count, fn in fns.items():
                numba.set_num_threads(count)
                fn()
                for _ in range(repeat):
                    start = time.perf_counter()
                    fn()
                    best[count] = min(best[count], time.perf_counter() - start)
    finally:
        numba.set_num_threads(before)
    return best


def numpy_kernel(fn: Callable[[], object]) -> Callable[[], object]:
    """``fn`` run with the compiled kernel switched off (the numpy kernel)."""

    def run() -> object:
        os.environ[fastfk.DISABLE_ENV] = "1"
        try:
            return fn()
        finally:
            del os.environ[fastfk.DISABLE_ENV]

    return run


def load_seconds() -> tuple[float, float]:
    """(import kinsim + load the compiled kernel, first 100,000-configuration fk) [s] in a
    fresh process (numba's on-disk cache already filled by this run)."""
    code = (
        "import time, numpy as np\n"
        "t0 = time.perf_counter()\n"
        "import kinsim\n"
        "from kinsim.model import fastfk\n"
        "r = kinsim.load_robot('puma560'); fastfk.kernels()\n"
        "t1 = time.perf_counter()\n"
        "r.fk(np.zeros((100_000, 6)))\n"
        "print(t1 - t0, time.perf_counter() - t1)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    load, first = (float(v) for v in out.stdout.split())
    return load, first


def threads(threads: int, fn: Callable[[], object]) -> Callable[[], object]:
    """``fn`` run on ``threads`` of numba's threads."""

    def run() -> object:
        before = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            return fn()
        finally:
            numba.set_num_threads(before)

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=200_000, help="batch size")
    parser.add_argument("--repeat", type=int, default=9, help="timed runs; the best is kept")
    args = parser.parse_args()

    robot = kinsim.load_robot("puma560")
    q = robot.random_q(args.n, np.random.default_rng(0))
    k = fastfk.kernels()
    if k is None:
        raise SystemExit("numba is not installed: no compiled kernel to time")

    # Same numbers first, then speed.
    fk_np = numpy_kernel(lambda: robot.fk(q))()
    jac_np = numpy_kernel(lambda: robot.jacobian(q))()
    fk_err = np.abs(baseline_fk(robot, q) - fk_np).max()
    compiled_err = np.abs(robot.fk(q) - fk_np).max()
    jac_err = np.abs(baseline_jacobian(robot, q) - robot.jacobian(q)).max()
    assert fk_err < 1e-12, fk_err
    assert compiled_err <= 1e-15, compiled_err
    assert jac_err < 1e-12, jac_err
    assert np.array_equal(robot.jacobian(q), jac_np)

    nthreads = numba.get_num_threads()
    print(f"PUMA 560, batch of {args.n:,} configurations, best of {args.repeat} runs")
    print(
        f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
        f"numba threads {nthreads} (NUMBA_NUM_THREADS), layer {numba.threading_layer()}"
    )
    print(
        f"baseline: numpy np.matmul chain of (N, 4, 4) link matrices; |diff| fk {fk_err:.1e}, "
        f"jacobian {jac_err:.1e}; compiled fk vs numpy kernel {compiled_err:.1e}"
    )
    out_fk = np.empty((args.n, 4, 4))
    out_jac = np.empty((args.n, 6, robot.dof))
    qc = np.ascontiguousarray(q)
    walk = robot.kernel_tables.walk
    jac_program = robot._jacobian_program(False)
    t = best_times(
        {
            "fk": lambda: robot.fk(q),
            "fk kernel": lambda: walk.run(k, qc, out_fk.reshape(args.n, 16)),
            "fk numpy": numpy_kernel(lambda: robot.fk(q)),
            "fk matmul": lambda: baseline_fk(robot, q),
            "jac": lambda: robot.jacobian(q),
            "jac kernel": lambda: jac_program.run(k, qc, out_jac.reshape(args.n, -1)),
            "jac numpy": numpy_kernel(lambda: robot.jacobian(q)),
            "jac matmul": lambda: baseline_jacobian(robot, q),
        },
        args.repeat,
    )
    ns = {name: v / args.n * 1e9 for name, v in t.items()}
    for what, target in (("fk", FK_TARGET_NS), ("jac", None)):
        public, matmul = ns[what], ns[f"{what} matmul"]
        ok = matmul / public >= MATMUL_TARGET and (target is None or public <= target)
        goal = f"<= {target:.0f} ns and " if target else ""
        print(
            f"{'fk' if what == 'fk' else 'jacobian':8s}  public {public:6.1f} ns/config   "
            f"kernel alone {ns[what + ' kernel']:6.1f}   numpy kernel {ns[what + ' numpy']:6.1f}"
            f"   matmul {matmul:7.1f}   x{matmul / public:5.1f} vs matmul, "
            f"x{ns[what + ' numpy'] / public:4.1f} vs numpy kernel   "
            f"target {goal}>= x{MATMUL_TARGET:.0f}: {'PASS' if ok else 'MISS'}"
        )
    one = q[:1].copy()
    one_row = one[0].copy()
    assert np.array_equal(robot.fk(one_row), numpy_kernel(lambda: robot.fk(one_row))())
    t1 = best_times(
        {
            "fk": lambda: robot.fk(one_row),
            "fk numpy": numpy_kernel(lambda: robot.fk(one_row)),
            "fk matmul": lambda: baseline_fk(robot, one),
            "jac": lambda: robot.jacobian(one_row),
            "jac numpy": numpy_kernel(lambda: robot.jacobian(one_row)),
        },
        args.repeat * 200,
    )
    us = {name: v * 1e6 for name, v in t1.items()}
    print(
        f"one configuration a call: fk {us['fk']:.1f} us (numpy kernel {us['fk numpy']:.1f}, "
        f"matmul chain {us['fk matmul']:.1f}: x{us['fk matmul'] / us['fk']:.1f}), jacobian "
        f"{us['jac']:.1f} us (numpy kernel {us['jac numpy']:.1f})"
    )
    print(f"public call on 1 thread against {nthreads} (ns/config)")
    rng = np.random.default_rng(1)
    for n in (10_000, 100_000, 1_000_000):
        qn = robot.random_q(n, rng)
        rep = max(5, args.repeat * 100_000 // n)
        fns: dict[str, Callable[[], object]] = {}
        for name, fn in (("fk", robot.fk), ("jacobian", robot.jacobian)):
            fns[f"{name} 1"] = threads(1, lambda fn=fn, qn=qn: fn(qn))
            fns[f"{name} N"] = threads(nthreads, lambda fn=fn, qn=qn: fn(qn))
        tn = best_times(fns, rep)
        for name, fn in (("fk", robot.fk), ("jacobian", robot.jacobian)):
            one, many = tn[f"{name} 1"] / n * 1e9, tn[f"{name} N"] / n * 1e9
            steady = steady_times(
                {1: lambda fn=fn, qn=qn: fn(qn), nthreads: lambda fn=fn, qn=qn: fn(qn)},
                max(3, rep // 7),
            )
            s_one, s_many = steady[1] / n * 1e9, steady[nthreads] / n * 1e9
            ok = s_one / s_many >= THREADS_TARGET
            print(
                f"  {name:8s} {n:>9,}: alternated call by call: 1 thread {one:6.1f}   "
                f"{nthreads} threads {many:6.1f}   x{one / many:4.2f};   steady: 1 thread "
                f"{s_one:6.1f}   {nthreads} threads {s_many:6.1f}   x{s_one / s_many:4.2f}   "
                f"target >= x{THREADS_TARGET} (steady): {'PASS' if ok else 'MISS'}"
            )
    load, first = load_seconds()
    print(
        f"fresh process: import kinsim + load the compiled kernel {load:.2f} s, then the "
        f"first fk of 100,000 {first * 1e3:.1f} ms"
    )


if __name__ == "__main__":
    main()
