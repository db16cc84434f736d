"""The calibration's parameterised FK and its analytic identification Jacobian, against
kinsim's own FK and against central finite differences, over many seeded samples."""

from __future__ import annotations

import numpy as np
import pytest

import kinsim
from kinsim.calibration.kinematics import pose_jacobian, poses
from kinsim.calibration.parameters import ParameterSpace
from kinsim.model.model_text import model_text
from kinsim.model.modelfile import parse_model
from kinsim.model.transforms import rotation_log

SERIAL = ["puma560", "ur5e", "stanford", "panda", "planar_3r", "planar_rpr"]


def tables() -> list[tuple[str, kinsim.DHTable]]:
    out = []
    for name in SERIAL:
        t = kinsim.load_robot(name).table
        out += [(f"{name}-modified", t.to_modified()), (f"{name}-standard", t.to_standard())]
    return out


def beta_free(space: ParameterSpace, x: np.ndarray) -> np.ndarray:
    return np.where([p.field == "beta" for p in space.parameters], 0.0, x)


@pytest.mark.parametrize(("label", "table"), tables(), ids=[t[0] for t in tables()])
def test_nominal_poses_are_kinsim_fk(label: str, table: kinsim.DHTable) -> None:
    robot = kinsim.Robot(table)
    space = ParameterSpace(table)
    q = robot.random_q(200, np.random.default_rng(1))
    np.testing.assert_allclose(poses(space, np.zeros(space.size), q), robot.fk(q), atol=1e-14)


@pytest.mark.parametrize(("label", "table"), tables(), ids=[t[0] for t in tables()])
def test_changed_table_is_the_written_table(label: str, table: kinsim.DHTable) -> None:
    """table_at(x) (then written as a model file and read back) has the FK of x."""
    robot = kinsim.Robot(table)
    space = ParameterSpace(table)
    rng = np.random.default_rng(2)
    for _ in range(5):
        x = beta_free(space, rng.normal(0.0, 1e-2, space.size))
        q = robot.random_q(100, rng)
        changed = space.table_at(x, "changed")
        assert changed.convention is table.convention
        assert changed.joint_names == table.joint_names
        np.testing.assert_allclose(kinsim.Robot(changed).fk(q), poses(space, x, q), atol=1e-13)
        import tomllib

        again = parse_model(tomllib.loads(model_text(changed)), "again.toml")
        np.testing.assert_allclose(kinsim.Robot(again).fk(q), poses(space, x, q), atol=1e-12)


@pytest.mark.parametrize(("label", "table"), tables(), ids=[t[0] for t in tables()])
def test_jacobian_matches_finite_differences(label: str, table: kinsim.DHTable) -> None:
    robot = kinsim.Robot(table)
    space = ParameterSpace(table)
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(4):  # parameters away from nominal too: the Jacobian is exact anywhere
        x = rng.normal(0.0, 2e-2, space.size)
        q = robot.random_q(64, rng)
        _, jac = pose_jacobian(space, x, q)
        num = np.zeros_like(jac)
        for k in range(space.size):
            e = np.zeros(space.size)
            e[k] = h
            plus, minus = poses(space, x + e, q), poses(space, x - e, q)
            num[:, :3, k] = (plus[:, :3, 3] - minus[:, :3, 3]) / (2 * h)
            rel = plus[:, :3, :3] @ np.swapaxes(minus[:, :3, :3], 1, 2)
            num[:, 3:, k] = rotation_log(rel) / (2 * h)
        scale = max(1.0, robot.reach)
        np.testing.assert_allclose(jac, num, atol=2e-8 * scale)


def test_names_follow_the_tables_convention() -> None:
    puma = kinsim.load_robot("puma560").table
    modified = ParameterSpace(puma).names
    assert modified[:6] == ("base.x", "base.y", "base.z", "base.rx", "base.ry", "base.rz")
    assert modified[-6:] == ("tool.x", "tool.y", "tool.z", "tool.rx", "tool.ry", "tool.rz")
    assert "joint3.beta" in modified
    assert "joint2.d" not in modified
    standard = ParameterSpace(puma.to_standard())
    # A standard table's link twist and length of joint 2 are the walk's row 3's.
    assert "joint2.beta" in standard.names
    assert "joint2.a" in standard.names
    assert [h.name for h in standard.held] == ["joint2.d"]
    ur = ParameterSpace(kinsim.load_robot("ur5e").table)  # axes 2, 3, 4 parallel
    assert [h.name for h in ur.held] == ["joint2.d", "joint3.d"]
    assert {"joint2.beta", "joint3.beta"} <= set(ur.names)
    plain = ParameterSpace(puma, hayati=False)
    assert "joint2.d" in plain.names
    assert not plain.held
    assert not any(p.field == "beta" for p in plain.parameters)
