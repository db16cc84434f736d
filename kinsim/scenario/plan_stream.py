"""Planning a path piece by piece: the same commands as :func:`~kinsim.scenario.plan.plan`
of the whole path, bit for bit, in memory that does not grow with its duration.

Most of planning is sample by sample (targets, closed-form IK, the linkages' solvers,
collision queries) and is simply cut. Three things carry from one piece to the next:

* **following** (:func:`~kinsim.scenario.follow.follow_chunk`): the previous command,
  the branch, an unreachable stretch in progress;
* **closed-form branch continuity** (as :func:`kinsim.ik.track.closed_form_track`): each
  branch's last existing sample and the running sum of its 2 pi turns;
* **numeric tracking** (as :func:`kinsim.ik.track.numeric_track`): its keyframes, solved
  in sequence over the whole path first (one in :data:`~kinsim.ik.track.KEY_STRIDE`
  samples, a few bytes a step), then the samples between them, piece by piece.

``tests/scenario/test_stream.py`` holds these against the whole-path functions.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from kinsim.ik.closed import closed_form
from kinsim.ik.redundant_path import RedundantRobot
from kinsim.ik.robot import Robot
from kinsim.ik.solve import solve, solve_batch
from kinsim.ik.track import JUMP, KEY_STRIDE
from kinsim.ik.user import SolverCheck, UserIK, check_solver
from kinsim.model.mechanism import Mechanism, PathSolutions
from kinsim.model.transforms import FloatArray
from kinsim.physics.world import World
from kinsim.scenario.events import Event
from kinsim.scenario.follow import FollowState, follow_chunk
from kinsim.scenario.plan import (
    Collides,
    Plan,
    branch_mask,
    colliding_solutions,
    collision_note,
    plan,
    reference,
    self_motion,
    targets,
)
from kinsim.scenario.spec import Scenario

KEY_BLOCK = 4096
"""Keyframes of a numeric track solved per block of targets (bounds their memory)."""


class PathSolver(Protocol):
    """Every admissible solution of the next targets of a path, continuing the last call."""

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        """Solutions of targets ``(n, 4, 4)``: samples ``start .. start + n - 1``."""


class ClosedFormTrack:
    """:func:`kinsim.ik.track.closed_form_track`, piece by piece."""

    def __init__(self, robot: Robot, ref: FloatArray) -> None:
        self.robot, self.ref = robot, ref
        self._filled: FloatArray | None = None  # (K, dof) last existing solution of each branch
        self._turns: FloatArray | None = None  # (K, dof) running sum of the 2 pi turns

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        robot = self.robot
        batch = solve_batch(robot, goal, q_ref=self.ref)
        q = np.array(batch.q)
        exists = np.asarray(batch.exists)
        revolute = ~robot.prismatic
        two_pi = 2.0 * np.pi
        if self._filled is None:
            q_ext, ex_ext = q, exists
        else:
            # The previous piece's last filled row stands in for the samples before.
            q_ext = np.concatenate([self._filled[None], q])
            ex_ext = np.concatenate([np.ones((1, q.shape[1]), bool), exists])
        if ex_ext.all():
            filled = q_ext  # nothing to carry over (the usual case): the same values
        else:
            index = np.where(ex_ext, np.arange(len(q_ext))[:, None], 0)
            last = np.maximum.accumulate(index, axis=0)
            filled = np.take_along_axis(q_ext, last[..., None], axis=0)
        step = np.diff(filled, axis=0)
        turns = np.round(step / two_pi) * np.where(revolute, two_pi, 0.0)
        if self._turns is None:
            # The first sample: no turn yet (the whole-path function's leading zeros).
            summed = np.cumsum(turns, axis=0)
            shift = np.concatenate([np.zeros((1, *q.shape[1:])), -summed])
        else:
            # cumsum is sequential: starting it from the carried sum adds in the same order.
            summed = np.cumsum(np.concatenate([self._turns[None], turns]), axis=0)[1:]
            shift = -summed
        if len(summed):
            self._turns = summed[-1]
        elif self._turns is None:
            self._turns = np.zeros(q.shape[1:])
        self._filled = filled[-1]
        shifted = q + shift
        lo, hi = robot.limits[:, 0], robot.limits[:, 1]
        in_shifted = np.all((shifted >= lo) & (shifted <= hi), axis=-1)
        in_q = np.all((q >= lo) & (q <= hi), axis=-1)
        take = in_shifted | ~in_q
        take &= exists
        q = np.where(take[..., None], shifted, q)
        # The limits of what was kept, without testing it again.
        valid = exists & np.where(take, in_shifted, in_q)
        return PathSolutions(q, valid, batch.branches, ordered=True)


class NumericTrack:
    """:func:`kinsim.ik.track.numeric_track`, piece by piece, after its keyframes."""

    def __init__(
        self,
        robot: Robot,
        ref: FloatArray,
        n_samples: int,
        goal_at: Callable[[FloatArray], FloatArray],
    ) -> None:
        self.robot = robot
        keys = np.unique(np.r_[np.arange(0, n_samples, KEY_STRIDE), n_samples - 1])
        key_q = np.zeros((len(keys), robot.dof))
        key_ok = np.zeros(len(keys), dtype=bool)
        prev = ref
        for lo in range(0, len(keys), KEY_BLOCK):
            block = keys[lo : lo + KEY_BLOCK]
            goal = goal_at(block)
            for i, target in enumerate(goal):
                sol = solve(robot, target, q_ref=prev, restarts=0)
                if not len(sol.q):
                    sol = solve(robot, target, q_ref=prev)
                if len(sol.q):
                    key_q[lo + i], key_ok[lo + i], prev = sol.q[0], True, sol.q[0]
        self._good = keys[key_ok]
        self._good_q = key_q[key_ok]
        self._limit = max(2.0 * np.abs(np.diff(self._good_q, axis=0)).max(initial=0.0), JUMP)
        self._last_q: FloatArray | None = None
        self._last_valid = False

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        robot, n = self.robot, len(goal)
        if not len(self._good):
            return PathSolutions(
                np.zeros((n, 1, robot.dof)), np.zeros((n, 1), bool), ("numeric",), False
            )
        index = np.arange(start, start + n)
        seeds = np.stack(
            [np.interp(index, self._good, self._good_q[:, j]) for j in range(robot.dof)], axis=1
        )
        batch = solve_batch(robot, goal, q_ref=seeds, method="numeric", restarts=0)
        q = batch.q[:, 0].copy()
        valid = batch.valid[:, 0].copy()
        strayed = valid & (np.abs(q - seeds).max(axis=1) > self._limit)
        for k in np.flatnonzero(~valid | strayed):
            if k:
                before, ok = q[k - 1], bool(valid[k - 1])
            else:
                before, ok = self._last_q, self._last_valid
            seed = before if (start + k) and ok and before is not None else seeds[k]
            sol = solve(robot, goal[k], q_ref=seed)
            valid[k] = bool(len(sol.q))
            if valid[k]:
                q[k] = sol.q[0]
        if n:
            self._last_q, self._last_valid = q[-1].copy(), bool(valid[-1])
        return PathSolutions(q[:, None], valid[:, None], ("numeric",), ordered=False)


def path_solver(scenario: Scenario, n_samples: int, dt: float) -> PathSolver:
    """The piecewise solver of a scenario's mechanism (its targets, from its reference)."""
    mech = scenario.mechanism
    ref = reference(scenario)
    if scenario.motion.kind == "self_motion":
        return _SelfMotion(scenario, dt)
    if isinstance(mech, RedundantRobot):
        return _Direct(mech, ref)  # every sample on its own: the grid covers the branches
    if isinstance(mech, UserIK):
        return _Whole(scenario, mech, ref, n_samples, dt)
    if isinstance(mech, Robot):
        if closed_form(mech) is not None:
            return ClosedFormTrack(mech, ref)
        return NumericTrack(
            mech, ref, n_samples, lambda keys: targets(scenario, keys.astype(np.float64) * dt)
        )
    return _Direct(mech, ref)


class _SelfMotion:
    """A ``self_motion`` path: the redundant joint's value is a function of time alone."""

    def __init__(self, scenario: Scenario, dt: float) -> None:
        self.scenario, self.dt = scenario, dt

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        time = np.arange(start, start + len(goal), dtype=np.float64) * self.dt
        return self_motion(self.scenario, time)


class _Direct:
    """A mechanism whose solver treats every sample on its own (the linkages)."""

    def __init__(self, mech: Mechanism, ref: FloatArray) -> None:
        self.mech, self.ref = mech, ref

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        return self.mech.solve_path(goal, self.ref)


class _Whole:
    """A user's IK function: the whole path at the first call (its notes sum up every
    call, and each call follows the previous answer), then handed out piece by piece.
    Its memory grows with the path (a user's function runs ~100 us a call anyway).
    :attr:`check` holds its failures against kinsim's own IK, for the verdict."""

    def __init__(
        self, scenario: Scenario, mech: UserIK, ref: FloatArray, n_samples: int, dt: float
    ) -> None:
        self.scenario, self.mech, self.ref, self.n, self.dt = scenario, mech, ref, n_samples, dt
        self._sol: PathSolutions | None = None
        self.check: SolverCheck | None = None

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        if self._sol is None:
            time = np.arange(self.n, dtype=np.float64) * self.dt
            whole = targets(self.scenario, time)
            self._sol = self.mech.solve_path(whole, self.ref)
            self.check = check_solver(self.mech, whole, self._sol, time)
        sol, part = self._sol, slice(start, start + len(goal))
        notes = sol.notes if start == 0 else ()
        return PathSolutions(sol.q[part], sol.valid[part], sol.labels, sol.ordered, notes)


LOOKAHEAD_STRIDE = 4 * KEY_STRIDE
"""Samples between two looks at each branch along the whole path, for the start branch."""
PLAN_STRIDE = 64
"""Samples between two evaluated ones when the followed commands are checked against the
world (exact all the same: the motion bound evaluates every sample that may collide)."""
WORLD_ROUNDS = 4
"""Times a piece is followed again after the world ruled out a command (each round rules
out more; what still collides then is left for the world check to fail)."""


class PlanStream:
    """:func:`~kinsim.scenario.plan.plan`, one piece of the path after the other.

    Call it with consecutive pieces of the sample times; each call returns the plan of
    its samples. :attr:`events` and :attr:`notes` hold what planning found so far.
    """

    def __init__(
        self,
        scenario: Scenario,
        n_samples: int,
        collides: Collides | None = None,
        world: World | None = None,
    ) -> None:
        self.scenario = scenario
        self.collides = collides
        self.world = world
        self.events: list[Event] = []
        self.notes: list[str] = []
        self._ref = reference(scenario)
        self._state = FollowState(self._ref)
        self._start = 0
        self._samples = n_samples
        self._clear: np.ndarray | None = None
        kind = scenario.motion.kind
        self._solver = (
            None
            if kind in ("joint", "branch_tour")
            else path_solver(scenario, n_samples, scenario.sim.timestep)
        )

    @property
    def solver_check(self) -> SolverCheck | None:
        """A user's IK function's failures against kinsim's own IK (None for kinsim's)."""
        return self._solver.check if isinstance(self._solver, _Whole) else None

    def beyond_workspace(self, unreachable: np.ndarray, start: int) -> np.ndarray:
        """The samples ``start ..`` of ``unreachable`` that kinsim's own IK finds no
        solution of either (every one, where kinsim's IK planned the path)."""
        check = self.solver_check
        if check is None or not check.missed:
            return unreachable
        return unreachable & ~check.missed_mask[start : start + len(unreachable)]

    def _clear_of_world(
        self,
        time: FloatArray,
        q: FloatArray,
        valid: np.ndarray,
        labels: tuple[str, ...],
        start: int,
    ) -> tuple[FloatArray, np.ndarray, list[str], list[Event]]:
        """Follow the solutions, never through the floor, the pedestal, an obstacle or
        the robot itself where a clear solution exists.

        ``collision_free`` tests every solution first (its note names what it ruled out);
        the other policies test the commands followed, then every solution of a sample
        whose command collides, and follow again (:data:`WORLD_ROUNDS` at most). A sample
        all of whose solutions collide keeps them: the run then fails by the world check,
        with the reason.
        """
        assert self.collides is not None
        hits = np.zeros_like(valid)
        tested = ~valid
        if self.scenario.ik_policy == "collision_free":
            hits = colliding_solutions(q, valid, self.collides)
            tested = np.ones_like(valid)
            if not start:
                self.notes += collision_note(q, valid, hits, labels, self._ref)
        first: list[str] = []
        for _ in range(WORLD_ROUNDS):
            free = valid & ~hits
            stuck = ~free.any(axis=1) & tested.all(axis=1)
            use = np.where(stuck[:, None], valid, free)
            if not start and len(use) and (use[0] & self._clear_branches()).any():
                use[0] &= self._clear_branches()
            config, unreachable, branch, events, state = follow_chunk(
                time, q, use, labels, self._state
            )
            if not first:
                first = branch
            meets = np.zeros(len(time), dtype=bool)
            act = ~unreachable & ~stuck
            if act.any():
                if self.world is not None:
                    # Along the followed commands: exact wherever a contact is possible.
                    clear = self.world.clearance(config, 0.0, PLAN_STRIDE)
                    meets = act & (clear.distance < 0.0)
                else:
                    meets[act] = self.collides(config[act])
            fresh = meets & ~tested.all(axis=1)
            if not fresh.any():
                break
            hits[fresh] = colliding_solutions(q[fresh], valid[fresh], self.collides)
            tested[fresh] = True
        self._state = state
        if not start and branch and first and branch[0] != first[0]:
            self.notes.append(
                f"first sample: the nearest branch {first[0]} meets the world "
                f"(floor, pedestal, obstacles or itself); taken: {branch[0]}"
            )
        return config, unreachable, branch, events

    def _clear_branches(self) -> np.ndarray:
        """``(K,)`` the closed-form branches that stay clear of the world along the whole
        path, seen at one sample in :data:`LOOKAHEAD_STRIDE` (every branch
        where the mechanism has no ordered branches): the start takes one of them where
        one exists, so that no clear start is given up for a branch switch (a jump no
        servo makes) further on."""
        if self._clear is None:
            sc, n = self.scenario, self._samples
            clear: np.ndarray = np.ones(1, dtype=bool)
            if isinstance(self._solver, ClosedFormTrack) and self.collides is not None:
                keys = np.unique(np.r_[np.arange(0, n, LOOKAHEAD_STRIDE), n - 1])
                sol = ClosedFormTrack(self._solver.robot, self._ref)(
                    targets(sc, keys.astype(np.float64) * sc.sim.timestep), 0
                )
                hits = colliding_solutions(sol.q, sol.valid, self.collides)
                clear = np.asarray(~hits.any(axis=0), dtype=bool)
            self._clear = clear
        return self._clear

    def __call__(self, time: FloatArray) -> Plan:
        sc, start = self.scenario, self._start
        self._start += len(time)
        if self._solver is None:
            # Joint paths and branch tours are functions of time alone.
            p = plan(sc, time)
            if not start:
                self.events += p.events
                self.notes += p.notes
            return p
        mech = sc.mechanism
        goal = targets(sc, time)
        sol = self._solver(goal, start)
        q, valid, labels = sol.q, sol.valid, sol.labels
        if not start:
            self.notes += sol.notes
        if sc.ik_policy == "branch":
            valid = valid & branch_mask(sc, sol)
            config, unreachable, branch, events, self._state = follow_chunk(
                time, q, valid, labels, self._state
            )
        elif self.collides is not None and (
            self.world is not None or sc.ik_policy == "collision_free"
        ):
            config, unreachable, branch, events = self._clear_of_world(
                time, q, valid, labels, start
            )
        else:
            config, unreachable, branch, events, self._state = follow_chunk(
                time, q, valid, labels, self._state
            )
        if not start and mech.start_note and branch:
            self.notes.append(mech.start_note.format(branch[0]))
        self.events += events
        return Plan(
            time,
            config,
            mech.commands(config),
            goal,
            ~unreachable,
            unreachable,
            tuple(branch),
            tuple(events),
            (),
        )
