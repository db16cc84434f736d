"""Benchmark: the open testbed. Vendor URDFs imported, built-ins exported, user code graded.

Run: python benchmarks/open.py

Prints, measured in the same run:
* every vendor arm of ``tests/data/urdf`` imported (``kinsim import``): its certificate
  (10,000 random configurations, max position and rotation error of the DH table against
  MuJoCo's FK of the vendor's file), the IK kinsim recognises for it, the import time;
* every built-in robot exported as a URDF and proven by MuJoCo (``kinsim export --urdf``);
* ``kinsim grade fk`` of the lecture's hand-written PUMA 560 FK and ``kinsim grade ik`` of
  a function wrapping kinsim's own IK, with their wall times; the overhead of a call
  through the child process against the same function called in process.
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import numpy as np

from kinsim.ik.closed import closed_form, complete_form
from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.user_solvers.sandbox import InProcess, Sandbox, UserFunction
from kinsim.jobs.grade import grade
from kinsim.model.catalog import builtin_robot_names
from kinsim.physics.importer import import_robot
from kinsim.physics.urdf_export import export_urdf

TESTS = Path(__file__).resolve().parents[1] / "tests"
ARMS = [
    ("ur3_robot.urdf", "tool0"),
    ("ur5_robot.urdf", "tool0"),
    ("ur10_robot.urdf", "tool0"),
    ("panda.urdf", "panda_link8"),
    ("kinova.urdf", "j2s6s200_end_effector"),
    ("xarm7.urdf", None),
    ("z1.urdf", "gripperStator"),
    ("so100.urdf", "gripper"),
]


def main() -> None:
    print("kinsim import, vendor URDFs (example-robot-data 6.0.0), 10,000 configurations:")
    print(
        f"  {'file':<16} {'tip':<22} {'joints':<8} {'pos err [m]':>11} {'rot err [rad]':>13}"
        f" {'IK':<36} {'time [s]':>8}"
    )
    for file, tip in ARMS:
        start = time.perf_counter()
        got = import_robot(TESTS / "data" / "urdf" / file, tip=tip)
        seconds = time.perf_counter() - start
        arm = Robot(got.table)
        form = closed_form(arm) or complete_form(arm)
        cert = got.certificate
        print(
            f"  {file:<16} {got.chain.tip:<22} {got.table.joint_types:<8} "
            f"{cert.position_error:>11.2e} {cert.rotation_error:>13.2e} "
            f"{form.method if form else 'numeric':<36} {seconds:>8.3f}"
        )
    print("kinsim export --urdf, built-in robots, proven by MuJoCo loading the URDF back:")
    for name in builtin_robot_names():
        start = time.perf_counter()
        _, cert = export_urdf(load_robot(name))
        print(
            f"  {name:<12} {cert.position_error:.2e} m {cert.rotation_error:.2e} rad "
            f"{time.perf_counter() - start:.3f} s"
        )
    user = TESTS / "data" / "user"
    robot = load_robot("puma560")
    for kind, spec in (("fk", "lecture_fk.py:fk"), ("ik", "mistakes.py:ik_kinsim")):
        start = time.perf_counter()
        report = grade(kind, str(user / spec), robot)
        failed = sum(not c.passed for c in report.checks)
        print(
            f"kinsim grade {kind} {spec} --robot puma560: {report.calls} calls, "
            f"{len(report.checks) - failed}/{len(report.checks)} checks pass, "
            f"{time.perf_counter() - start:.2f} s, {report.speed_us['median']:.0f} us median a call"
        )
    q = robot.random_q(2000, np.random.default_rng(0))
    args = [(x,) for x in q]
    with Sandbox(UserFunction.parse(str(user / "lecture_fk.py:fk")), robot.table) as box:
        start = time.perf_counter()
        box.call(args)
        child = (time.perf_counter() - start) / len(args)
    spec = importlib.util.spec_from_file_location("lecture_fk", user / "lecture_fk.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    start = time.perf_counter()
    InProcess(module.fk, robot.table).call(args)
    direct = (time.perf_counter() - start) / len(args)
    print(
        f"a call through the child process: {child * 1e6:.0f} us; in process: "
        f"{direct * 1e6:.0f} us (x{child / direct:.1f}); 2,000 calls"
    )


if __name__ == "__main__":
    main()
