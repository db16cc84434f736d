"""``kinsim grade fk|ik``: a user's FK or IK function against kinsim's FK and MuJoCo.

The lecture's assignments as a tool. The function (:mod:`kinsim.ik.user_solvers.sandbox`:
signatures,
time limit) is called on random configurations (FK) or targets reached from random
configurations (IK), and on the hard cases: configurations at the joint limits, at
singular configurations (joints at 0, +-90, +-180 deg), joint values given in degrees by
mistake, targets outside the workspace, targets next to a reference configuration. Each
check passes or fails and names its worst case with its configuration; a wrong answer
that matches a common mistake (degrees for radians, a missing tool or base transform,
the inverse pose) is named as that mistake. Nothing the function does (raise, hang,
crash, return garbage) stops the grade: it is a failed call, reported in one line.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.errors import ParameterError
from kinsim.ik.robot import Robot
from kinsim.ik.user_solvers.sandbox import CALL_TIMEOUT, Calls, Sandbox, UserFunction
from kinsim.ik.user_solvers.user import Answers, ik_answers, numbers_of, problem_lines, within
from kinsim.jobs import grade_cases as gc
from kinsim.jobs.grade_report import GradeCheck, GradeReport, floats
from kinsim.model.bounds import MAX_GRADE_SAMPLES

FK_TOLERANCE = 1e-9
"""Default accuracy an FK function must keep [m, rad]."""
IK_TOLERANCE = 1e-6
"""Default accuracy an IK answer must keep [m, rad]."""
MIN_SOLVED = 0.99
"""Default share of reachable targets an IK function must solve."""
_HARD = 100  # configurations of the degrees and continuity cases (at most)
_FOLLOW_STEP = 0.01  # the target's distance from the reference [rad or m]
_FAILED = ("raised", "garbage", "timeout", "crashed", "skipped")


def _speed(ans: Answers) -> dict[str, float]:
    timed = ans.seconds[[s in ("ok", "none", "raised", "garbage") for s in ans.status]]
    if not timed.size:
        return {}
    return {"median": float(np.median(timed)) * 1e6, "max": float(timed.max()) * 1e6}


def _bounds(samples: int, tol: float, min_solved: float = 1.0) -> None:
    if not 1 <= samples <= MAX_GRADE_SAMPLES:
        raise ParameterError("--samples", f"expected 1 to {MAX_GRADE_SAMPLES:,}, got {samples}")
    if not (math.isfinite(tol) and 0.0 < tol <= 1.0):
        raise ParameterError("--tol", f"expected a number in (0, 1] (m and rad), got {tol!r}")
    if not (math.isfinite(min_solved) and 0.0 <= min_solved <= 1.0):
        raise ParameterError("--min-solved", f"expected a share in [0, 1], got {min_solved!r}")


def _failure(ans: Answers, k: int) -> str:
    words = {"timeout": "hung", "skipped": "not run", "crashed": "crashed"}
    status = words.get(ans.status[k], ans.status[k])
    return f"{status}: {ans.detail[k]}" if ans.detail[k] else status


def _accuracy(
    name: str, ans: Answers, err: gc.Errors, sel: np.ndarray, tol: float, worst: Any
) -> GradeCheck:
    """Every call in ``sel`` answered, each within ``tol``; the worst named by ``worst(k)``."""
    n = int(sel.sum())
    good = sel & ans.ok & (err.worst <= tol)
    bad = sel & ~good
    measured = sel & ans.ok & np.isfinite(err.worst)
    figures = "no answer measured"
    if measured.any():
        figures = (
            f"worst {np.nanmax(err.position[measured]):.3g} m, "
            f"{np.nanmax(err.rotation[measured]):.3g} rad"
        )
    summary = f"{int(good.sum())}/{n} within {tol:g} m / rad; {figures}"
    k = None
    if (bad & ans.ok).any():
        k = int(np.flatnonzero(bad & ans.ok)[np.nanargmax(err.worst[bad & ans.ok])])
    elif bad.any():
        k = int(np.flatnonzero(bad)[0])
    elif measured.any():
        k = int(np.flatnonzero(measured)[np.nanargmax(err.worst[measured])])
    return GradeCheck(name, n > 0 and not bad.any(), summary, None if k is None else worst(k))


def grade_fk(
    calls: Calls, robot: Robot, samples: int = 1000, seed: int = 0, tol: float = FK_TOLERANCE
) -> GradeReport:
    """Grade an FK function ``fk(robot, q) -> (4, 4)`` (see the module)."""
    _bounds(samples, tol)
    rng = np.random.default_rng(seed)
    hard = min(samples, _HARD)
    parts = {
        "random": robot.random_q(samples, rng),
        "limits": gc.limit_configurations(robot),
        "special": gc.special_configurations(robot, rng),
        "degrees": gc.in_degrees(robot, robot.random_q(hard, rng)),
    }
    q = np.concatenate(list(parts.values()))
    case = np.concatenate([[k] * len(v) for k, v in parts.items()])
    ans = numbers_of(calls.call([(x,) for x in q]), (4, 4))
    want, mj = robot.fk(q), gc.mujoco_poses(robot, q)
    ek, em = gc.errors(ans.q, want, ans.ok), gc.errors(ans.q, mj, ans.ok)

    def worst(err: gc.Errors) -> Any:
        def of(k: int) -> dict[str, Any]:
            out: dict[str, Any] = {"q": floats(q[k])}
            if not ans.ok[k]:
                return {**out, "call": _failure(ans, k)}
            out |= {"got": floats(ans.q[k]), "want": floats(want[k])}
            out |= {"error_m": floats(err.position[k]), "error_rad": floats(err.rotation[k])}
            hint = gc.fk_hint(robot, q[k], ans.q[k]) if err.worst[k] > tol else ""
            return out | ({"hint": hint} if hint else {})

        return of

    rigid = gc.rigid(ans.q, ans.ok)
    singular = gc.singular_share(robot, parts["special"])
    checks = [
        _accuracy(
            f"{samples} random configurations against kinsim FK",
            ans,
            ek,
            case == "random",
            tol,
            worst(ek),
        ),
        _accuracy(
            f"{samples} random configurations against MuJoCo",
            ans,
            em,
            case == "random",
            tol,
            worst(em),
        ),
        _accuracy("configurations at the joint limits", ans, ek, case == "limits", tol, worst(ek)),
        _accuracy(
            f"special configurations: 0, +-90, +-180 deg ({singular} singular)",
            ans,
            ek,
            case == "special",
            tol,
            worst(ek),
        ),
        _accuracy(
            "joint values in degrees by mistake (far beyond the limits)",
            ans,
            ek,
            case == "degrees",
            tol,
            worst(ek),
        ),
    ]
    not_rigid = np.flatnonzero(ans.ok & ~rigid)
    checks.append(
        GradeCheck(
            "every answer a rigid transform (orthonormal rotation, bottom row 0 0 0 1)",
            not len(not_rigid) and bool(ans.ok.any()),
            f"{int((ans.ok & rigid).sum())}/{int(ans.ok.sum())} rigid",
            {"q": floats(q[not_rigid[0]]), "got": floats(ans.q[not_rigid[0]])}
            if len(not_rigid)
            else None,
        )
    )
    checks.append(_errors_check(ans))
    return GradeReport(
        "fk",
        calls.name,
        robot.name,
        len(q),
        tuple(checks),
        tuple(problem_lines(calls.name, ans)),
        _speed(ans),
    )


def _errors_check(ans: Answers) -> GradeCheck:
    failed = [k for k, s in enumerate(ans.status) if s in _FAILED]
    summary = f"{len(failed)} of {len(ans.status)} calls raised, hung, crashed or gave garbage"
    worst = {"call": failed[0] + 1, "what": _failure(ans, failed[0])} if failed else None
    return GradeCheck("no errors (raised, hung, crashed, garbage)", not failed, summary, worst)


def _solved_check(
    name: str, solved: np.ndarray, sel: np.ndarray, min_solved: float, worst: Any
) -> GradeCheck:
    n = int(sel.sum())
    share = float(solved[sel].mean()) if n else 0.0
    missed = np.flatnonzero(sel & ~solved)
    summary = f"{int(solved[sel].sum())}/{n} solved ({share:.1%}; at least {min_solved:.1%})"
    return GradeCheck(
        name, n > 0 and share >= min_solved, summary, worst(int(missed[0])) if len(missed) else None
    )


def grade_ik(
    calls: Calls,
    robot: Robot,
    samples: int = 1000,
    seed: int = 0,
    tol: float = IK_TOLERANCE,
    min_solved: float = MIN_SOLVED,
) -> GradeReport:
    """Grade an IK function ``ik(robot, target, q_ref) -> q | None`` (see the module)."""
    _bounds(samples, tol, min_solved)
    rng = np.random.default_rng(seed)
    home = robot.home_config()
    hard = min(samples, _HARD)
    mid = robot.limits.mean(axis=1)
    follow_ref = mid + (robot.random_q(hard, rng) - mid) * 0.8
    step = rng.uniform(-_FOLLOW_STEP, _FOLLOW_STEP, size=follow_ref.shape)
    follow_q = np.clip(follow_ref + step, robot.limits[:, 0], robot.limits[:, 1])
    degrees_q = robot.random_q(hard, rng)
    sources = {
        "random": (robot.random_q(samples, rng), None),
        "limits": (gc.limit_configurations(robot), None),
        "special": (gc.special_configurations(robot, rng), None),
        "degrees": (degrees_q, gc.in_degrees(robot, degrees_q)),
        "follow": (follow_q, follow_ref),
    }
    src = np.concatenate([v[0] for v in sources.values()])
    refs = np.concatenate(
        [v[1] if v[1] is not None else np.tile(home, (len(v[0]), 1)) for v in sources.values()]
    )
    targets = robot.fk(src)
    outside = gc.outside_targets(robot, rng)
    targets = np.concatenate([targets, outside])
    refs = np.concatenate([refs, np.tile(home, (len(outside), 1))])
    case = np.concatenate(
        [[k] * len(v[0]) for k, v in sources.items()] + [["outside"] * len(outside)]
    )
    ans = ik_answers(calls.call(list(zip(targets, refs, strict=True))), robot.dof)
    ok, inside = ans.ok, within(robot, ans.q)
    reach = case != "outside"
    ek = gc.errors(robot.fk(ans.q), targets, ok)
    em = gc.errors(gc.mujoco_poses(robot, ans.q), targets, ok)
    solved = ok & inside & (ek.worst <= tol)

    def worst(err: gc.Errors) -> Any:
        def of(k: int) -> dict[str, Any]:
            out: dict[str, Any] = {"target": floats(targets[k]), "q_ref": floats(refs[k])}
            if reach[k]:
                out["target_from_q"] = floats(src[k])
            if not ok[k]:
                return {**out, "call": _failure(ans, k) if ans.status[k] != "none" else "None"}
            out |= {"answer": floats(ans.q[k]), "within_limits": bool(inside[k])}
            out |= {"error_m": floats(err.position[k]), "error_rad": floats(err.rotation[k])}
            hint = gc.ik_hint(robot, ans.q[k], targets[k]) if err.worst[k] > tol else ""
            return out | ({"hint": hint} if hint else {})

        return of

    src = np.concatenate([src, np.zeros((len(outside), robot.dof))])
    status = np.array(ans.status)
    gap = np.abs(ans.q - src)
    gap = np.where(robot.prismatic, gap, np.abs((gap + np.pi) % (2 * np.pi) - np.pi))
    flips = (case == "follow") & ok & (gap.max(axis=1) > 10 * _FOLLOW_STEP)
    violation = np.maximum(robot.limits[:, 0] - ans.q, ans.q - robot.limits[:, 1]).max(axis=1)
    out_of_limits = np.flatnonzero(ok & ~inside)
    claimed = np.flatnonzero((case == "outside") & (status != "none"))
    checks = [
        _solved_check(
            f"{samples} reachable targets (random configurations) solved",
            solved,
            case == "random",
            min_solved,
            worst(ek),
        ),
        _accuracy("every answer against kinsim FK", ans, ek, reach & ok, tol, worst(ek)),
        _accuracy("every answer against MuJoCo", ans, em, reach & ok, tol, worst(em)),
        GradeCheck(
            "answers within the joint limits",
            not len(out_of_limits) and bool(ok.any()),
            f"{int((ok & inside).sum())}/{int(ok.sum())} within"
            + (
                f"; worst {violation[out_of_limits].max():.3g} outside"
                if len(out_of_limits)
                else ""
            ),
            worst(ek)(int(out_of_limits[np.argmax(violation[out_of_limits])]))
            if len(out_of_limits)
            else None,
        ),
        _solved_check(
            "targets at the joint limits solved", solved, case == "limits", min_solved, worst(ek)
        ),
        _solved_check(
            f"special configurations solved ({gc.singular_share(robot, src[case == 'special'])}"
            " singular)",
            solved,
            case == "special",
            min_solved,
            worst(ek),
        ),
        GradeCheck(
            "targets outside the workspace: None",
            not len(claimed),
            f"{int((case == 'outside').sum()) - len(claimed)}/{int((case == 'outside').sum())}"
            " answered None",
            worst(ek)(int(claimed[0])) if len(claimed) else None,
        ),
        _solved_check(
            "reference configuration in degrees by mistake: still solved",
            solved,
            case == "degrees",
            min_solved,
            worst(ek),
        ),
        GradeCheck(
            "answers next to a nearby reference (no branch flips)",
            not flips.any() and float(solved[case == "follow"].mean()) >= min_solved,
            f"{int(flips.sum())} flips of {int((case == 'follow').sum())} "
            f"(targets {_FOLLOW_STEP:g} rad or m from q_ref); "
            f"{int(solved[case == 'follow'].sum())} solved",
            worst(ek)(int(np.flatnonzero(flips)[0])) if flips.any() else None,
        ),
        _errors_check(ans),
    ]
    return GradeReport(
        "ik",
        calls.name,
        robot.name,
        len(targets),
        tuple(checks),
        tuple(problem_lines(calls.name, ans)),
        _speed(ans),
    )


def grade(
    kind: str,
    spec: str,
    robot: Robot,
    *,
    samples: int = 1000,
    seed: int = 0,
    tol: float | None = None,
    min_solved: float = MIN_SOLVED,
    timeout: float = CALL_TIMEOUT,
) -> GradeReport:
    """Grade the user's function ``spec`` (``module:function`` or ``file.py:function``,
    resolved from the current folder) as ``kind`` ``"fk"`` or ``"ik"``, in a child process.

    Raises:
        ParameterError: a bad name, a function that cannot be imported, a bad argument.
    """
    function = UserFunction.parse(spec, None, "FUNCTION")
    with Sandbox(function, robot.table, timeout) as box:
        if kind == "fk":
            return grade_fk(box, robot, samples, seed, FK_TOLERANCE if tol is None else tol)
        return grade_ik(box, robot, samples, seed, IK_TOLERANCE if tol is None else tol, min_solved)
