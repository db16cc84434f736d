"""FK and Jacobian speed of the PUMA 560 on a batch of 100,000 configurations.

Prints nanoseconds per configuration for ``Robot.fk`` and ``Robot.jacobian`` and the ratio
against a straightforward numpy chain of 4x4 matrix products (``np.matmul`` over
``(N, 4, 4)`` link matrices, the lecture's ``i-1_T_i``), measured in the same run on the
same inputs. The baseline's results are checked against kinsim's before timing, so both
compute the same thing.

    python benchmarks/fk.py [--n 100000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

import kinsim

FK_TARGET_NS = 300.0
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=100_000, help="batch size")
    parser.add_argument("--repeat", type=int, default=7, help="timed runs; the best is kept")
    args = parser.parse_args()

    robot = kinsim.load_robot("puma560")
    q = robot.random_q(args.n, np.random.default_rng(0))

    # Same numbers first, then speed.
    fk_err = np.abs(baseline_fk(robot, q) - robot.fk(q)).max()
    jac_err = np.abs(baseline_jacobian(robot, q) - robot.jacobian(q)).max()
    assert fk_err < 1e-12, fk_err
    assert jac_err < 1e-12, jac_err

    rows = [
        ("fk", lambda: robot.fk(q), lambda: baseline_fk(robot, q), FK_TARGET_NS),
        ("jacobian", lambda: robot.jacobian(q), lambda: baseline_jacobian(robot, q), JAC_TARGET_NS),
    ]
    print(f"PUMA 560, batch of {args.n:,} configurations, best of {args.repeat} runs")
    print(
        f"baseline: numpy np.matmul chain of (N, 4, 4) link matrices; |diff| fk {fk_err:.1e}, "
        f"jacobian {jac_err:.1e}"
    )
    for name, fn, base, target in rows:
        t_kinsim = best_time(fn, args.repeat) / args.n * 1e9
        t_base = best_time(base, args.repeat) / args.n * 1e9
        verdict = "PASS" if t_kinsim <= target else "MISS"
        print(
            f"{name:<9} kinsim {t_kinsim:8.1f} ns/config   baseline {t_base:8.1f} ns/config   "
            f"speed-up x{t_base / t_kinsim:5.2f}   target <= {target:.0f} ns: {verdict}"
        )


if __name__ == "__main__":
    main()
