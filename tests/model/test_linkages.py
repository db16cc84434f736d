"""Five-bar and planar quadruped: loop closure of every mode, forward problem, files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinsim.errors import ModelFileError
from kinsim.model.catalog import builtin_linkage_names, load_linkage
from kinsim.model.fivebar import FiveBar, fivebar_forward, fivebar_ik, fivebar_joint_angles
from kinsim.model.modelfile import parse_linkage
from kinsim.model.quadruped import Quadruped, quadruped_ik

TOL = 1e-12


def _fivebar() -> FiveBar:
    fb = load_linkage("fivebar")
    assert isinstance(fb, FiveBar)
    return fb


def _lecture_residuals(fb: FiveBar, t: np.ndarray) -> np.ndarray:
    """The lecture's loop equations, written out here: x_A and y_A from both sides."""
    t1, t2, t3, t4 = t[..., 0], t[..., 1], t[..., 2], t[..., 3]
    rx = fb.l1 * np.cos(t1) + fb.l5 * np.cos(t2) - (fb.d + fb.l3 * np.cos(t3) + fb.l4 * np.cos(t4))
    ry = fb.l1 * np.sin(t1) + fb.l5 * np.sin(t2) - (fb.l3 * np.sin(t3) + fb.l4 * np.sin(t4))
    return np.hypot(rx, ry)


def test_builtin_linkages_load() -> None:
    assert {"fivebar", "doggy"} <= set(builtin_linkage_names())
    assert isinstance(load_linkage("doggy"), Quadruped)
    fb = _fivebar()
    home = fb.home_angles()
    assert _lecture_residuals(fb, home) <= TOL
    np.testing.assert_allclose(home[[0, 2]], fb.home, atol=0)


def test_fivebar_ik_every_mode_closes_the_loop() -> None:
    fb = _fivebar()
    rng = np.random.default_rng(21)
    t1 = rng.uniform(0.3, 2.8, 2000)
    t3 = rng.uniform(0.3, 2.8, 2000)
    fwd = fivebar_forward(fb, t1, t3)
    ok = fwd.valid[:, 0]
    assert ok.mean() > 0.5
    ends = fwd.end[ok, 0]
    sol = fivebar_ik(fb, ends[:, 0], ends[:, 1])
    assert sol.reachable.all()
    assert len(sol.modes) == 4
    t = sol.angles[sol.valid]
    assert _lecture_residuals(fb, t).max() <= TOL
    # The end point: x_e = l1 c1 + l2 c2, y_e = l1 s1 + l2 s2, written out.
    xe = fb.l1 * np.cos(t[:, 0]) + fb.l2 * np.cos(t[:, 1])
    ye = fb.l1 * np.sin(t[:, 0]) + fb.l2 * np.sin(t[:, 1])
    target = np.repeat(ends[:, None], 4, axis=1)[sol.valid]
    assert np.hypot(xe - target[:, 0], ye - target[:, 1]).max() <= TOL
    # Every link length respected: |C - D| = l3 and |A - C| = l4 from points built here.
    c = np.stack([fb.d + fb.l3 * np.cos(t[:, 2]), fb.l3 * np.sin(t[:, 2])], -1)
    a = np.stack(
        [
            fb.l1 * np.cos(t[:, 0]) + fb.l5 * np.cos(t[:, 1]),
            fb.l1 * np.sin(t[:, 0]) + fb.l5 * np.sin(t[:, 1]),
        ],
        -1,
    )
    assert np.abs(np.linalg.norm(a - c, axis=1) - fb.l4).max() <= TOL
    assert np.abs(np.linalg.norm(c - [fb.d, 0.0], axis=1) - fb.l3).max() <= TOL
    # The actuated angles that made the end point are among the modes.
    d = np.abs(
        np.angle(np.exp(1j * (sol.angles[..., [0, 2]] - np.stack([t1[ok], t3[ok]], -1)[:, None])))
    )
    assert ((d.max(axis=-1) < 1e-9) & sol.valid).any(axis=1).all()


def test_fivebar_forward_both_assembly_modes_close() -> None:
    fb = _fivebar()
    rng = np.random.default_rng(3)
    t1, t3 = rng.uniform(-np.pi, np.pi, 500), rng.uniform(-np.pi, np.pi, 500)
    fwd = fivebar_forward(fb, t1, t3)
    assert fwd.modes == ("+", "-")
    assert _lecture_residuals(fb, fwd.angles[fwd.valid]).max() <= TOL
    assert (~fwd.valid).any()
    assert (fwd.angles[~fwd.valid] == 0.0).all()
    rel = fivebar_joint_angles(fwd.angles)
    np.testing.assert_allclose(rel[..., 1], fwd.angles[..., 1] - fwd.angles[..., 0])


def test_fivebar_unreachable_is_a_result() -> None:
    fb = _fivebar()
    sol = fivebar_ik(fb, [5.0, 0.0], [0.0, 0.0])
    assert sol.reachable.tolist() == [False, False]
    assert np.isfinite(sol.angles).all()
    assert (sol.angles == 0.0).all()


def test_doggy_legs_reach_their_feet_in_every_branch() -> None:
    qd = load_linkage("doggy")
    assert isinstance(qd, Quadruped)
    rng = np.random.default_rng(9)
    body = np.array(qd.home) + rng.uniform(-1, 1, (1000, 3)) * [0.04, 0.04, 0.15]
    sol = quadruped_ik(qd, body)
    assert sol.reachable.all()
    assert sol.valid.all()
    assert sol.branches == ("+/+", "+/-", "-/+", "-/-")
    for leg_i, leg, cols in ((0, qd.rear, (0, 1)), (1, qd.front, (2, 3))):
        phi = body[:, 2][:, None]
        # Hip from the body pose, knee and foot from relative angles: built here by hand.
        hx = body[:, 0] + np.cos(body[:, 2]) * leg.hip[0] - np.sin(body[:, 2]) * leg.hip[1]
        hy = body[:, 1] + np.sin(body[:, 2]) * leg.hip[0] + np.cos(body[:, 2]) * leg.hip[1]
        th = phi + sol.angles[..., cols[0]]
        sh = th + sol.angles[..., cols[1]]
        kx, ky = hx[:, None] + leg.thigh * np.cos(th), hy[:, None] + leg.thigh * np.sin(th)
        fx, fy = kx + leg.shank * np.cos(sh), ky + leg.shank * np.sin(sh)
        assert np.hypot(fx - leg.foot[0], fy - leg.foot[1]).max() <= TOL
        np.testing.assert_allclose(sol.hips[:, leg_i], np.stack([hx, hy], -1), atol=TOL)
        np.testing.assert_allclose(sol.knees[:, :, leg_i, 0], kx, atol=TOL)
    # The two knee branches of a leg differ in the knee's sign.
    assert (sol.angles[:, 0, 1] > 0).all()
    assert (sol.angles[:, 2, 1] < 0).all()


def test_doggy_unreachable_body_pose() -> None:
    qd = load_linkage("doggy")
    assert isinstance(qd, Quadruped)
    sol = quadruped_ik(qd, [[0.0, 1.0, 0.0], list(qd.home)])
    assert sol.reachable.tolist() == [False, True]
    assert (sol.angles[0] == 0.0).all()


GOOD = """kind = "fivebar"
name = "fb"
angle_unit = "deg"
length_unit = "mm"
[links]
l1 = 200
l2 = 400
l3 = 200
l4 = 250
l5 = 250
d = 150
[home]
t1 = 110
t3 = 70
"""


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (GOOD.replace('kind = "fivebar"', 'kind = "sixbar"'), "kind"),
        (GOOD.replace("l4 = 250\n", ""), "links.l4"),
        (GOOD.replace("l1 = 200", "l1 = -200"), "links.l1"),
        (GOOD.replace("t1 = 110", "t1 = 110\nt2 = 3"), "home.t2"),
        (GOOD.replace("d = 150", "d = 1500"), "home"),
        (GOOD.replace('angle_unit = "deg"', 'angle_unit = "grad"'), "angle_unit"),
    ],
)
def test_bad_linkage_files_name_the_field(tmp_path: Path, text: str, field: str) -> None:
    path = tmp_path / "linkage.toml"
    path.write_text(text)
    with pytest.raises(ModelFileError) as info:
        load_linkage(path)
    assert info.value.field == field
    assert str(path) in str(info.value)


def test_good_file_in_millimetres(tmp_path: Path) -> None:
    path = tmp_path / f"{tmp_path.name}.toml"
    path.write_text(GOOD)
    fb = load_linkage(path)
    assert isinstance(fb, FiveBar)
    assert fb.l2 == pytest.approx(0.4)
    assert load_linkage(tmp_path) == fb
    with pytest.raises(ModelFileError, match="no such linkage"):
        load_linkage("no_such_linkage")


_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-1000, 1000),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(-1.0, 1.0), max_size=4),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


@settings(max_examples=150, deadline=None)
@given(
    kind=st.sampled_from(["fivebar", "quadruped"]),
    key=st.sampled_from(
        ["name", "angle_unit", "length_unit", "links", "home", "rear", "front", "l1", "hip"]
    ),
    value=_VALUES,
)
def test_fuzzed_linkage_fields_raise_model_file_errors_only(
    kind: str, key: str, value: object
) -> None:
    import tomllib

    data = tomllib.loads(GOOD)
    if kind == "quadruped":
        data = tomllib.loads((Path(__file__).parents[2] / "models/doggy/doggy.toml").read_text())
    if key in ("l1",):
        data.setdefault("links", {})[key] = value
    elif key == "hip":
        data.setdefault("rear", {})[key] = value
    else:
        data[key] = value
    message = ""
    try:
        parse_linkage(data, "fuzz.toml")
    except ModelFileError as exc:
        message = str(exc)
    assert message == "" or message.startswith("fuzz.toml: ")
