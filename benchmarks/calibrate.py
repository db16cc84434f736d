"""Calibration speed: a 6-DOF arm from 100 position measurements (target: 100 ms on 2 cores).

The problem: a true PUMA 560 (or ``--robot``) with 0.5 mm and 0.1 deg normal errors in every
identifiable parameter, measured by kinsim's FK at 100 random configurations with 0.05 mm
noise. Timed, best of ``--repeat``: the whole of ``kinsim.calibrate`` (identifiability at
the seeded pool and at the data, Levenberg-Marquardt, standard deviations, the DH refit
without Hayati's beta, residuals) and, in the same run on the same residual function and
the same identified parameters, scipy's ``least_squares`` (``method="lm"``, MINPACK) with
its own finite-difference Jacobian and with kinsim's analytic one. The three solutions are
checked to agree before the times are printed.

    python benchmarks/calibrate.py [--robot puma560] [--n 100] [--repeat 7]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import least_squares

import kinsim
from kinsim.calibration import calibrate
from kinsim.calibration.identifiability import rank
from kinsim.calibration.identify import PRIOR_NOISE, Problem, levenberg_marquardt, measurements_of
from kinsim.calibration.parameters import ParameterSpace
from kinsim.calibration.simulate import true_robot

TARGET_MS = 100.0


def best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="puma560")
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    robot = kinsim.load_robot(args.robot)
    rng = np.random.default_rng(0)
    truth = true_robot(robot, 0.5e-3, math.radians(0.1), rng)
    q = robot.random_q(args.n, rng)
    p = kinsim.Robot(truth.table).fk(q)[:, :3, 3] + rng.normal(0, 0.05e-3, (args.n, 3))
    meas = measurements_of(q, p)
    calibrate(robot, meas)  # warm-up (imports)
    t_kinsim, cal = best(lambda: calibrate(robot, meas), args.repeat)

    space = ParameterSpace(robot.table)
    problem = Problem(space, meas, PRIOR_NOISE)
    _, jac0 = problem.residual_jacobian(np.zeros(space.size))
    keep = list(rank(jac0, space.names).kept)
    x0 = np.zeros(space.size)

    def full(v: np.ndarray) -> np.ndarray:
        x = x0.copy()
        x[keep] = v
        return x

    def fun(v: np.ndarray) -> np.ndarray:
        return problem.residual(full(v))

    def jac(v: np.ndarray) -> np.ndarray:
        return problem.residual_jacobian(full(v))[1][:, keep]

    def scipy_fd() -> Any:
        return least_squares(fun, np.zeros(len(keep)), method="lm", x_scale="jac")

    def scipy_analytic() -> Any:
        return least_squares(fun, np.zeros(len(keep)), jac=jac, method="lm", x_scale="jac")

    t_lm, (x_lm, _) = best(lambda: levenberg_marquardt(problem, x0, keep), args.repeat)
    t_fd, res_fd = best(scipy_fd, args.repeat)
    t_an, res_an = best(scipy_analytic, args.repeat)
    # The same solution (kinsim's with Hayati's beta: the same model scipy fits).
    names = [space.names[k] for k in keep]
    ours = np.array([cal.estimate(n).value - cal.estimate(n).nominal for n in names])
    sig = np.array([cal.estimate(n).sigma for n in names])
    assert float(np.max(np.abs(x_lm[keep] - ours) / sig)) < 1e-3
    for label, res in (("finite differences", res_fd), ("analytic Jacobian", res_an)):
        worst = float(np.max(np.abs(res.x - ours) / sig))
        assert worst < 1e-3, f"scipy ({label}) and kinsim disagree: {worst:.3g} sigma"
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(
        f"{robot.name}: {args.n} position measurements, {len(keep)} identified parameters, "
        f"{cores} cores, best of {args.repeat}"
    )
    print(
        f"  kinsim.calibrate (whole: identifiability, LM, sigmas, DH refit): "
        f"{t_kinsim * 1e3:8.2f} ms   target <= {TARGET_MS:g} ms: "
        f"{'met' if t_kinsim * 1e3 <= TARGET_MS else 'NOT met'}"
    )
    print(f"  kinsim's Levenberg-Marquardt alone (scipy's problem):          {t_lm * 1e3:8.2f} ms")
    print(
        f"  scipy least_squares lm, finite-difference Jacobian: {t_fd * 1e3:8.2f} ms "
        f"({res_fd.nfev} evaluations)   ratio scipy / kinsim {t_fd / t_kinsim:6.2f}"
    )
    print(
        f"  scipy least_squares lm, kinsim's analytic Jacobian: {t_an * 1e3:8.2f} ms "
        f"({res_an.njev} Jacobians)   ratio scipy / kinsim {t_an / t_kinsim:6.2f}, "
        f"/ kinsim's LM alone {t_an / t_lm:5.2f}"
    )
    print(
        f"  residual RMS {cal.before.position_rms * 1e3:.4f} mm -> "
        f"{cal.after.position_rms * 1e3:.4f} mm; solutions agree (< 1e-3 sigma)"
    )


if __name__ == "__main__":
    main()
