"""IK benchmark: closed-form PUMA 560 throughput and numeric IK solve rate and time.

Prints, for figures measured in this run on this machine:

* closed-form PUMA 560, all eight branches, a batch of 10,000 poses (whole pipeline:
  closed form, 2 pi wrapping, FK verification) and the closed-form kernel alone; baseline:
  the same solver called once per pose in a Python loop;
* numeric IK (batched LM with restarts) for the PUMA 560, UR5e and Panda on 1,000 random
  reachable poses (FK of random in-limit configurations): solve rate to 1e-9 m / 1e-9 rad
  within the limits and mean time per pose; baseline: a straightforward per-pose numpy
  damped-least-squares loop with random restarts, on a subset;
* roboticstoolbox-python's ``ikine_LM`` on the same poses when it is importable.

Run: ``python benchmarks/ik.py`` (``--quick`` for smaller sizes).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from kinsim.ik import solve_batch
from kinsim.ik.closed import closed_form
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.transforms import pose_error


def best_of(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Smallest wall time [s] of ``repeat`` calls, and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def dls_loop(
    robot: Robot, targets: np.ndarray, seed: int = 0, restarts: int = 5, iters: int = 50
) -> tuple[float, float]:
    """Baseline: per-pose DLS (fixed damping, random restarts). Returns rate, s per pose."""
    rng = np.random.default_rng(seed)
    solved = 0
    t0 = time.perf_counter()
    for t in targets:
        for _ in range(restarts):
            q = robot.random_q(1, rng)[0]
            ok = False
            for _ in range(iters):
                f = robot.fk(q)
                e = np.empty(6)
                e[:3] = t[:3, 3] - f[:3, 3]
                r = t[:3, :3] @ f[:3, :3].T
                e[3:] = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
                if np.linalg.norm(e[:3]) < 1e-11 and np.linalg.norm(e[3:]) < 1e-11:
                    ok = True
                    break
                j = robot.jacobian(q)
                q = q + j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(6), e)
            if ok and robot.within_limits(q):
                err = pose_error(robot.fk(q), t)
                if err.position <= 1e-9 and err.rotation <= 1e-9:
                    solved += 1
                    break
    return solved / len(targets), (time.perf_counter() - t0) / len(targets)


def rtb_ikine(robot: Robot, targets: np.ndarray) -> tuple[float, float] | str:
    """roboticstoolbox ``ikine_LM`` on kinsim's own table: rate, s per pose; or why not."""
    try:
        import roboticstoolbox as rtb  # type: ignore[import-not-found]
        from spatialmath import SE3  # type: ignore[import-not-found]
    except ImportError:
        return "roboticstoolbox-python not importable: skipped"
    table = robot.table
    links = []
    for r in table.rows:
        kind = {
            ("modified", False): rtb.RevoluteMDH,
            ("modified", True): rtb.PrismaticMDH,
            ("standard", False): rtb.RevoluteDH,
            ("standard", True): rtb.PrismaticDH,
        }[(table.convention.value, r.is_prismatic)]
        if r.is_prismatic:
            links.append(
                kind(alpha=r.alpha, a=r.a, theta=r.theta, offset=r.d, qlim=[r.lower, r.upper])
            )
        else:
            links.append(kind(alpha=r.alpha, a=r.a, d=r.d, offset=r.theta, qlim=[r.lower, r.upper]))
    model = rtb.DHRobot(links, name=table.name)
    model.base = SE3(table.base.matrix, check=False)
    model.tool = SE3(table.tool.matrix, check=False)
    # Same reference: the rtb model must reproduce kinsim's FK before its IK is compared.
    q = robot.random_q(1, np.random.default_rng(0))[0]
    if not np.allclose(model.fkine(q).A, robot.fk(q), atol=1e-9):
        return "roboticstoolbox model of this table disagrees with kinsim's FK: skipped"
    solved = 0
    t0 = time.perf_counter()
    for t in targets:
        sol = model.ikine_LM(SE3(t, check=False), tol=1e-18, joint_limits=True)
        if sol.success and robot.within_limits(sol.q):
            err = pose_error(robot.fk(sol.q), t)
            solved += bool(err.position <= 1e-9 and err.rotation <= 1e-9)
    return solved / len(targets), (time.perf_counter() - t0) / len(targets)


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller batches (a smoke run)")
    args = ap.parse_args()
    n_closed = 2000 if args.quick else 10_000
    n_numeric = 200 if args.quick else 1000
    n_base = 10 if args.quick else 30
    rng = np.random.default_rng(42)

    print("== closed-form PUMA 560, all 8 branches")
    puma = load_robot("puma560")
    targets = puma.fk(puma.random_q(n_closed, rng))
    form = closed_form(puma)
    assert form is not None
    solve_batch(puma, targets[:10])  # warm-up
    t_full, batch = best_of(lambda: solve_batch(puma, targets), 5)
    t_kernel, _ = best_of(lambda: form.solve(targets, None), 5)
    sub = targets[:500]
    t_loop, _ = best_of(lambda: [solve_batch(puma, t[None]) for t in sub], 1)
    per_loop = t_loop / len(sub)
    print(
        f"batch of {n_closed}: pipeline {t_full * 1e3:.1f} ms = {n_closed / t_full:,.0f} poses/s "
        f"({t_full / n_closed * 1e6:.2f} us/pose; target >= 200,000 poses/s); "
        f"kernel alone {n_closed / t_kernel:,.0f} poses/s ({t_kernel / n_closed * 1e6:.2f} us/pose)"
    )
    print(
        f"  all reachable: {bool(batch.reachable.all())}, solutions verified "
        f"{int(batch.exists.sum())}/{batch.exists.size}; baseline (same solver, one call per "
        f"pose, {len(sub)} poses): {per_loop * 1e6:.0f} us/pose; batched speed-up "
        f"x{per_loop / (t_full / n_closed):.0f}"
    )

    print(f"== numeric IK (batched LM + restarts), {n_numeric} random reachable poses")
    for name in ("puma560", "ur5e", "panda"):
        robot = load_robot(name)
        targets = robot.fk(robot.random_q(n_numeric, np.random.default_rng(7)))
        t_num, b = best_of(lambda r=robot, t=targets: solve_batch(r, t, method="numeric"), 3)
        ok = b.valid[:, 0]
        err = pose_error(robot.fk(b.q[ok, 0]), targets[ok])
        worst = (float(err.position.max()), float(err.rotation.max())) if ok.any() else (0, 0)
        per = t_num / n_numeric
        print(
            f"{name:8s}: solved {ok.mean() * 100:.1f}% (target >= 99.5%), {per * 1e6:.0f} us/pose "
            f"batched (target <= 200 us); worst residual {worst[0]:.1e} m, {worst[1]:.1e} rad"
        )
        rate_b, per_b = dls_loop(robot, targets[:n_base])
        print(
            f"          baseline per-pose numpy DLS loop ({n_base} poses): solved "
            f"{rate_b * 100:.0f}%, {per_b * 1e6:.0f} us/pose; ratio x{per_b / per:.1f}"
        )
        rtb = rtb_ikine(robot, targets)
        if isinstance(rtb, str):
            print(f"          {rtb}")
        else:
            print(
                f"          roboticstoolbox ikine_LM: solved {rtb[0] * 100:.1f}%, "
                f"{rtb[1] * 1e6:.0f} us/pose; time ratio x{rtb[1] / per:.1f}"
            )


if __name__ == "__main__":
    main()
