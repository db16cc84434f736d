"""IK benchmark: kinsim against EAIK, ik-geo and Robotics Toolbox, same poses, one run.

Prints, for figures measured in this run on this machine (ratios are against kinsim in
the same run):

* one pose per call, every branch, verified: ``robot.ik(T)`` for the PUMA 560 (Robotics
  Toolbox's own standard-DH table, loaded as a kinsim model), the Stanford arm and the
  UR5e; EAIK ``IK`` and ik-geo ``get_ik`` on the same arm (built from kinsim's axis lines,
  their FK checked against kinsim's first); RTB's analytic ``ikine_a`` (PUMA only, called
  once per branch: eight calls) and its C++ ``ik_LM`` (one solution a call);
* batched: ``robot.ik_batch`` of 10,000 poses (both cores, and one) against EAIK's
  ``IK_batched``;
* numeric IK (Levenberg-Marquardt with restarts) for the Panda and the UR5e: batched, and
  one pose per call.

Each tool's result is checked here with kinsim's DH forward kinematics: "verified" counts
solutions within 1e-9 m and 1e-9 rad of the target, "found" the poses whose generating
configuration is among the solutions. Tolerances as the tools state them: kinsim verifies
every returned solution to 1e-9 m / 1e-9 rad; EAIK and ik-geo return closed-form values
without a residual check (least-squares flags only); RTB ``ikine_a`` and ``ik_LM`` accept a
residual below ``tol`` (default 1e-6, on ``E = e^T e / 2``: a position error up to
~1.4e-3 m; also run at 1e-20, ~1.4e-10 m). RTB 1.5's ``ik_LM`` applies a table's tool
transform twice, so it is given ``T @ tool`` (its answers then reach ``T``).

Peers are benchmark-only extras (``pip install .[bench]``); a missing one is skipped.
Run: ``python benchmarks/ik.py`` (``--quick`` for smaller sizes).
"""

from __future__ import annotations

import argparse
import importlib
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from kinsim.ik import solve_batch
from kinsim.ik.closed_form.poe import axes_of, classify, offsets
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.dh import DHRow, DHTable, JointType
from kinsim.model.transforms import FloatArray, pose_error

TOL = 1e-9


def best_of(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Smallest wall time [s] of ``repeat`` calls, and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def optional(name: str) -> Any | None:
    """The module, or None when it is not installed."""
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def rtb_puma_table() -> Robot:
    """Robotics Toolbox for Python's Puma560 (standard DH), written as a kinsim table."""
    geo = (
        (90, 0.0, 0.67183, -160, 160),
        (0, 0.4318, 0.0, -45, 225),
        (-90, 0.0203, 0.15005, -225, 45),
        (90, 0.0, 0.4318, -110, 170),
        (-90, 0.0, 0.0, -100, 100),
        (0, 0.0, 0.0, -266, 266),
    )
    deg = math.pi / 180
    rows = tuple(
        DHRow(JointType.REVOLUTE, al * deg, a, d, 0.0, lo * deg, hi * deg)
        for al, a, d, lo, hi in geo
    )
    return Robot(DHTable("rtb_puma560", "standard", rows))


def check(robot: Robot, q_sets: list[FloatArray], targets: FloatArray, q0: FloatArray) -> str:
    """Verified solutions, worst residual and originals found, by kinsim's DH FK."""
    verified = total = found = 0
    worst = 0.0
    for qs, t, orig in zip(q_sets, targets, q0, strict=True):
        qs = np.asarray(qs, dtype=float).reshape(-1, robot.dof)
        if not len(qs):
            continue
        err = pose_error(robot.fk(qs), t)
        res = np.maximum(err.position, err.rotation)
        worst = max(worst, float(res.max()))
        total += len(qs)
        verified += int((res <= TOL).sum())
        d = qs - orig
        d = np.where(robot.prismatic, d, np.remainder(d + np.pi, 2 * np.pi) - np.pi)
        found += bool((np.abs(d).max(axis=1) < 1e-6).any())
    return (
        f"{verified}/{total} solutions verified to 1e-9 (worst residual {worst:.1e}); "
        f"original found {found}/{len(targets)}"
    )


def hp_model(robot: Robot) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Axis directions ``H (6, 3)``, offsets ``P (7, 3)`` and the tool's rotation at zero,
    as EAIK and ik-geo take them (their tool frame is the world-aligned last frame)."""
    axes = axes_of(robot)
    shape = classify(axes)
    return axes.h, offsets(axes, shape.points), axes.tool[:3, :3]


def to_peer(targets: FloatArray, r_tool0: FloatArray) -> FloatArray:
    """Targets with the tool's zero rotation taken out (the peers' tool convention)."""
    out = targets.copy()
    out[:, :3, :3] = targets[:, :3, :3] @ r_tool0.T
    return out


def interleaved(
    calls: list[Callable[[FloatArray], Any]], args: list[list[Any]], rounds: int
) -> list[float]:
    """Seconds a call of each of ``calls`` on its ``args``, measured in turn over chunks of
    30 calls for ``rounds`` rounds: each chunk's best, summed (a busy machine slows a
    chunk of both, not one tool's whole run)."""
    n = len(args[0])
    best = [[math.inf] * len(range(0, n, 30)) for _ in calls]
    for _ in range(rounds):
        for c, (call, a) in enumerate(zip(calls, args, strict=True)):
            for i, start in enumerate(range(0, n, 30)):
                chunk = a[start : start + 30]
                t0 = time.perf_counter()
                for x in chunk:
                    call(x)
                best[c][i] = min(best[c][i], time.perf_counter() - t0)
    return [sum(b) / n for b in best]


def read(sol: Any) -> tuple[FloatArray, tuple[str, ...]]:
    """The solutions and their branch labels of a kinsim result (made on first access)."""
    return sol.q, sol.branches


def single_pose(name: str, robot: Robot, n: int, rng: np.random.Generator, rounds: int) -> None:
    """One target per call, all branches; kinsim and EAIK also measured interleaved."""
    q0 = robot.random_q(n, rng)
    targets = robot.fk(q0)
    robot.ik(targets[0])  # warm-up (compilation, cache)
    t_k, sols = best_of(lambda: [robot.ik(t) for t in targets], 3)
    per_k = t_k / n
    print(
        f"{name:9s} kinsim robot.ik: {per_k * 1e6:6.1f} us/call ({sols[0].method}); "
        f"{check(robot, [s.all_q for s in sols], targets, q0)}"
    )
    h, p, r0 = hp_model(robot)
    peer_t = to_peer(targets, r0)
    eaik = optional("eaik.IK_HP")
    if eaik is not None and not robot.prismatic.any():
        model = eaik.HPRobot(h, p)
        if np.allclose(model.fwdKin(q0[0]), peer_t[0], atol=1e-9):
            model.IK(peer_t[0])
            t_e, out = best_of(lambda: [model.IK(t) for t in peer_t], 3)
            print(
                f"          EAIK IK: {t_e / n * 1e6:6.1f} us/call, kinsim/EAIK x"
                f"{per_k / (t_e / n):.2f}; {check(robot, [o.Q for o in out], targets, q0)}"
            )
            k, e = interleaved([robot.ik, model.IK], [list(targets), list(peer_t)], rounds)
            print(
                f"          interleaved, best of {rounds} rounds a chunk of 30: kinsim "
                f"{k * 1e6:.2f} us/call, EAIK {e * 1e6:.2f}: kinsim/EAIK x{k / e:.2f}"
            )
            # kinsim's result makes its arrays and labels on first access: the same calls
            # with the solutions read (kinsim's q and branch labels, EAIK's Q).
            k, e = interleaved(
                [lambda t: read(robot.ik(t)), lambda t: model.IK(t).Q],
                [list(targets), list(peer_t)],
                rounds,
            )
            print(
                f"          the same, solutions read (kinsim q and branches, EAIK Q): kinsim "
                f"{k * 1e6:.2f} us/call, EAIK {e * 1e6:.2f}: kinsim/EAIK x{k / e:.2f}"
            )
        else:
            print("          EAIK: its FK of this model disagrees with kinsim's: skipped")
    elif eaik is None:
        print("          EAIK not installed: skipped")
    ikg = optional("ik_geo")
    kind = {
        "spherical_wrist_parallel": "spherical_two_parallel",
        "spherical_wrist_intersecting": "spherical_two_intersecting",
        "three_parallel": "three_parallel_two_intersecting",
    }.get(classify(axes_of(robot)).family)
    if ikg is not None and kind is not None:
        model = getattr(ikg.Robot, kind)(h.tolist(), p.tolist())
        args = [(t[:3, :3].T.tolist(), t[:3, 3].tolist()) for t in peer_t]
        t_g, out = best_of(lambda: [model.get_ik(r, x) for r, x in args], 3)
        qs = [np.array([s[0] for s in o]) for o in out]
        print(
            f"          ik-geo get_ik: {t_g / n * 1e6:6.1f} us/call, kinsim/ik-geo x"
            f"{per_k / (t_g / n):.2f}; {check(robot, qs, targets, q0)}"
        )
    elif ikg is None:
        print("          ik-geo not installed: skipped")
    rtb_single(name, robot, targets, q0, per_k)


def rtb_model(robot: Robot) -> Any | None:
    """A Robotics Toolbox DHRobot of ``robot``'s table (FK checked), or None."""
    rtb = optional("roboticstoolbox")
    sm = optional("spatialmath")
    if rtb is None or sm is None:
        return None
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
    model.base = sm.SE3(table.base.matrix, check=False)
    model.tool = sm.SE3(table.tool.matrix, check=False)
    q = robot.random_q(1, np.random.default_rng(0))[0]
    if not np.allclose(model.fkine(q).A, robot.fk(q), atol=1e-9):
        return None
    if not table.base.is_identity:
        return None  # ik_LM's handling of a base is not checked here
    # RTB 1.5's C++ ik_LM applies a DHRobot's tool twice (measured: the solution of T lands
    # one tool offset away); it is given T @ tool so that its answer reaches T.
    return model


def rtb_single(name: str, robot: Robot, targets: FloatArray, q0: FloatArray, per_k: float) -> None:
    """RTB's analytic ikine_a (PUMA: eight calls for eight branches) and C++ ik_LM."""
    rtb = optional("roboticstoolbox")
    sm = optional("spatialmath")
    if rtb is None or sm is None:
        print("          roboticstoolbox-python not installed: skipped")
        return
    n = len(targets)
    if name == "puma560":
        puma = rtb.models.DH.Puma560()
        if np.allclose(puma.fkine(q0[0]).A, targets[0], atol=1e-9):
            poses = [sm.SE3(t, check=False) for t in targets]
            configs = [a + b + c for a in "lr" for b in "ud" for c in "nf"]

            def analytic() -> list[FloatArray]:
                out = []
                for pose in poses:
                    sols = [puma.ikine_a(pose, config=c) for c in configs]
                    out.append(np.array([s.q for s in sols if s.success]))
                return out

            t_a, qs = best_of(analytic, 1)
            print(
                f"          RTB ikine_a x8 configs: {t_a / n * 1e6:6.0f} us/pose, kinsim "
                f"x{(t_a / n) / per_k:.0f} faster; {check(robot, qs, targets, q0)}"
            )
    model = rtb_model(robot)
    if model is None:
        print("          RTB: model of this table disagrees with kinsim's FK: skipped")
        return
    model.ik_LM(targets[0])
    for tol in (1e-6, 1e-20):

        def lm(tol: float = tol) -> list[FloatArray]:
            out = []
            for t in targets:
                sol = model.ik_LM(t @ robot.table.tool.matrix, tol=tol)
                out.append(np.asarray(sol.q) if sol.success else np.zeros((0, robot.dof)))
            return out

        t_l, qs = best_of(lm, 3 if tol > 1e-9 else 1)
        print(
            f"          RTB ik_LM (C++, one solution, tol {tol:g}): {t_l / n * 1e6:6.1f} "
            f"us/call, kinsim (all branches) / ik_LM x{per_k / (t_l / n):.2f}; "
            f"{check(robot, qs, targets, q0)}"
        )


def batched(name: str, robot: Robot, n: int, rng: np.random.Generator) -> None:
    """A batch of ``n`` poses: kinsim (both cores, one core) and EAIK's IK_batched."""
    numba = importlib.import_module("numba")
    q0 = robot.random_q(n, rng)
    targets = robot.fk(q0)
    robot.ik_batch(targets[:100])
    t_k, b = best_of(lambda: robot.ik_batch(targets), 3)
    cores = numba.get_num_threads()
    numba.set_num_threads(1)
    robot.ik_batch(targets[:100])
    t_1, _ = best_of(lambda: robot.ik_batch(targets), 3)
    numba.set_num_threads(cores)
    per = t_k / n
    qs = [b.q[m][b.exists[m]] for m in range(n)]
    print(
        f"{name:9s} kinsim ik_batch: {per * 1e6:.2f} us/pose on {cores} cores "
        f"({t_1 / n * 1e6:.2f} on one); {check(robot, qs, targets, q0)}"
    )
    eaik = optional("eaik.IK_HP")
    if eaik is None or robot.prismatic.any():
        return
    h, p, r0 = hp_model(robot)
    model = eaik.HPRobot(h, p)
    peer = list(to_peer(targets, r0))
    for threads in sorted({1, cores}):
        t_e, out = best_of(lambda th=threads: model.IK_batched(peer, th), 3)
        print(
            f"          EAIK IK_batched ({threads} thread{'s' * (threads > 1)}): "
            f"{t_e / n * 1e6:.2f} us/pose; kinsim ({cores} cores) / EAIK x{per / (t_e / n):.2f}"
        )
    print(f"          EAIK: {check(robot, [o.Q for o in out], targets, q0)}")


def numeric(name: str, n_batch: int, n_single: int) -> None:
    """Numeric IK: batched, and one pose per call (every seed, and the first solution)."""
    robot = load_robot(name)
    rng = np.random.default_rng(7)
    q0 = robot.random_q(n_batch, rng)
    targets = robot.fk(q0)
    t_b, b = best_of(lambda: solve_batch(robot, targets, method="numeric"), 1)
    print(
        f"{name:9s} numeric batched: {t_b / n_batch * 1e6:.0f} us/pose, solved "
        f"{b.valid[:, 0].mean() * 100:.1f}% within the limits"
    )
    sub = targets[:n_single]
    t_all, _ = best_of(lambda: [robot.ik(t) for t in sub], 1)
    seeds = robot.random_q(n_single, rng)
    t_one, sols = best_of(
        lambda: [
            solve_batch(robot, t[None], q_ref=s, method="numeric", restarts=8)
            for t, s in zip(sub, seeds, strict=True)
        ],
        3,
    )
    rate = np.mean([bool(s.reachable[0]) for s in sols])
    qs = [s.q[0][s.valid[0]] for s in sols]
    print(
        f"          one pose per call, first solution (a random seed, then up to 8 more): "
        f"{t_one / n_single * 1e6:.0f} us/call (target <= 200 us), solved {rate * 100:.0f}%; "
        f"{check(robot, qs, sub, q0[:n_single])}"
    )
    print(
        f"          robot.ik (every seed: 73 runs, all distinct solutions): "
        f"{t_all / n_single * 1e3:.1f} ms/call"
    )
    model = rtb_model(robot)
    if model is not None:
        model.ik_LM(sub[0])
        tool = robot.table.tool.matrix
        for tol in (1e-6, 1e-20):
            t_l, out = best_of(
                lambda tol=tol, tool=tool: [model.ik_LM(t @ tool, tol=tol) for t in sub], 1
            )
            ok = np.mean([bool(o.success) for o in out])
            qs = [np.asarray(o.q) if o.success else np.zeros((0, robot.dof)) for o in out]
            print(
                f"          RTB ik_LM (C++, tol {tol:g}): {t_l / n_single * 1e6:.0f} us/call "
                f"(success {ok * 100:.0f}%); kinsim / ik_LM x{t_one / t_l:.2f}; "
                f"{check(robot, qs, sub, q0[:n_single])}"
            )
    if name == "panda":
        robot.ik_redundant(sub[0], q0[0, 6])
        t_r, sms = best_of(
            lambda: [robot.ik_redundant(t, q[6]) for t, q in zip(sub, q0, strict=False)], 3
        )
        found = np.mean(
            [
                bool(
                    (
                        (
                            np.abs(np.remainder(sm.q[0] - q + np.pi, 2 * np.pi) - np.pi).max(-1)
                            < 1e-6
                        )
                        & sm.valid[0]
                    ).any()
                )
                for sm, q in zip(sms, q0, strict=False)
            ]
        )
        print(
            f"          closed form at the pose's own q7 (robot.ik_redundant, 8 branches): "
            f"{t_r / n_single * 1e6:.0f} us/call (target <= 50 us), original found "
            f"{found * 100:.1f}%"
        )


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    args = ap.parse_args()
    n_single = 300 if args.quick else 2000
    n_batch = 2000 if args.quick else 10_000
    arms = {
        "puma560": rtb_puma_table(),
        "stanford": load_robot("stanford"),
        "ur5e": load_robot("ur5e"),
    }
    print(f"== one pose per call, all branches, verified ({n_single} random reachable poses)")
    for name, robot in arms.items():
        single_pose(name, robot, n_single, np.random.default_rng(1), 200 if args.quick else 100)
    print(f"== batched, all branches, verified ({n_batch} poses)")
    for name, robot in arms.items():
        batched(name, robot, n_batch, np.random.default_rng(2))
    print("== numeric IK (Levenberg-Marquardt with restarts)")
    for name in ("panda", "ur5e"):
        numeric(name, 200 if args.quick else 1000, 20 if args.quick else 100)


if __name__ == "__main__":
    main()
