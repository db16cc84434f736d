"""Planning: a path -> targets -> every solution -> one followed branch -> commands.

For any mechanism: the path is sampled in time (:mod:`kinsim.scenario.trajectory`), its
targets are solved by the mechanism (:meth:`~kinsim.model.mechanism.Mechanism.solve_path`),
the IK policy filters the solutions (``branch``: one label; ``collision_free``: those
MuJoCo finds free), and :func:`~kinsim.scenario.follow.follow` picks one per sample.
A joint path commands the joints directly; a branch tour dwells on every solution of one
pose in turn.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kinsim.errors import ScenarioError
from kinsim.ik.redundant_path import holds_branch, sweep
from kinsim.ik.robot import Robot
from kinsim.model.mechanism import PathSolutions, Task, planar_poses
from kinsim.model.transforms import FloatArray
from kinsim.scenario.events import Event
from kinsim.scenario.follow import distance, follow
from kinsim.scenario.spec import Scenario
from kinsim.scenario.trajectory import (
    circle_path,
    joint_path,
    lissajous,
    pose_path,
    time_scale,
)

Collides = Callable[[FloatArray], np.ndarray]
"""Collision query: configurations ``(N, m)`` -> ``(N,)`` bool (obstacle or self-contact)."""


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


def plan(scenario: Scenario, time: FloatArray, collides: Collides | None = None) -> Plan:
    """Commands at every sample, by the scenario's IK policy."""
    mech = scenario.mechanism
    m = scenario.motion
    ref = reference(scenario)
    n_t = len(time)
    if m.kind == "joint":
        q = joint_path(time, m.duration, m.waypoints, m.time_scaling)
        return Plan(
            time,
            q,
            mech.commands(q),
            None,
            np.zeros(n_t, bool),
            np.zeros(n_t, bool),
            ("joint",) * n_t,
        )
    if m.kind == "branch_tour":
        return _branch_tour(scenario, time, ref)

    goal = targets(scenario, time)
    sol = self_motion(scenario, time) if m.kind == "self_motion" else mech.solve_path(goal, ref)
    q, valid, labels = sol.q, sol.valid, sol.labels
    notes: list[str] = list(sol.notes)
    if scenario.ik_policy == "branch":
        valid = valid & branch_mask(scenario, sol)
    elif scenario.ik_policy == "collision_free" and collides is not None:
        hits = colliding_solutions(q, valid, collides)
        notes += collision_note(q, valid, hits, labels, ref)
        valid = valid & ~hits
    config, unreachable, branch, events = follow(time, q, valid, labels, ref)
    if mech.start_note and branch:
        notes.append(mech.start_note.format(branch[0]))
    return Plan(
        time,
        config,
        mech.commands(config),
        goal,
        ~unreachable,
        unreachable,
        tuple(branch),
        tuple(events),
        tuple(notes),
    )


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
    robot = scenario.mechanism
    assert isinstance(robot, Robot)
    return sweep(robot, m.pose_array()[0], values)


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
