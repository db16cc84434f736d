"""Every inverse-kinematics branch of one PUMA 560 pose, each checked by forward kinematics.

The pose is the tool pose of the lecture's test configuration (0, 30, -90, 0, 45, 0) deg.
The closed form gives eight branches (shoulder left/right, elbow up/down, wrist
noflip/flip); kinsim keeps the ones outside the lecture's joint limits too, marked.

Run: ``python examples/ik_branches.py`` (exit 0 when all eight reach the pose to 1e-9).
"""

from __future__ import annotations

import sys

import numpy as np

import kinsim


def main() -> int:
    robot = kinsim.load_robot("puma560")
    q_test = np.radians([0.0, 30.0, -90.0, 0.0, 45.0, 0.0])
    target = robot.fk(q_test)  # world_T_tool
    sol = robot.ik(target)
    print(f"{sol.method}: {len(sol.all_q)} branches, {len(sol.q)} within the joint limits")
    worst = 0.0
    for q, branch, inside in zip(sol.all_q, sol.all_branches, sol.within_limits, strict=True):
        # An independent check: FK of each answer against the target, by kinsim's own FK.
        err = kinsim.pose_error(robot.fk(q), target)
        worst = max(worst, float(err.position), float(err.rotation))
        joints = " ".join(f"{v:8.2f}" for v in np.degrees(q))
        limits = "ok     " if inside else "outside"
        print(f"  {branch:<18} {joints}  {limits}  FK error {float(err.position):.1e} m")
    found = any(np.allclose(q, q_test, atol=1e-9) for q in sol.q)
    ok = len(sol.all_q) == 8 and worst < 1e-9 and found
    print(f"the test configuration among them: {found}; worst FK error {worst:.1e}")
    print("all eight branches verified by FK" if ok else "IK branches FAILED the FK check")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
