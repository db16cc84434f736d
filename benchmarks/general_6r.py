"""General 6R IK benchmark: the complete method's completeness, counts and speed.

Prints, for figures measured in this run on this machine:

* speed, one pose a call, against the baseline in the same run: ``robot.ik(T)`` (the
  compiled elimination, :mod:`kinsim.ik.general_6r.kernel`) warm, its first call on a new
  arm (the arm's calibration included) and on the first arm of a fresh process (a
  subprocess: numba's cached kernels loaded, import excluded), each beside the method as
  it was before it was compiled (:func:`kinsim.ik.general_6r.solver.bind_reference`: numpy
  elimination, 24 x 24 eigenproblem, :mod:`kinsim.ik.solve`'s general path) with the
  ratio; the solution sets of both compared (same solutions, same order), and an
  independent Levenberg-Marquardt search on the same poses (``--seeds`` seeds each, every
  seed run) counting the solutions it finds that kinsim does not (must be 0);

* completeness: ``--arms`` (10,000) random general 6R tables (random twists, lengths and
  offsets, both conventions, random base and tool), one random configuration each, solved
  in one batched call through the production constants (``chain_constants`` of each
  table) with targets from kinsim's FK: the share whose configuration is among the
  solutions, the count of solutions per target, the worst residual;
* an independent count: on ``--count-arms`` (200) of them, 1,000 Levenberg-Marquardt seeds
  per target; the share of targets where the distinct numeric solutions number the same,
  and the solutions the numeric search found that the elimination did not (must be 0);
* one pose per call on five arms: ``robot.ik(T)`` (every solution, verified to 1e-9 m /
  1e-9 rad) against kinsim's numeric ``method="numeric"`` (72 seeds, every seed run) and
  ik-geo's ``gen_six_dof`` (2D search; benchmark-only extra, skipped if missing), each
  checked by kinsim's FK; and ``robot.ik_batch`` per pose.

Run: ``python benchmarks/general_6r.py`` (``--quick`` for smaller sizes).
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time

import numpy as np
from ik import best_of, check, hp_model, optional, to_peer

from kinsim.ik import solve
from kinsim.ik.general_6r import elimination
from kinsim.ik.general_6r import solver as general_6r
from kinsim.ik.numeric.solver import pose_errors, solve_numeric
from kinsim.ik.robot import Robot
from kinsim.model.dh import DHRow, DHTable, Frame
from kinsim.model.transforms import FloatArray


def random_arm(rng: np.random.Generator, k: int) -> Robot:
    """A random general 6R arm (``k`` odd: standard convention)."""
    rows = [
        DHRow(
            "R",
            rng.uniform(-math.pi, math.pi),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-math.pi, math.pi),
        )
        for _ in range(6)
    ]
    base = Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
    tool = Frame.from_xyz_rpy(rng.uniform(-0.2, 0.2, 3), rng.uniform(-3, 3, 3))
    convention = "standard" if k % 2 else "modified"
    return Robot(DHTable(f"general{k}", convention, tuple(rows), base, tool))


def gap(a: FloatArray, b: FloatArray) -> FloatArray:
    """Largest joint difference modulo 2 pi over the last axis."""
    return np.abs(np.remainder(a - b + math.pi, 2 * math.pi) - math.pi).max(axis=-1)


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.2f} ms"


def speed(arms: list[Robot], rng: np.random.Generator, poses: int, seeds: int) -> None:
    """Warm and first calls of robot.ik against the reference, same arms, same poses."""
    first = {"kinsim": [], "baseline": []}
    warm = {"kinsim": [], "baseline": []}
    cpu_first = {"kinsim": [], "baseline": []}
    differ = missed = total = found = extra = 0
    # The first arm of this process loads each method's compiled code: not an arm's cost.
    warmup = Robot(arms[0].table)
    warmup.ik(warmup.fk(np.zeros(6)))
    general_6r.bind_reference(warmup := Robot(arms[0].table))
    warmup.ik(warmup.fk(np.zeros(6)))
    for robot in arms:
        targets = robot.fk(robot.random_q(poses, rng))
        # The baseline on a Robot of its own (bindings are kept per chain object).
        base = Robot(robot.table)
        for name, r in (("kinsim", robot), ("baseline", base)):
            t0, c0 = time.perf_counter(), time.thread_time()
            if name == "baseline":
                general_6r.bind_reference(r)
            r.ik(targets[0])
            first[name].append(time.perf_counter() - t0)
            cpu_first[name].append(time.thread_time() - c0)
        for name, r in (("kinsim", robot), ("baseline", base)):
            t, _ = best_of(lambda r=r, ts=targets: [r.ik(x) for x in ts], 3)
            warm[name].append(t / poses)
        sols = [robot.ik(x) for x in targets]
        refs = [base.ik(x) for x in targets]
        for a, b in zip(sols, refs, strict=True):
            same = a.all_branches == b.all_branches and len(a.all_q) == len(b.all_q)
            same = same and (not len(a.all_q) or float(gap(a.all_q, b.all_q).max()) <= 1e-9)
            differ += not same
        # The independent search on the same poses.
        qn, okn = solve_numeric(robot, targets, None, restarts=seeds, every_seed=True)
        pos, rot = pose_errors(robot, qn, targets)
        good = okn & (pos <= 1e-9) & (rot <= 1e-9)
        for m, sol in enumerate(sols):
            numeric = qn[m, good[m]]
            total += len(sol.all_q)
            if not len(numeric):
                continue
            if not len(sol.all_q):
                missed += len(numeric)
                continue
            near = gap(numeric[:, None], sol.all_q[None])
            missed += int((near.min(axis=1) > 1e-6).sum())
            found += int((near.min(axis=0) <= 1e-6).sum())
            extra += int((near.min(axis=0) > 1e-6).sum())
    n = len(arms)
    k_w, b_w = np.median(warm["kinsim"]), np.median(warm["baseline"])
    k_f, b_f = np.median(first["kinsim"]), np.median(first["baseline"])
    print(
        f"speed, {n} random general 6R arms x {poses} poses, one pose a call (medians over "
        f"arms; wall, CPU of the first call in brackets):"
    )
    print(
        f"  warm robot.ik: kinsim {_ms(k_w)} a call (worst arm {_ms(max(warm['kinsim']))}), "
        f"baseline {_ms(b_w)} (x{b_w / k_w:.1f} kinsim's speed)"
    )
    print(
        f"  first call per arm: kinsim {_ms(k_f)} ({_ms(np.median(cpu_first['kinsim']))}; "
        f"worst {_ms(max(first['kinsim']))}), baseline {_ms(b_f)} "
        f"({_ms(np.median(cpu_first['baseline']))}) (x{b_f / k_f:.1f})"
    )
    print(
        f"  same solutions, same order as the baseline on {n * poses - differ}/{n * poses} "
        f"poses; independent search ({seeds} LM seeds a pose, every seed run): "
        f"{missed} solution(s) it found that kinsim did not, kinsim's {total} solutions: "
        f"{found} found by it too, {extra} not"
    )


_FRESH = """
import sys, time
import numpy as np
from kinsim.ik.robot import Robot
from kinsim.model.dh import DHRow, DHTable
rows = tuple(DHRow("R", *r, 0.0) for r in {rows!r})
robot = Robot(DHTable("fresh", "standard", rows))
target = robot.fk(np.array({q!r}))
t0, c0 = time.perf_counter(), time.process_time()
if sys.argv[1] == "baseline":
    from kinsim.ik.general_6r import solver as general_6r
    general_6r.bind_reference(robot)
robot.ik(target)
print(time.perf_counter() - t0, time.process_time() - c0)
"""


def first_of_process(runs: int) -> None:
    """The first robot.ik of a fresh process (a subprocess each; import excluded)."""
    script = _FRESH.format(rows=SIXTEEN, q=SIXTEEN_Q)
    got: dict[str, list[tuple[float, float]]] = {"kinsim": [], "baseline": []}
    for _ in range(runs):
        for name in got:
            out = subprocess.run(
                [sys.executable, "-c", script, name], capture_output=True, text=True
            )
            if out.returncode:
                raise RuntimeError(out.stderr)
            wall, cpu = map(float, out.stdout.split())
            got[name].append((wall, cpu))
    k, b = np.median(got["kinsim"], axis=0), np.median(got["baseline"], axis=0)
    print(
        f"first arm of a fresh process (median of {runs} subprocesses; kinsim's import "
        "excluded, the solver's own included): "
        f"kinsim {_ms(k[0])} (CPU {_ms(k[1])}), baseline {_ms(b[0])} (CPU {_ms(b[1])}) "
        f"(x{b[0] / k[0]:.2f})"
    )


def completeness(arms: list[Robot], rng: np.random.Generator) -> None:
    q0 = np.stack([r.random_q(1, rng)[0] for r in arms])
    targets = np.stack([r.fk(q) for r, q in zip(arms, q0, strict=True)])
    g = np.stack([elimination.chain_constants(r) for r in arms])
    t0 = time.perf_counter()
    q, ok, degenerate = elimination.complete(elimination.Elimination(g), targets)
    dt = time.perf_counter() - t0
    found = ((gap(q, q0[:, None]) <= 1e-6) & ok).any(axis=1)
    counts = ok.sum(axis=1)
    # Every solution checked by its own arm's FK.
    res = np.concatenate(
        [
            np.abs(r.fk(qs[o]) - t).max(axis=(1, 2))
            for r, qs, o, t in zip(arms, q, ok, targets, strict=True)
        ]
    )
    worst = float(res.max())
    hist = np.bincount(counts, minlength=17)
    print(
        f"completeness, {len(arms)} random general 6R arms, one configuration each: original "
        f"found {found.sum()}/{len(arms)} ({found.mean():.4%}); degenerate {degenerate.sum()}; "
        f"worst residual of {len(res)} solutions {worst:.1e} (entries of T)"
    )
    print(
        "  solutions per target: "
        + ", ".join(f"{k}: {hist[k]}" for k in range(17) if hist[k])
        + f"; odd counts {(counts % 2).sum()}; batched {dt / len(arms) * 1e6:.0f} us a target"
    )


def independent_count(arms: list[Robot], rng: np.random.Generator, seeds: int) -> None:
    equal = missed = more = 0
    t_alg = t_num = 0.0
    for robot in arms:
        q0 = robot.random_q(1, rng)
        target = robot.fk(q0)
        solver = general_6r.General6R(robot)
        t0 = time.perf_counter()
        q, ok, _ = solver.complete(target)
        t_alg += time.perf_counter() - t0
        algebraic = q[0, ok[0]]
        t0 = time.perf_counter()
        qn, okn = solve_numeric(robot, target, None, restarts=seeds, every_seed=True)
        t_num += time.perf_counter() - t0
        pos, rot = pose_errors(robot, qn, target)
        numeric = qn[0, okn[0] & (pos[0] <= 1e-9) & (rot[0] <= 1e-9)]
        distinct: list[FloatArray] = []
        for x in numeric:
            if all(gap(x, y) > 1e-6 for y in distinct):
                distinct.append(x)
        if len(distinct):
            miss = gap(np.array(distinct)[:, None], algebraic[None]).min(axis=1) > 1e-6
            missed += int(miss.sum())
        equal += len(distinct) == len(algebraic)
        more += len(distinct) < len(algebraic)
    n = len(arms)
    print(
        f"independent count, {n} arms, {seeds} LM seeds a target: counts equal on {equal}/{n}, "
        f"elimination found more on {more}, numeric found {missed} solution(s) the "
        f"elimination missed; {t_alg / n * 1e3:.2f} ms (elimination, one target a call) vs "
        f"{t_num / n * 1e3:.1f} ms (numeric search) a target"
    )


# The arm and configuration of tests/ik/test_general_6r.py with all 16 solutions real.
SIXTEEN = (
    (2.167041, 0.351262, -0.2514),
    (1.397584, -0.314272, -0.261572),
    (1.93648, 0.092424, -0.335357),
    (-0.667254, -0.420368, -0.460109),
    (1.656705, -0.283887, 0.508667),
    (-0.243959, -0.268129, 0.213498),
)
SIXTEEN_Q = (0.148821, -2.433645, 1.946803, -0.689171, -1.87561, -0.131757)


def sixteen() -> None:
    robot = Robot(DHTable("sixteen", "standard", tuple(DHRow("R", *r, 0.0) for r in SIXTEEN)))
    target = robot.fk(np.array(SIXTEEN_Q))
    robot.ik(target)
    t, sol = best_of(lambda: robot.ik(target), 20)
    res = float(np.abs(robot.fk(sol.all_q) - target).max())
    qn, okn = solve_numeric(robot, target[None], None, restarts=2000, every_seed=True)
    pos, rot = pose_errors(robot, qn, target[None])
    numeric = qn[0, okn[0] & (pos[0] <= 1e-9) & (rot[0] <= 1e-9)]
    near = gap(numeric[:, None], sol.all_q[None])
    print(
        f"the 16-solution pose: robot.ik {len(sol.all_q)} solutions in {t * 1e3:.2f} ms "
        f"(worst residual {res:.1e}); 2,000 LM seeds reach {int((near.min(axis=0) < 1e-6).sum())}"
        f" of them and {int((near.min(axis=1) >= 1e-6).sum())} other"
    )


def single_calls(arms: list[Robot], rng: np.random.Generator, n: int) -> None:
    ikg = optional("ik_geo")
    for k, robot in enumerate(arms):
        q0 = robot.random_q(n, rng)
        targets = robot.fk(q0)
        robot.ik(targets[0])  # calibration and caches
        t_k, sols = best_of(lambda: [robot.ik(t) for t in targets], 3)  # noqa: B023
        solve(robot, targets[0], method="numeric")
        t_n, nums = best_of(lambda: [solve(robot, t, method="numeric") for t in targets], 1)  # noqa: B023
        robot.ik_batch(targets)
        t_b, _ = best_of(lambda: robot.ik_batch(targets), 3)  # noqa: B023
        n_k = sum(len(s.all_q) for s in sols)
        n_n = sum(len(s.all_q) for s in nums)
        # Solutions one method has and the other has not (further than 1e-6 rad from all).
        only_n = only_k = 0
        for a, b in zip(sols, nums, strict=True):
            if len(a.all_q) and len(b.all_q):
                d = gap(b.all_q[:, None], a.all_q[None])
                only_n += int((d.min(axis=1) > 1e-6).sum())
                only_k += int((d.min(axis=0) > 1e-6).sum())
            else:
                only_n, only_k = only_n + len(b.all_q), only_k + len(a.all_q)
        print(
            f"arm {k}: robot.ik {t_k / n * 1e3:.2f} ms/call ({sols[0].method}, {n_k} solutions; "
            f"{check(robot, [s.all_q for s in sols], targets, q0)}); ik_batch "
            f"{t_b / n * 1e6:.0f} us a pose"
        )
        print(
            f"       numeric robot.ik {t_n / n * 1e3:.2f} ms/call (x{t_n / t_k:.2f}), "
            f"{n_n} solutions; {only_k} of the elimination's not among them, {only_n} of "
            "them not among the elimination's"
        )
        if ikg is None:
            continue
        h, p, r0 = hp_model(robot)
        model = ikg.Robot.gen_six_dof(h.tolist(), p.tolist())
        args = [(t[:3, :3].T.tolist(), t[:3, 3].tolist()) for t in to_peer(targets, r0)]
        t_g, out = best_of(lambda: [model.get_ik(r, x) for r, x in args], 1)  # noqa: B023
        qs = [np.array([s[0] for s in o]).reshape(-1, 6) for o in out]
        print(
            f"       ik-geo gen_six_dof {t_g / n * 1e3:.2f} ms/call (x{t_g / t_k:.2f}); "
            f"{check(robot, qs, targets, q0)}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes")
    parser.add_argument("--arms", type=int, default=10_000)
    parser.add_argument("--count-arms", type=int, default=200)
    parser.add_argument("--speed-arms", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=300)
    args = parser.parse_args()
    arms_n = 500 if args.quick else args.arms
    count_n = 20 if args.quick else args.count_arms
    rng = np.random.default_rng(20261218)
    first_of_process(3 if args.quick else 5)
    speed(
        [random_arm(rng, 100_000 + k) for k in range(args.speed_arms)],
        rng,
        10 if args.quick else 50,
        args.seeds,
    )
    t0 = time.perf_counter()
    arms = [random_arm(rng, k) for k in range(arms_n)]
    print(f"{arms_n} tables built in {time.perf_counter() - t0:.1f} s")
    completeness(arms, rng)
    sixteen()
    independent_count(arms[:count_n], rng, 1000)
    single_calls(arms[:5], rng, 20 if args.quick else 100)


if __name__ == "__main__":
    main()
