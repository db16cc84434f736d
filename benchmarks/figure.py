"""Render the README picture: the PUMA 560 drawing its circle (scenarios/puma_circle.toml).

The robot is the MuJoCo model that ``kinsim run`` simulates (``kinsim.Simulation``),
with a floor and a light added for the picture only. It is posed at the IK command of one
sample of the scenario's plan; the circle's target path is drawn as small spheres joined by
a thin line, the current target as a larger sphere. Rendering is offscreen (EGL).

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
from kinsim.scenario.load import load_scenario
from kinsim.scenario.plan import plan
from kinsim.scenario.trajectory import sample_times

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "puma_circle.toml"
WIDTH, HEIGHT = 640, 480
FLOOR_Z = -0.67
"""Floor height [m] below the shoulder, about the PUMA 560's pedestal."""


def _with_floor_and_light(xml: str) -> mujoco.MjModel:
    """The simulated model plus a checker floor, a skybox and a light (picture only)."""
    spec = mujoco.MjSpec.from_string(xml)
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.3, 0.5, 0.7],
        rgb2=[0.0, 0.0, 0.0],
        width=512,
        height=3072,
    )
    spec.add_texture(
        name="ground",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        mark=mujoco.mjtMark.mjMARK_EDGE,
        rgb1=[0.2, 0.3, 0.4],
        rgb2=[0.1, 0.2, 0.3],
        markrgb=[0.8, 0.8, 0.8],
        width=300,
        height=300,
    )
    mat = spec.add_material(name="ground", texuniform=True, texrepeat=[8, 8], reflectance=0.15)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "ground"
    spec.worldbody.add_light(pos=[0.5, -0.5, 2.5], dir=[-0.2, 0.2, -1.0], castshadow=True)
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[2.0, 2.0, 0.05],
        pos=[0.0, 0.0, FLOOR_Z],
        material="ground",
        contype=0,
        conaffinity=0,
    )
    # A pedestal under the shoulder (frame 0 is at the shoulder in the lecture's table),
    # so that the arm does not float; it takes no part in any simulation.
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.07, (-FLOOR_Z - 0.06) / 2, 0.0],
        pos=[0.0, 0.0, (FLOOR_Z - 0.06) / 2],
        rgba=[0.35, 0.36, 0.4, 1.0],
        contype=0,
        conaffinity=0,
    )
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.global_.offwidth = WIDTH
    spec.visual.global_.offheight = HEIGHT
    return spec.compile()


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

    model = _with_floor_and_light(sim.xml)
    data = mujoco.MjData(model)
    for name, q in zip(robot.actuated_names, p.commands[k], strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = q
    mujoco.mj_forward(model, data)

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.3, 0.06, 0.07]
    cam.distance = 1.5
    cam.azimuth = 125.0
    cam.elevation = -34.0

    start = time.perf_counter()
    with mujoco.Renderer(model, HEIGHT, WIDTH) as renderer:
        renderer.update_scene(data, camera=cam)
        scene = renderer.scene
        path = p.targets[::50, :3, 3]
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
