"""Render the README picture: the PUMA 560 drawing its circle (scenarios/puma_circle.toml).

The picture is the committed scene (``models/puma560/scene.xml``: the model ``kinsim run``
simulates, on its pedestal and floor, lit, seen through its ``overview`` camera); nothing
is added to the model. The arm is posed at the IK command of one sample of the scenario's
plan; the circle's target path is drawn over it as small spheres joined by a thin line,
with the tool frame's axes. The camera is framed as the scene's overview camera is
(:func:`kinsim.physics.scene.fit_camera`), on the posed arm and the path, from above.
Rendering is offscreen (EGL).

Usage:
    python benchmarks/figure.py [--out benchmarks/figures/puma_circle.png] [--at 0.6]

Prints the render time and the file size.
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np
from PIL import Image

from kinsim.physics.engine import mujoco
from kinsim.physics.harness import Simulation
from kinsim.physics.scene import fit_camera, visible_points
from kinsim.scenario.load import load_scenario
from kinsim.scenario.plan import plan
from kinsim.scenario.trajectory import sample_times

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "puma_circle.toml"
WIDTH, HEIGHT = 640, 480
VIEW = (125.0, -34.0)
"""Camera azimuth and elevation [deg]: from the front right and above, to see the circle
open (the overview camera's -22 deg would show it nearly edge-on)."""
SCENE = ROOT / "models" / "puma560" / "scene.xml"
"""The committed scene: floor, pedestal, flange, light and the ``overview`` camera."""


def _add_sphere(scene: mujoco.MjvScene, pos: np.ndarray, radius: float, rgba: list[float]) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        mujoco.mjtGeom.mjGEOM_SPHERE,
        np.array([radius, 0.0, 0.0]),
        np.asarray(pos, dtype=float),
        np.eye(3).ravel(),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def _add_segment(
    scene: mujoco.MjvScene, a: np.ndarray, b: np.ndarray, width: float, rgba: list[float]
) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        g,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        np.zeros(3),
        np.zeros(3),
        np.eye(3).ravel(),
        np.asarray(rgba, dtype=np.float32),
    )
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, width, a, b)
    scene.ngeom += 1


AXIS_LENGTH = 0.12
"""[m]"""


def render(at: float, out: Path) -> tuple[float, int]:
    """Render the picture at fraction ``at`` of the path; returns (seconds, bytes)."""
    scenario = load_scenario(SCENARIO)
    robot = scenario.mechanism
    sim = Simulation(robot, scenario.sim, scenario.obstacles)
    times = sample_times(scenario.motion.duration, scenario.sim.timestep)
    p = plan(scenario, times, sim.collisions)
    assert p.targets is not None
    k = round(at * (len(times) - 1))

    model = mujoco.MjModel.from_xml_path(str(SCENE))
    model.vis.global_.offwidth = max(WIDTH, model.vis.global_.offwidth)
    model.vis.global_.offheight = max(HEIGHT, model.vis.global_.offheight)
    data = mujoco.MjData(model)
    for name, q in zip(robot.actuated_names, p.commands[k], strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = q
    mujoco.mj_forward(model, data)

    # The overview camera is framed at home; here the arm is posed elsewhere, so the same
    # framing (kinsim.physics.scene.fit_camera) is applied to the posed arm and its path.
    path = p.targets[::50, :3, 3]
    fit = fit_camera(np.vstack([visible_points(model, data), path]), VIEW[0], VIEW[1])
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = fit.center
    cam.distance = fit.distance
    cam.azimuth = VIEW[0]
    cam.elevation = VIEW[1]

    start = time.perf_counter()
    with mujoco.Renderer(model, HEIGHT, WIDTH) as renderer:
        renderer.update_scene(data, camera=cam)
        scene = renderer.scene
        for a, b in itertools.pairwise(path):
            _add_segment(scene, a, b, 0.002, [1.0, 0.85, 0.1, 1.0])
        for point in path[::2]:
            _add_sphere(scene, point, 0.007, [1.0, 0.6, 0.0, 1.0])
        # The tool frame (x red, y green, z blue): the wrist points down, as commanded.
        tool = data.site("tool")
        for axis in range(3):
            tip = tool.xpos + AXIS_LENGTH * tool.xmat.reshape(3, 3)[:, axis]
            rgba = [0.1, 0.1, 0.1, 1.0]
            rgba[axis] = 0.9
            _add_segment(scene, tool.xpos, tip, 0.006, rgba)
        pixels = renderer.render()
    seconds = time.perf_counter() - start
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels).save(out, optimize=True)
    return seconds, out.stat().st_size


def main() -> None:
    """Render and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks" / "figures" / "puma_circle.png"
    )
    parser.add_argument("--at", type=float, default=0.6, help="fraction of the path (0..1)")
    args = parser.parse_args()
    seconds, size = render(args.at, args.out)
    print(f"{args.out}: {WIDTH}x{HEIGHT}, {size / 1024:.0f} kB, rendered in {seconds:.2f} s")


if __name__ == "__main__":
    main()
