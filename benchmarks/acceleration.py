"""Acceleration kinematics benchmark: ``robot.accelerations`` against ``robot.jacobian``.

Prints, for each built-in 6- and 7-joint arm and a batch of 100,000 random states, the
time per state of the accelerations of every frame and the tool (compiled), of the
Jacobian at the tool (the baseline, measured in the same run), and their ratio
(target: accelerations <= 2x the Jacobian).

Run: ``python benchmarks/acceleration.py`` (``--quick`` for a smaller batch).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from kinsim.ik.robot import load_robot


def best_of(fn: Callable[[], Any], repeat: int) -> float:
    """Smallest wall time [s] of ``repeat`` calls."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a batch of 10,000")
    n = 10_000 if ap.parse_args().quick else 100_000
    for name in ("puma560", "stanford", "ur5e", "panda"):
        robot = load_robot(name)
        rng = np.random.default_rng(0)
        q = robot.random_q(n, rng)
        qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
        robot.accelerations(q[:10], qd[:10], qdd[:10])  # compile / load the kernel
        t_acc = best_of(lambda r=robot, a=q, b=qd, c=qdd: r.accelerations(a, b, c), 5)
        t_jac = best_of(lambda r=robot, a=q: r.jacobian(a), 5)
        print(
            f"{name:9s} accelerations (every frame + tool): {t_acc / n * 1e9:6.0f} ns/state; "
            f"jacobian: {t_jac / n * 1e9:6.0f} ns/state; ratio x{t_acc / t_jac:.2f} "
            f"(target <= 2)"
        )


if __name__ == "__main__":
    main()
