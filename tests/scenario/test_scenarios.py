"""Every scenario in scenarios/ runs, meets its expectation, and records what it reports.

The recordings are read back with ``rerun.chunk.RrdReader`` (directly, for the entity
list, and through :func:`kinsim.replay.read_recording` for values) so that the file, not
the runner's memory, is what is checked.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from kinsim.ik.robot import load_robot
from kinsim.jobs.run import run_scenario
from kinsim.recording.baseline import compare_to_baseline
from kinsim.recording.read import read_recording
from kinsim.recording.write import RunData
from kinsim.scenario.load import load_scenario, scenario_files
from kinsim.scenario.result import ScenarioResult

pytestmark = pytest.mark.slow  # MuJoCo physics: seconds, and still run in CI

ROOT = Path(__file__).resolve().parents[2]
FILES = scenario_files(ROOT / "scenarios")
BASELINES = ROOT / "scenarios" / "baselines"


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, ScenarioResult]:
    logs = tmp_path_factory.mktemp("logs")
    return {f.stem: run_scenario(load_scenario(f), logs) for f in FILES}


def test_there_are_scenarios_for_the_lecture() -> None:
    names = {f.stem for f in FILES}
    robots = {load_scenario(f).robot for f in FILES}
    assert {"planar_3r", "planar_rpr", "puma560", "stanford"} <= robots
    assert {"fivebar", "doggy"} <= robots
    assert len(names) >= 11


@pytest.mark.parametrize("name", [f.stem for f in FILES])
def test_scenario_meets_its_expectation(runs: dict[str, ScenarioResult], name: str) -> None:
    r = runs[name]
    sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    assert r.ok, f"{name}: verdict {r.verdict}, expected {r.expected}: {r.reasons}"
    # A serial chain's model is its DH table to rounding; a closed chain's loop is closed
    # by a soft equality constraint, bounded by the scenario (and by 0.01 mm at most).
    assert r.max_consistency <= (min(sc.tolerances.consistency, 1e-5) if sc.linkage else 1e-9)
    if r.expected == "unreachable":
        assert r.ik_failures > 0
        assert any(e.kind == "unreachable" for e in r.events)


@pytest.mark.parametrize("name", [f.stem for f in FILES])
def test_recording_holds_what_was_reported(runs: dict[str, ScenarioResult], name: str) -> None:
    import rerun.chunk

    r = runs[name]
    path = Path(r.recording)
    assert path.is_file()
    entities = {str(c.entity_path).lstrip("/") for c in rerun.chunk.RrdReader(path).stream()}
    for needed in (
        "joints/q_cmd",
        "joints/q_sim",
        "errors/consistency",
        "errors/tracking",
        "errors/tracking_rot",
        "singularity/manipulability",
        "world/tool_cmd",
        "world/tool_sim",
        "meta/run",
        "meta/scenario",
        "meta/summary",
    ):
        assert needed in entities, f"{name}: {needed} missing from {path}"
    assert any(e.startswith("world/bodies/") for e in entities)

    rec = read_recording(path)
    assert rec.scenario == name
    assert rec.summary["verdict"] == r.verdict
    # The maxima the runner reported are the maxima of the recorded series.
    assert float(np.max(rec["errors/consistency"].values)) == r.max_consistency
    data: RunData = r.data
    sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    stride = sc.record.stride(sc.sim.timestep)
    tracking = rec["errors/tracking"]
    assert float(np.max(tracking.values)) >= r.max_tracking
    if not r.events and round(sc.tolerances.settle / sc.sim.timestep) % stride == 0:
        # Each recorded interval keeps its largest error: the judged maximum is recorded.
        settled = tracking.time >= sc.tolerances.settle - 1e-9
        assert float(np.max(tracking.values[settled])) == r.max_tracking
    if not math.isnan(r.max_task):
        assert "errors/task" in rec
    # Poses and joints every `stride` steps, and the last step.
    kept = np.unique(np.r_[np.arange(0, r.steps, stride), r.steps - 1])
    assert len(rec["joints/q_sim"].time) == len(kept)
    np.testing.assert_array_equal(rec["joints/q_cmd"].values, data.q_cmd[kept])


def test_puma_circle_tracks_within_a_millimetre_with_gravity(
    runs: dict[str, ScenarioResult],
) -> None:
    r = runs["puma_circle"]
    sc = load_scenario(ROOT / "scenarios" / "puma_circle.toml")
    assert sc.motion.radius == pytest.approx(0.1)
    assert sc.motion.duration == pytest.approx(4.0)
    assert sc.sim.gravity
    assert r.max_tracking <= 1e-3
    assert r.max_task <= 1e-3
    assert r.max_consistency <= 1e-9
    # Independent check of the task: the simulated tool stays on the circle.
    data: RunData = r.data
    tool = np.asarray(data.tool_sim)[data.time >= 0.2]
    radial = np.linalg.norm(tool[:, :2] - np.array(sc.motion.center[:2]), axis=1)
    assert np.max(np.abs(radial - 0.1)) <= 1e-3
    assert np.max(np.abs(tool[:, 2] - sc.motion.center[2])) <= 1e-3


def test_obstacle_rules_out_the_nearest_branch(runs: dict[str, ScenarioResult]) -> None:
    from kinsim.physics.harness import Simulation

    sc = load_scenario(ROOT / "scenarios" / "puma_obstacle.toml")
    r = runs["puma_obstacle"]
    robot = load_robot(sc.robot)
    target = r.data.q_cmd[0]
    sol = robot.ik(robot.fk(target), q_ref=np.asarray(sc.q_start))
    sim = Simulation(robot, sc.sim, sc.obstacles)
    hits = sim.collisions(sol.q)
    assert hits[0], "the nearest branch should be blocked by the obstacle"
    assert not sim.collisions(target[None])[0]
    assert r.start_branch != sol.branches[0]
    # ...and what was taken is the nearest of the branches that stay free of the box, the
    # floor, the pedestal and the arm itself all along the path (seen every 20 samples).
    from kinsim.scenario.plan import targets

    times = np.arange(0, len(r.data.time), 20) * sc.sim.timestep
    blocked: set[str] = set()
    for goal in targets(sc, times):
        at = robot.ik(goal, q_ref=np.asarray(sc.q_start))
        blocked |= {b for b, h in zip(at.branches, sim.collisions(at.q), strict=True) if h}
    free = [b for b in sol.branches if b not in blocked]
    assert free
    assert r.start_branch == free[0]


def test_branch_tour_visits_every_admissible_branch(runs: dict[str, ScenarioResult]) -> None:
    sc = load_scenario(ROOT / "scenarios" / "puma_branch_tour.toml")
    robot = load_robot(sc.robot)
    sol = robot.ik(sc.motion.pose_array()[0])
    r = runs["puma_branch_tour"]
    switches = [e for e in r.events if e.kind == "branch_switch"]
    assert len(switches) == len(sol.q) - 1 >= 1
    assert r.max_task <= 1e-3


def test_unreachable_stretch_is_reported_with_its_time(runs: dict[str, ScenarioResult]) -> None:
    r = runs["puma_leaves_workspace"]
    first = next(e for e in r.events if e.kind == "unreachable")
    sc = load_scenario(ROOT / "scenarios" / "puma_leaves_workspace.toml")
    robot = load_robot(sc.robot)
    # The first unreachable sample is the first target IK rejects, the one before it is not.
    data: RunData = r.data
    target = np.asarray(data.target_path)
    k = int(np.searchsorted(data.time, first.time))
    pose = sc.motion.pose_array()[0].copy()
    pose[:3, 3] = target[k]
    assert robot.ik(pose).reachable is False
    pose[:3, 3] = target[k - 1]
    assert robot.ik(pose).reachable is True
    assert np.all(np.isfinite(data.q_cmd))


@pytest.mark.parametrize("name", [f.stem for f in FILES])
def test_run_matches_committed_baseline(runs: dict[str, ScenarioResult], name: str) -> None:
    diffs = compare_to_baseline(
        runs[name].data, BASELINES / f"{name}.rrd", ignore_summary=("wall_time", "record_time")
    )
    assert not diffs, "\n".join(str(d) for d in diffs)


def test_baseline_comparison_catches_a_perturbed_joint(runs: dict[str, ScenarioResult]) -> None:
    data: RunData = runs["puma_circle"].data
    q_sim = np.array(data.q_sim)
    k = len(q_sim) // 2
    q_sim[k:, 2] += 1e-4
    fields = {f: getattr(data, f) for f in data.__dataclass_fields__}
    fields["q_sim"] = q_sim
    diffs = compare_to_baseline(RunData(**fields), BASELINES / "puma_circle.rrd")
    assert diffs
    d = diffs[0]
    assert d.scenario == "puma_circle"
    assert "q_sim" in d.series
    assert d.time is not None
    assert abs(d.time - data.time[k]) <= 0.02
    assert "puma_circle" in str(d)
    assert "q_sim" in str(d)


def test_fivebar_end_point_follows_the_figure_eight(runs: dict[str, ScenarioResult]) -> None:
    from kinsim.model.catalog import load_linkage
    from kinsim.model.fivebar import PIVOT_HEIGHT, fivebar_points

    r = runs["fivebar_figure_eight"]
    fb = load_linkage("fivebar")
    data: RunData = r.data
    # The simulated end point (MuJoCo site E, in the world's vertical x-z plane: lecture
    # y is world z above the pivots' stand) against the figure eight written out by hand:
    # x = cx + ax sin(2 pi s), y = cy + ay sin(4 pi s), s quintic.
    sc = load_scenario(ROOT / "scenarios" / "fivebar_figure_eight.toml")
    tau = np.asarray(data.time) / sc.motion.duration
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    cx, cy = sc.motion.center
    ax, ay = sc.motion.amplitude
    expected = np.c_[cx + ax * np.sin(2 * np.pi * s), cy + ay * np.sin(4 * np.pi * s)]
    world = np.asarray(data.tool_sim)
    tool = np.c_[world[:, 0], world[:, 2] - PIVOT_HEIGHT, world[:, 1]]
    settled = np.asarray(data.time) >= 0.2
    assert np.max(np.linalg.norm(tool[settled, :2] - expected[settled], axis=1)) <= 1e-3
    assert np.max(np.abs(tool[:, 2])) <= 1e-9
    # The commanded cranks put E on the path (the lecture's IK, checked by its forward).
    home = fivebar_points(fb, fb.home_angles())["E"]
    assert np.linalg.norm(home - expected[0]) <= 1e-3


def _panda_with_box(sc_name: str) -> tuple[Any, Any, int]:
    """MuJoCo's own model of the committed Panda with the scenario's box added, and its id."""
    sc = load_scenario(ROOT / "scenarios" / f"{sc_name}.toml")
    (box,) = sc.obstacles
    spec = mujoco.MjSpec.from_file(str(ROOT / "models" / "panda" / "panda.xml"))
    g = spec.worldbody.add_geom()
    g.name, g.type = "test_box", mujoco.mjtGeom.mjGEOM_BOX
    g.pos, g.size = list(box.pos), list(box.size)
    g.contype, g.conaffinity = 3, 3
    model = spec.compile()
    return (
        model,
        mujoco.MjData(model),
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "test_box"),
    )


def _touches_box(q: np.ndarray, model: Any, data: Any, box: int) -> np.ndarray:
    hits = np.zeros(len(q), bool)
    for i, qi in enumerate(q):
        data.qpos[:] = qi
        mujoco.mj_forward(model, data)
        con = data.contact[: data.ncon]
        hits[i] = bool(np.any((con.geom1 == box) | (con.geom2 == box)))
    return hits


def test_redundancy_takes_the_elbow_around_the_box(runs: dict[str, ScenarioResult]) -> None:
    """panda_line's own solution runs its elbow through the box (MuJoCo's collision, not
    kinsim's); on the same line, solving over joint 7 finds a path clear of it all the way."""
    model, data, box = _panda_with_box("panda_redundant_obstacle")
    line, around = runs["panda_line"].data, runs["panda_redundant_obstacle"].data
    assert np.mean(_touches_box(np.asarray(line.q_cmd), model, data, box)) >= 0.9
    assert not np.any(_touches_box(np.asarray(around.q_cmd), model, data, box))
    assert not np.any(_touches_box(np.asarray(around.q_sim), model, data, box))
    # The same straight line: the targets agree, and the simulated tool keeps to them.
    assert np.allclose(np.asarray(line.target_path), np.asarray(around.target_path), atol=1e-12)
    tool = np.asarray(around.tool_sim)[around.time >= 0.2]
    assert (
        np.max(np.linalg.norm(tool - np.asarray(around.target_path)[around.time >= 0.2], axis=1))
        <= 1e-4
    )
    # The note names the nearest branches and counts the rest (22 at the first sample).
    (note,) = [n for n in runs["panda_redundant_obstacle"].notes if "first sample" in n]
    assert "and 14 more; in collision: " in note
    assert note.endswith("taken: joint7=9.222deg/left/up/flip")
    # ...with a different joint 7 from panda_line's.
    assert np.min(np.abs(np.asarray(around.q_cmd)[:, 6] - np.asarray(line.q_cmd)[:, 6])) > 0.05


def test_self_motion_moves_the_arm_and_holds_the_tool(runs: dict[str, ScenarioResult]) -> None:
    """Joint 7 sweeps 0 -> 100 deg; MuJoCo's own FK of every command puts the tool on the
    pose (to 1e-9 m), the simulated tool stays within 0.1 mm, the elbow moves."""
    sc = load_scenario(ROOT / "scenarios" / "panda_self_motion.toml")
    r = runs["panda_self_motion"]
    q = np.asarray(r.data.q_cmd)
    assert q[0, 6] == pytest.approx(0.0, abs=1e-12)
    assert q[-1, 6] == pytest.approx(math.radians(100.0), abs=1e-12)
    assert np.all(np.diff(q[:, 6]) >= -1e-15)
    model = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "panda" / "panda.xml"))
    data = mujoco.MjData(model)
    tool = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    pose = sc.motion.pose_array()[0]
    for qi in q[:: max(1, len(q) // 400)]:
        data.qpos[:] = qi
        mujoco.mj_kinematics(model, data)
        assert np.linalg.norm(data.site_xpos[tool] - pose[:3, 3]) <= 1e-9
        assert np.allclose(data.site_xmat[tool].reshape(3, 3), pose[:3, :3], atol=1e-9)
    held = np.asarray(r.data.tool_sim)[r.data.time >= 0.2]
    assert np.max(np.linalg.norm(held - pose[:3, 3], axis=1)) <= 1e-4
    assert np.ptp(q[:, :6], axis=0).max() > math.radians(20.0)
