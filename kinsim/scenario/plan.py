"""Planning: a path -> targets -> every solution -> one followed branch -> commands.

For any mechanism: the path is sampled in time (:mod:`kinsim.scenario.trajectory`), its
targets are solved by the mechanism piece by piece (:func:`path_solver`; a serial arm by
:mod:`kinsim.ik.track`), the IK policy filters the solutions (``branch``: one label;
``collision_free``: those MuJoCo finds free; with the world: no command through it where
a clear one exists), and :func:`~kinsim.scenario.follow.follow_chunk` picks one per
sample. A joint path commands the joints directly; a branch tour dwells on every
solution of one pose in turn.

:class:`PlanStream` plans one piece after the other, in memory that does not grow with
the path's duration (following, the closed-form turns and the numeric keyframes carry
across); :func:`plan` is the whole path as one piece. ``tests/scenario/test_stream.py``
holds a plan the same, bit for bit, whatever its pieces.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from kinsim.errors import ScenarioError
from kinsim.ik.redundant_path import holds_branch, sweep
from kinsim.ik.track import KEY_STRIDE, ClosedFormTrack
from kinsim.ik.user_solvers.user import SolverCheck, UserPath
from kinsim.model.mechanism import (
    PathSolutions,
    PathSolver,
    Task,
    WholePath,
    planar_poses,
)
from kinsim.model.transforms import FloatArray
from kinsim.physics.world import World
from kinsim.scenario.events import Event
from kinsim.scenario.follow import FollowState, distance, follow_chunk
from kinsim.scenario.spec import Scenario
from kinsim.scenario.trajectory import circle_path, joint_path, lissajous, pose_path, time_scale

Collides = Callable[[FloatArray], np.ndarray]
"""Collision query: configurations ``(N, m)`` -> ``(N,)`` bool (obstacle or self-contact)."""
TimeAt = Callable[[np.ndarray], FloatArray]
"""Sample indices ``(k,)`` -> their times ``(k,)`` [s]."""


@dataclass(frozen=True)
class Plan:
    """Commands for every time sample, and what IK said along the way."""

    time: FloatArray
    """(T,) [s]"""
    config: FloatArray
    """(T, m) configurations followed."""
    commands: FloatArray
    """(T, nact) commanded actuated joint values."""
    targets: FloatArray | None
    """(T, 4, 4) targets in the task frame, None for joint-space paths."""
    task_mask: np.ndarray
    """(T,) bool: samples where the output should be on its target."""
    unreachable: np.ndarray
    """(T,) bool: IK found no admissible solution (the previous command is held)."""
    branch: tuple[str, ...]
    """(T,) branch label of each command."""
    events: tuple[Event, ...] = ()
    notes: tuple[str, ...] = ()


def targets(scenario: Scenario, time: FloatArray) -> FloatArray:
    """The path's targets ``(T, 4, 4)`` in the mechanism's task frame."""
    m = scenario.motion
    if m.kind == "self_motion":
        return np.repeat(m.pose_array()[:1], len(time), axis=0)
    if m.kind == "circle":
        return circle_path(
            time,
            m.duration,
            m.center,
            m.radius,
            m.normal,
            m.pose_array()[0, :3, :3],
            m.time_scaling,
            m.turns,
            m.start_angle,
        )
    if m.kind == "lissajous":
        points = lissajous(
            time, m.duration, m.center, m.amplitude, m.frequency, m.phase, m.time_scaling
        )
        if scenario.mechanism.task is Task.PLANAR_POSE:
            return planar_poses(points[:, :2], points[:, 2])
        return planar_poses(points)
    return pose_path(
        time, m.duration, list(m.pose_array()), m.time_scaling, m.orientation == "interpolate"
    )


def reference(scenario: Scenario) -> FloatArray:
    """Where the path starts: ``ik.q_start``, else the mechanism's home configuration."""
    if scenario.q_start is not None:
        return np.asarray(scenario.q_start, dtype=float)
    return scenario.mechanism.home_config()


def plan(
    scenario: Scenario,
    time: FloatArray,
    collides: Collides | None = None,
    world: World | None = None,
) -> Plan:
    """Commands at every sample of ``time``, by the scenario's IK policy: the whole path
    as one piece of a :class:`PlanStream` (its events and notes)."""
    stream = PlanStream(scenario, len(time), collides, world, time)
    p = stream(time)
    return replace(p, events=tuple(stream.events), notes=tuple(stream.notes))


def branch_mask(scenario: Scenario, sol: PathSolutions) -> np.ndarray:
    """The columns of ``sol`` on the scenario's ``ik.branch``: its label, or, over a
    7-joint arm's self-motion (``<joint>=<value>/<branch>``), that branch at any value.

    Raises:
        ScenarioError: The solutions have no such branch (or no ordered branches).
    """
    want = scenario.ik_branch
    mask = np.array([holds_branch(lab, want) for lab in sol.labels], bool)
    if not sol.ordered or not mask.any():
        raise ScenarioError(
            scenario.path,
            "ik.branch",
            f"expected one of the robot's IK branches ({', '.join(sol.labels)}), got {want!r}",
        )
    return mask


def self_motion(scenario: Scenario, time: FloatArray) -> PathSolutions:
    """A ``self_motion`` path's solutions at ``time``: the redundant joint from
    ``sweep[0]`` to ``sweep[1]`` with the path's time scaling, every branch a column."""
    m = scenario.motion
    a, b = m.sweep
    values = a + (b - a) * time_scale(time / m.duration, m.time_scaling)
    chain = scenario.mechanism.chain
    assert chain is not None  # the scenario file's check: a redundant serial arm
    return sweep(chain, m.pose_array()[0], values)


def colliding_solutions(q: FloatArray, valid: np.ndarray, collides: Collides) -> np.ndarray:
    """``(T, K)`` bool: the valid solutions MuJoCo finds in contact."""
    flat = valid.reshape(-1)
    hits = np.zeros_like(flat)
    if flat.any():
        hits[flat] = collides(q.reshape(-1, q.shape[-1])[flat])
    return hits.reshape(valid.shape)


def collision_note(
    q: FloatArray, valid: np.ndarray, hits: np.ndarray, labels: tuple[str, ...], ref: FloatArray
) -> list[str]:
    """Which branches of the first sample a collision rules out, in words (if it has any)."""
    first = np.flatnonzero(valid[0])
    if not len(first):
        return []
    order = first[np.argsort(distance(q[0, first], ref))]
    blocked = [labels[j] for j in order if hits[0, j]]
    free = [labels[j] for j in order if not hits[0, j]]
    return [
        f"first sample: branches by distance {_listed([labels[j] for j in order])}; "
        f"in collision: {_listed(blocked) or 'none'}; "
        f"taken: {free[0] if free else 'none'}"
    ]


_LISTED = 8
"""Branches a note names before it counts the rest (a 7-joint arm has hundreds)."""


def _listed(names: list[str]) -> str:
    """``a, b, c`` or, past :data:`_LISTED` names, the first ones and how many more."""
    if len(names) <= _LISTED:
        return ", ".join(names)
    return f"{', '.join(names[:_LISTED])} and {len(names) - _LISTED} more"


def _joint(scenario: Scenario, time: FloatArray) -> Plan:
    """A joint path: the joints commanded directly."""
    m = scenario.motion
    q = joint_path(time, m.duration, m.waypoints, m.time_scaling)
    n_t = len(time)
    return Plan(
        time,
        q,
        scenario.mechanism.commands(q),
        None,
        np.zeros(n_t, bool),
        np.zeros(n_t, bool),
        ("joint",) * n_t,
    )


def _branch_tour(scenario: Scenario, time: FloatArray, ref: FloatArray) -> Plan:
    """Dwell on every IK branch of one pose in turn, moving between them in joint space."""
    m = scenario.motion
    mech = scenario.mechanism
    target = m.pose_array()[0]
    q_all, names = mech.every_solution(target, ref)
    if not len(q_all):
        raise ScenarioError(scenario.path, "path.pose", "no IK solution within the joint limits")
    n_b = len(q_all)
    # Segments: dwell, move, dwell, ..., dwell: 2 n_b - 1 of equal length.
    n_seg = 2 * n_b - 1
    seg_len = m.duration / n_seg
    u = np.clip(time / seg_len, 0.0, n_seg - 1e-12)
    seg = np.floor(u).astype(int)
    tau = u - seg
    idx_from = seg // 2
    moving = seg % 2 == 1
    s = np.where(moving, time_scale(tau, m.time_scaling), 0.0)[:, None]
    q_from = q_all[idx_from]
    q_to = q_all[np.minimum(idx_from + 1, n_b - 1)]
    config = q_from * (1.0 - s) + q_to * s
    settle = scenario.tolerances.settle
    dwell_start = np.where(seg == 0, 0.0, seg * seg_len)
    task = ~moving & ((time - dwell_start >= settle) | (seg == 0))
    labels = [names[i] for i in idx_from]
    events = [
        Event(float(k * 2 * seg_len - seg_len), "branch_switch", f"{names[k - 1]} -> {names[k]}")
        for k in range(1, n_b)
    ]
    notes = (f"branches visited: {', '.join(names)}",)
    goal = np.broadcast_to(target, (len(time), 4, 4)).copy()
    return Plan(
        time,
        config,
        mech.commands(config),
        goal,
        task,
        np.zeros(len(time), bool),
        tuple(labels),
        tuple(events),
        notes,
    )


def path_solver(scenario: Scenario, n_samples: int, time_at: TimeAt) -> PathSolver:
    """The piecewise solver of a scenario's path of ``n_samples`` samples at ``time_at``
    (indices -> times): a ``self_motion`` path's, else the one its mechanism follows a
    path with (:meth:`~kinsim.model.mechanism.Mechanism.path_solver`), from its reference."""
    if scenario.motion.kind == "self_motion":
        return _SelfMotion(scenario, time_at)
    path = WholePath(n_samples, time_at, lambda keys: targets(scenario, time_at(keys)))
    return scenario.mechanism.path_solver(reference(scenario), path)


class _SelfMotion:
    """A ``self_motion`` path: the redundant joint's value is a function of time alone."""

    def __init__(self, scenario: Scenario, time_at: TimeAt) -> None:
        self.scenario, self.time_at = scenario, time_at

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        return self_motion(self.scenario, self.time_at(np.arange(start, start + len(goal))))


LOOKAHEAD_STRIDE = 4 * KEY_STRIDE
"""Samples between two looks at each branch along the whole path, for the start branch."""
PLAN_STRIDE = 64
"""Samples between two evaluated ones when the followed commands are checked against the
world (exact all the same: the motion bound evaluates every sample that may collide)."""
WORLD_ROUNDS = 4
"""Times a piece is followed again after the world ruled out a command (each round rules
out more; what still collides then is left for the world check to fail)."""


class PlanStream:
    """Planning, one piece of the path after the other.

    Call it with consecutive pieces of the sample times; each call returns the plan of
    its samples. :attr:`events` and :attr:`notes` hold what planning found so far.
    ``time`` is the whole path's ``n_samples`` sample times where they are not
    ``k * sim.timestep`` (what a run takes).
    """

    def __init__(
        self,
        scenario: Scenario,
        n_samples: int,
        collides: Collides | None = None,
        world: World | None = None,
        time: FloatArray | None = None,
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
        self._time_at = _sample_times(scenario.sim.timestep, time)
        kind = scenario.motion.kind
        self._solver = (
            None
            if kind in ("joint", "branch_tour")
            else path_solver(scenario, n_samples, self._time_at)
        )

    @property
    def solver_check(self) -> SolverCheck | None:
        """A user's IK function's failures against kinsim's own IK (None for kinsim's)."""
        return self._solver.check if isinstance(self._solver, UserPath) else None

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
                    targets(sc, self._time_at(keys)), 0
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
            joint = sc.motion.kind == "joint"
            p = _joint(sc, time) if joint else _branch_tour(sc, time, self._ref)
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


def _sample_times(timestep: float, time: FloatArray | None) -> TimeAt:
    """Indices -> sample times: ``time[k]``, else ``k * timestep``."""
    if time is None:
        return lambda k: k.astype(np.float64) * timestep
    given = np.asarray(time, dtype=np.float64)
    return lambda k: given[k]
