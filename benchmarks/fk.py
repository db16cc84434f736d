"""FK and Jacobian speed of the PUMA 560 on a batch of 100,000 configurations.

Prints nanoseconds per configuration for ``Robot.fk`` (numpy kernel, and the compiled
numba kernel of kinsim.model.fastfk once loaded) and ``Robot.jacobian``, and the ratios
against a straightforward numpy chain of 4x4 matrix products (``np.matmul`` over
``(N, 4, 4)`` link matrices, the lecture's ``i-1_T_i``) and against the numpy kernel,
measured in the same run on the same inputs. Every result is checked against the
baseline's before timing, so all compute the same thing. Also the one-time cost of
loading the compiled kernel (numba's import and its on-disk cache) in a fresh process.

    python benchmarks/fk.py [--n 100000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np

import kinsim
from kinsim.model import fastfk

FK_TARGET_NS = 100.0
JAC_TARGET_NS = 1000.0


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


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Fastest of ``repeat`` runs [s] (the least disturbed by other load on the machine)."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=100_000, help="batch size")
    parser.add_argument("--repeat", type=int, default=7, help="timed runs; the best is kept")
    args = parser.parse_args()

    robot = kinsim.load_robot("puma560")
    q = robot.random_q(args.n, np.random.default_rng(0))
    if fastfk.kernels() is None:
        raise SystemExit("numba is not installed: no compiled kernel to time")

    # Same numbers first, then speed.
    fk_np = numpy_kernel(lambda: robot.fk(q))()
    fk_err = np.abs(baseline_fk(robot, q) - fk_np).max()
    compiled_err = np.abs(robot.fk(q) - fk_np).max()
    jac_err = np.abs(baseline_jacobian(robot, q) - robot.jacobian(q)).max()
    assert fk_err < 1e-12, fk_err
    assert compiled_err <= 1e-15, compiled_err
    assert jac_err < 1e-12, jac_err

    print(f"PUMA 560, batch of {args.n:,} configurations, best of {args.repeat} runs")
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(
        f"baseline: numpy np.matmul chain of (N, 4, 4) link matrices; |diff| fk {fk_err:.1e}, "
        f"jacobian {jac_err:.1e}; compiled fk vs numpy kernel {compiled_err:.1e}"
    )
    t_base = best_time(lambda: baseline_fk(robot, q), args.repeat) / args.n * 1e9
    t_numpy = best_time(numpy_kernel(lambda: robot.fk(q)), args.repeat) / args.n * 1e9
    t_comp = best_time(lambda: robot.fk(q), args.repeat) / args.n * 1e9
    verdict = "PASS" if t_comp <= FK_TARGET_NS else "MISS"
    print(
        f"fk        compiled {t_comp:7.1f} ns/config   numpy kernel {t_numpy:7.1f}   "
        f"matmul {t_base:7.1f}   x{t_numpy / t_comp:4.2f} vs numpy kernel, "
        f"x{t_base / t_comp:5.2f} vs matmul   target <= {FK_TARGET_NS:.0f} ns: {verdict}"
    )
    t_jac = best_time(lambda: robot.jacobian(q), args.repeat) / args.n * 1e9
    t_jbase = best_time(lambda: baseline_jacobian(robot, q), args.repeat) / args.n * 1e9
    verdict = "PASS" if t_jac <= JAC_TARGET_NS else "MISS"
    print(
        f"jacobian  kinsim   {t_jac:7.1f} ns/config   matmul {t_jbase:7.1f}   "
        f"x{t_jbase / t_jac:5.2f}   target <= {JAC_TARGET_NS:.0f} ns: {verdict}"
    )
    load, first = load_seconds()
    print(
        f"fresh process: import kinsim + load the compiled kernel {load:.2f} s, then the "
        f"first fk of 100,000 {first * 1e3:.1f} ms"
    )


if __name__ == "__main__":
    main()
