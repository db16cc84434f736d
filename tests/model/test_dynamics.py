"""The makers' dynamics: LinkInertia, the DH row's motor fields, model files and the data.

The published tables are kept in tests/data/published_dynamics/ in the source's own frames
and units; the centres of mass are placed in the world here by the source's own DH
convention (a few lines of numpy below, not kinsim's kinematics) and compared with where
kinsim's loaded model puts them.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import kinsim
from kinsim.errors import ModelFileError, ParameterError
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHRow, JointType
from kinsim.model.dynamics import (
    LinkInertia,
    modified_to_standard,
    satisfies_triangle_inequality,
    standard_to_modified,
)
from kinsim.model.model_text import model_text
from kinsim.model.modelfile import parse_model

PUBLISHED = Path(__file__).parents[1] / "data" / "published_dynamics"
ARMS = ("ur5e", "panda", "puma560", "stanford", "planar_3r", "planar_rpr")


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _dx(a: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 3] = a
    return m


def _dz(d: float) -> np.ndarray:
    m = np.eye(4)
    m[2, 3] = d
    return m


def _source_coms(pub: dict[str, Any], q: np.ndarray) -> np.ndarray:
    """The source's centres of mass in the world, placed by its own DH convention."""
    t = np.eye(4)
    out = []
    for k in range(len(pub["mass"])):
        alpha, theta = math.radians(pub["alpha_deg"][k]), math.radians(pub["theta_deg"][k])
        a, d = pub["a"][k], pub["d"][k]
        if pub["convention"] == "standard":
            t = t @ _rz(theta + q[k]) @ _dz(d) @ _dx(a) @ _rx(alpha)
        else:
            t = t @ _rx(alpha) @ _dx(a) @ _rz(theta + q[k]) @ _dz(d)
        out.append((t @ np.array([*pub["com"][k], 1.0]))[:3])
    return np.array(out)


def _kinsim_coms(robot: Any, q: np.ndarray) -> np.ndarray:
    """kinsim's centres of mass in the world: link k's com in modified-DH frame k."""
    frames = SerialChain(robot.table.to_modified()).fk_all(q)
    return np.array(
        [
            (frames[k + 1] @ np.array([*link.com, 1.0]))[:3]
            for k, link in enumerate(robot.table.links)
        ]
    )


def _published(name: str) -> dict[str, Any]:
    with (PUBLISHED / f"{name}.toml").open("rb") as fh:
        return tomllib.load(fh)


# ---------------------------------------------------------------------------------------
# LinkInertia and DHRow


def test_link_inertia_validates() -> None:
    good = LinkInertia(1.0, (0.0, 0.0, 0.1), (0.1, 0.1, 0.05, 0.0, 0.0, 0.0), "x")
    assert good.satisfies_triangle_inequality
    cases: list[tuple[dict[str, Any], str]] = [
        ({"mass": 0.0}, "mass"),
        ({"mass": -1.0}, "mass"),
        ({"mass": math.nan}, "mass"),
        ({"mass": math.inf}, "mass"),
        ({"com": (0.0, 0.0, math.inf)}, "com"),
        ({"com": (0.0, 0.0, 1e3)}, "com"),
        ({"inertia": (0.1, 0.1, -0.05, 0.0, 0.0, 0.0)}, "inertia"),
        ({"inertia": (0.1, 0.1, 0.0, 0.0, 0.0, 0.0)}, "inertia"),
        ({"inertia": (0.1, 0.1, 0.1, 0.2, 0.0, 0.0)}, "inertia"),
        ({"inertia": (0.1, 0.1, math.nan, 0.0, 0.0, 0.0)}, "inertia"),
    ]
    for kwargs, field in cases:
        with pytest.raises(ParameterError) as info:
            replace(good, **kwargs)
        assert info.value.field == f"LinkInertia.{field}"


def test_triangle_inequality_is_reported_not_refused() -> None:
    thin = LinkInertia(1.0, (0.0, 0.0, 0.0), (0.01, 0.01, 0.05, 0.0, 0.0, 0.0))
    assert not thin.satisfies_triangle_inequality
    assert satisfies_triangle_inequality((1.0, 1.0, 2.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"torque": 0.0}, "torque"),
        ({"torque": -5.0}, "torque"),
        ({"torque": math.nan}, "torque"),
        ({"armature": -0.1}, "armature"),
        ({"armature": math.inf}, "armature"),
        ({"damping": -1.0}, "damping"),
        ({"friction": math.nan}, "friction"),
    ],
)
def test_row_dynamics_validate(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ParameterError) as info:
        DHRow(JointType.REVOLUTE, 0.0, 0.0, 0.0, 0.0, **kwargs)  # type: ignore[arg-type]
    assert info.value.field == f"DHRow.{field}"


def test_row_defaults_keep_old_calls() -> None:
    row = DHRow(JointType.REVOLUTE, 0.0, 0.1, 0.0, 0.0)
    assert (row.torque, row.armature, row.damping, row.friction, row.link) == (
        math.inf,
        None,
        0.0,
        0.0,
        None,
    )


def test_standard_modified_frames_round_trip() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        m = rng.normal(size=(3, 3))
        inertia = m @ m.T + 0.1 * np.eye(3)
        link = LinkInertia(
            2.0,
            tuple(rng.uniform(-1, 1, 3)),
            (*np.diag(inertia), inertia[0, 1], inertia[0, 2], inertia[1, 2]),
        )
        alpha, a = float(rng.uniform(-3, 3)), float(rng.uniform(-1, 1))
        back = modified_to_standard(standard_to_modified(link, alpha, a), alpha, a)
        np.testing.assert_allclose(back.com, link.com, atol=1e-14)
        np.testing.assert_allclose(back.inertia, link.inertia, atol=1e-14)


# ---------------------------------------------------------------------------------------
# Tables: conversions and the written file


@pytest.mark.parametrize("name", ARMS)
def test_conversions_keep_link_inertias(name: str) -> None:
    table = kinsim.load_robot(name).table
    other = table.to_standard() if table.convention.value == "modified" else table.to_modified()
    assert other.links == table.links
    back = other.to_modified() if table.convention.value == "modified" else other.to_standard()
    assert back.links == table.links


@pytest.mark.parametrize("name", ARMS)
def test_model_text_round_trips_dynamics(name: str) -> None:
    table = kinsim.load_robot(name).table
    again = parse_model(tomllib.loads(model_text(table)), "written.toml")
    for row, back in zip(table.rows, again.rows, strict=True):
        assert (row.torque, row.armature, row.damping, row.friction) == (
            back.torque,
            back.armature,
            back.damping,
            back.friction,
        )
        assert row.link is not None
        assert back.link is not None
        assert back.link.mass == row.link.mass
        np.testing.assert_allclose(back.link.com, row.link.com, rtol=1e-15, atol=1e-16)
        np.testing.assert_allclose(back.link.inertia, row.link.inertia, rtol=1e-15, atol=1e-16)


# ---------------------------------------------------------------------------------------
# The built-in arms' data against the published tables


@pytest.mark.parametrize("name", ARMS)
def test_every_arm_has_positive_definite_inertias(name: str) -> None:
    table = kinsim.load_robot(name).table
    assert table.has_dynamics
    for link in table.links:
        assert link is not None
        assert link.source
        assert np.linalg.eigvalsh(link.matrix)[0] > 0.0
    assert np.all(table.torque_limits > 0)
    assert np.all(np.isfinite(table.torque_limits))


@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_masses_torques_and_world_coms_equal_the_published(name: str) -> None:
    pub = _published(name)
    robot = kinsim.load_robot(name)
    assert [link.mass for link in robot.table.links if link] == pub["mass"]
    assert robot.table.torque_limits.tolist() == [float(t) for t in pub["torque"]]
    rng = np.random.default_rng(20261222)
    for q in [np.zeros(robot.dof), *rng.uniform(-math.pi, math.pi, (5, robot.dof))]:
        np.testing.assert_allclose(_kinsim_coms(robot, q), _source_coms(pub, q), atol=1e-12)


def test_puma_akb_masses_and_coms() -> None:
    """AKB's masses exactly; AKB's coms placed by AKB's modified frames (kinsim's lengths
    substituted, q3_AKB = q3 + pi, as the model file's header says) equal kinsim's."""
    pub = _published("puma560")
    robot = kinsim.load_robot("puma560")
    assert [link.mass for link in robot.table.links if link][1:] == pub["mass"][1:]
    akb = dict(pub)
    akb["d"] = [0.0, 0.2435, 0.12446 - 0.2435, 0.4318, 0.0, 0.0]
    akb["a"] = [0.0, 0.0, 0.4318, -0.02032, 0.0, 0.0]
    akb["theta_deg"] = [0.0, 0.0, 180.0, 0.0, 0.0, 0.0]
    rng = np.random.default_rng(5)
    for q in rng.uniform(-math.pi, math.pi, (6, 6)):
        np.testing.assert_allclose(_kinsim_coms(robot, q), _source_coms(akb, q), atol=1e-12)
    armature = [row.armature or 0.0 for row in robot.table.rows]
    np.testing.assert_allclose(armature, np.array(pub["Jm"]) * np.array(pub["G"]) ** 2)


def test_total_moving_masses() -> None:
    # UR5e: the six links after the joints, the 3.761 kg shoulder included (the base is fixed).
    assert kinsim.load_robot("ur5e").table.moving_mass == pytest.approx(17.7, abs=1e-12)
    # Panda: links 1-7 (link 0 and the hand are not in the table).
    assert kinsim.load_robot("panda").table.moving_mass == pytest.approx(16.062132, abs=1e-9)
    # PUMA 560: AKB's 23.45 kg for links 2-6 plus kinsim's plausible 10 kg link 1.
    assert kinsim.load_robot("puma560").table.moving_mass == pytest.approx(33.45, abs=1e-12)


# ---------------------------------------------------------------------------------------
# Bad input


BASE = """name = "x"
convention = "{convention}"
angle_unit = "deg"
length_unit = "{unit}"

[[joints]]
type = "{type}"
alpha = 90
a = 0.3
d = 0
theta = 0
limits = [0, 1]
{extra}
"""


def _parse(extra: str, convention: str = "modified", unit: str = "m", jtype: str = "R") -> Any:
    text = BASE.format(extra=extra, convention=convention, unit=unit, type=jtype)
    return parse_model(tomllib.loads(text), "bad.toml")


LINK = 'source = "s"\ncom = [0, 0, 0]\ninertia = [1, 1, 1, 0, 0, 0]\n'


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            "[joints.link]\nmass = -1\n" + LINK,
            "bad.toml: joints[0].link.mass: expected a positive finite number of kg, at most "
            "10000, got -1",
        ),
        (
            "[joints.link]\nmass = 0\n" + LINK,
            "bad.toml: joints[0].link.mass: expected a positive finite number of kg, at most "
            "10000, got 0",
        ),
        (
            "[joints.link]\nmass = nan\n" + LINK,
            "bad.toml: joints[0].link.mass: expected a positive finite number of kg, at most "
            "10000, got nan",
        ),
        (
            '[joints.link]\nmass = 1\nsource = "s"\ncom = [0, 0, 0]\ninertia = [1, 1, -1, 0, 0, 0]',
            "bad.toml: joints[0].link.inertia: expected a positive definite inertia matrix, got "
            "one whose smallest principal moment is -1 kg m^2 (ixx, iyy, izz, ixy, ixz, iyz in "
            "kg m^2)",
        ),
        (
            '[joints.link]\nmass = 1\nsource = "s"\ncom = [0, 0, 0]\ninertia = [1, 1, 1]',
            "bad.toml: joints[0].link.inertia: expected an array of 6 numbers, got 3",
        ),
        (
            "[joints.link]\nmass = 1\ncom = [0, 0, 0]\ninertia = [1, 1, 1, 0, 0, 0]",
            "bad.toml: joints[0].link.source: missing; this key is required",
        ),
        (
            "[joints.link]\nmass = 1\ncolour = 1\n" + LINK,
            "bad.toml: joints[0].link.colour: unknown key; expected one of com, inertia, mass, "
            "source",
        ),
        ("torque = 0", "bad.toml: joints[0].torque: expected a number of N m in (0, 1e+06], got 0"),
        (
            "torque = -3",
            "bad.toml: joints[0].torque: expected a number of N m in (0, 1e+06], got -3",
        ),
        ("torque = inf", "bad.toml: joints[0].torque: expected a finite number, got inf"),
        (
            "damping = -1",
            "bad.toml: joints[0].damping: expected a number of N m s/rad in [0, 1e+06], got -1",
        ),
        ("armature = nan", "bad.toml: joints[0].armature: expected a finite number, got nan"),
    ],
)
def test_bad_dynamics_messages(extra: str, message: str) -> None:
    with pytest.raises(ModelFileError) as info:
        _parse(extra)
    assert str(info.value) == message


def test_prismatic_units_in_messages() -> None:
    with pytest.raises(ModelFileError) as info:
        _parse("torque = 0", jtype="P")
    assert (
        str(info.value) == "bad.toml: joints[0].torque: expected a number of N in (0, 1e+06], got 0"
    )


def test_standard_file_link_moves_to_modified_frame() -> None:
    extra = "[joints.link]\nmass = 2\ncom = [-0.1, 0.02, 0.03]\n"
    extra += 'inertia = [1, 2, 3, 0, 0, 0]\nsource = "s"'
    mod = _parse(extra, convention="standard").rows[0].link
    # com_mod = Dx(a) Rx(90 deg) com_std; I_mod = Rx I Rx^T swaps iyy and izz.
    np.testing.assert_allclose(mod.com, (0.3 - 0.1, -0.03, 0.02), atol=1e-15)
    assert mod.inertia == (1.0, 3.0, 2.0, 0.0, 0.0, 0.0)
    same = _parse(extra, convention="modified").rows[0].link
    assert same.com == (-0.1, 0.02, 0.03)


def test_com_in_the_files_length_unit_inertia_in_si() -> None:
    extra = '[joints.link]\nmass = 2\ncom = [100, 0, 0]\ninertia = [1, 2, 3, 0, 0, 0]\nsource = "s"'
    link = _parse(extra, unit="mm").rows[0].link
    assert link.com == (0.1, 0.0, 0.0)
    assert link.inertia == (1.0, 2.0, 3.0, 0.0, 0.0, 0.0)
