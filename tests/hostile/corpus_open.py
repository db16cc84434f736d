"""The hostile corpus of the open testbed: bad URDF and MJCF files for ``kinsim import``,
bad arguments of ``kinsim import``, ``export`` and ``grade``, bad user functions and
``[ik] solver`` fields. Same case format as :mod:`corpus`."""

from __future__ import annotations

from pathlib import Path

Case = tuple[str, str, tuple[str, ...], int, tuple[str, ...]]

INERTIAL = (
    '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" '
    'iyz="0"/></inertial>'
)


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    """A URDF joint 0.3 m along x from its parent, about z, and its child link."""
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind == "revolute" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>{limit}{extra}</joint>'
        f'<link name="{child}">{INERTIAL}</link>\n'
    )


def urdf(body: str) -> str:
    return f'<robot name="hostile">\n<link name="base"/>\n{body}</robot>\n'


def mjcf(joint_type: str) -> str:
    return (
        f'<mujoco><worldbody><body name="a"><joint name="j" type="{joint_type}"/>'
        '<geom size="0.1"/></body></worldbody></mujoco>\n'
    )


MANY = "".join(joint(f"j{k}", f"l{k - 1}" if k else "base", f"l{k}") for k in range(70))
SOLVER_SCENARIO = """robot = "{robot}"
angle_unit = "deg"
length_unit = "m"
[path]
kind = "line"
duration = 0.5
start = {{ xyz = [0.5, 0.15, 0.3], rpy = [180, 0, 0] }}
end = {{ xyz = [0.55, 0.1, 0.3] }}
[ik]
{ik}
"""
LISSA = """robot = "fivebar"
angle_unit = "deg"
length_unit = "m"
[path]
kind = "lissajous"
duration = 0.5
center = [0.161, 0.516]
amplitude = [0.06, 0.03]
frequency = [1, 2]
[ik]
solver = "o_user.py:ik"
"""

FILES: dict[str, str] = {
    "o_good.urdf": urdf(joint("j1", "base", "l1") + joint("j2", "l1", "l2")),
    "o_not_xml.urdf": "hello, I am not XML\n",
    "o_html.urdf": "<html><body>a web page</body></html>\n",
    "o_broken.urdf": '<robot name="x"><link name="a"/><joint name="j" type="revolute">\n',
    "o_branched.urdf": urdf(joint("a", "base", "l1") + joint("b", "base", "l2")),
    "o_mimic.urdf": urdf(
        joint("j0", "base", "l0") + joint("j1", "l0", "l1", extra='<mimic joint="j0"/>')
    ),
    "o_planar.urdf": urdf(joint("p", "base", "l1", "planar")),
    "o_floating.urdf": urdf(joint("f", "base", "l1", "floating")),
    "o_slide.urdf": urdf(joint("s", "base", "l1", "prismatic")),
    "o_fixed.urdf": urdf(joint("f", "base", "l1", "fixed")),
    "o_far.urdf": urdf(joint("j1", "base", "l1").replace('xyz="0.3 0 0"', 'xyz="1e4 0 0"')),
    "o_many.urdf": urdf(MANY),
    "o_ball.xml": mjcf("ball"),
    "o_free.xml": mjcf("free"),
    "o_user.py": (
        "def fk(robot, q):\n    return robot.fk(q)\n\n"
        "def ik(robot, target, q_ref):\n    return None\n"
    ),
    "o_broken_user.py": "raise ImportError('broken on purpose')\n",
    "o_s_branch.toml": SOLVER_SCENARIO.format(
        robot="puma560",
        ik='solver = "o_user.py:ik"\npolicy = "branch"\nbranch = "left/up/noflip"',
    ),
    "o_s_collision.toml": SOLVER_SCENARIO.format(
        robot="puma560", ik='solver = "o_user.py:ik"\npolicy = "collision_free"'
    ),
    "o_s_missing.toml": SOLVER_SCENARIO.format(robot="puma560", ik='solver = "nowhere.py:ik"'),
    "o_s_spec.toml": SOLVER_SCENARIO.format(robot="puma560", ik='solver = "just_a_name"'),
    "o_s_number.toml": SOLVER_SCENARIO.format(robot="puma560", ik="solver = 42"),
    "o_s_module.toml": SOLVER_SCENARIO.format(robot="puma560", ik='solver = "no-such:ik"'),
    "o_s_timeout.toml": SOLVER_SCENARIO.format(robot="puma560", ik="timeout = 1.0"),
    "o_s_timeout_big.toml": SOLVER_SCENARIO.format(
        robot="puma560", ik='solver = "o_user.py:ik"\ntimeout = 1e9'
    ),
    "o_s_timeout_nan.toml": SOLVER_SCENARIO.format(
        robot="puma560", ik='solver = "o_user.py:ik"\ntimeout = nan'
    ),
    "o_s_broken.toml": SOLVER_SCENARIO.format(robot="puma560", ik='solver = "o_broken_user.py:ik"'),
    "o_s_linkage.toml": LISSA,
}


def _imports() -> list[tuple[str, tuple[str, ...], tuple[str, ...]]]:
    good = "{d}/o_good.urdf"
    fivebar = "{repo}/models/fivebar/fivebar.xml"
    return [
        ("import-missing", ("import", "{d}/nothing.urdf"), ("nothing.urdf", "not found")),
        ("import-folder", ("import", "{d}/folder.toml"), ("folder.toml", "regular file")),
        ("import-fifo", ("import", "{d}/fifo.toml"), ("fifo.toml", "regular file")),
        ("import-dev-zero", ("import", "/dev/zero"), ("/dev/zero", "regular file")),
        ("import-not-xml", ("import", "{d}/o_not_xml.urdf"), ("o_not_xml.urdf", "expected a URDF")),
        ("import-html", ("import", "{d}/o_html.urdf"), ("o_html.urdf", "<html>")),
        ("import-broken", ("import", "{d}/o_broken.urdf"), ("o_broken.urdf", "MuJoCo cannot")),
        ("import-toml", ("import", "{d}/s_good.toml"), ("s_good.toml", "expected a URDF")),
        ("import-branched", ("import", "{d}/o_branched.urdf"), ("o_branched.urdf", "--tip")),
        (
            "import-unknown-tip",
            ("import", "{d}/o_branched.urdf", "--tip", "nowhere"),
            ("--tip", "no link"),
        ),
        (
            "import-unknown-base",
            ("import", good, "--base", "nowhere"),
            ("--base", "no link"),
        ),
        (
            "import-base-below-tip",
            ("import", good, "--base", "l2", "--tip", "l1"),
            ("--base", "not on the way"),
        ),
        ("import-mimic", ("import", "{d}/o_mimic.urdf"), ("joint 'j1'", "mimics")),
        ("import-planar", ("import", "{d}/o_planar.urdf"), ("planar",)),
        ("import-floating", ("import", "{d}/o_floating.urdf"), ("free",)),
        ("import-slide", ("import", "{d}/o_slide.urdf"), ("joint 's'", "without limits")),
        ("import-no-joints", ("import", "{d}/o_fixed.urdf"), ("no joints",)),
        ("import-far", ("import", "{d}/o_far.urdf"), ("o_far.urdf", "does not fit")),
        ("import-many", ("import", "{d}/o_many.urdf"), ("o_many.urdf", "at most 64")),
        ("import-ball", ("import", "{d}/o_ball.xml", "--tip", "a"), ("ball",)),
        ("import-free", ("import", "{d}/o_free.xml", "--tip", "a"), ("free",)),
        ("import-loop", ("import", fivebar), ("fivebar.xml", "branches")),
        ("import-name-slash", ("import", good, "--name", "../evil"), ("--name",)),
        ("import-name-space", ("import", good, "--name", "my arm"), ("--name",)),
        ("import-name-long", ("import", good, "--name", "n" * 80), ("--name",)),
        ("import-convention", ("import", good, "--convention", "craig"), ("--convention",)),
        ("import-samples-few", ("import", good, "--samples", "10"), ("--samples",)),
        ("import-samples-text", ("import", good, "--samples", "lots"), ("--samples",)),
        ("import-seed", ("import", good, "--seed", "-1"), ("--seed",)),
        (
            "import-over-builtin",
            ("import", good, "--name", "puma560", "--models", "{repo}/models"),
            ("--name", "already holds a model", "--force"),
        ),
        (
            "import-models-under-file",
            ("import", good, "--models", "{d}/o_good.urdf/sub"),
            ("--models", "cannot write"),
        ),
        ("import-models-proc", ("import", good, "--models", "/proc/kinsim"), ("--models",)),
        ("import-no-file", ("import",), ("kinsim import", "required")),
    ]


def _exports() -> list[tuple[str, tuple[str, ...], tuple[str, ...]]]:
    return [
        ("export-unknown", ("export", "no_such_robot", "--urdf"), ("no_such_robot",)),
        ("export-linkage", ("export", "fivebar", "--urdf"), ("fivebar", "kind")),
        ("export-no-format", ("export", "puma560"), ("--urdf",)),
        (
            "export-no-folder",
            ("export", "puma560", "--urdf", "-o", "{d}/nowhere/x.urdf"),
            ("--output", "not a folder"),
        ),
        ("export-proc", ("export", "puma560", "--urdf", "-o", "/proc/kinsim.urdf"), ("--output",)),
        (
            "export-fifo",
            ("export", "puma560", "--urdf", "-o", "{d}/fifo.toml"),
            ("--output", "not a regular file"),
        ),
        ("export-samples", ("export", "puma560", "--urdf", "--samples", "5"), ("--samples",)),
        ("export-bad-model", ("export", "{d}/m_a_huge.toml", "--urdf"), ("joints[0].a",)),
    ]


def _grades() -> list[tuple[str, tuple[str, ...], tuple[str, ...]]]:
    fk = "{d}/o_user.py:fk"
    r = ("--robot", "puma560")
    return [
        ("grade-missing-file", ("grade", "fk", "nowhere.py:fk", *r), ("no such Python file",)),
        ("grade-no-colon", ("grade", "fk", "fk", *r), ("expected module:function",)),
        ("grade-bad-module", ("grade", "fk", "a-b:fk", *r), ("not a module name",)),
        ("grade-no-module", ("grade", "fk", "no_such_mod_x:fk", *r), ("ModuleNotFoundError",)),
        (
            "grade-broken-import",
            ("grade", "fk", "{d}/o_broken_user.py:fk", *r),
            ("cannot load the function", "broken on purpose"),
        ),
        ("grade-no-attribute", ("grade", "fk", "{d}/o_user.py:nope", *r), ("has no 'nope'",)),
        ("grade-kind", ("grade", "fj", fk, *r), ("kinsim grade", "invalid choice")),
        ("grade-no-robot", ("grade", "fk", fk), ("kinsim grade", "--robot")),
        ("grade-linkage", ("grade", "fk", fk, "--robot", "fivebar"), ("fivebar", "kind")),
        ("grade-unknown-robot", ("grade", "fk", fk, "--robot", "nobot"), ("nobot",)),
        ("grade-samples-zero", ("grade", "fk", fk, *r, "--samples", "0"), ("--samples",)),
        ("grade-samples-huge", ("grade", "fk", fk, *r, "--samples", "10000000"), ("--samples",)),
        ("grade-tol-nan", ("grade", "fk", fk, *r, "--tol", "nan"), ("--tol",)),
        ("grade-tol-zero", ("grade", "fk", fk, *r, "--tol", "0"), ("--tol",)),
        ("grade-tol-big", ("grade", "fk", fk, *r, "--tol", "5"), ("--tol",)),
        ("grade-min-solved", ("grade", "ik", fk, *r, "--min-solved", "2"), ("--min-solved",)),
        ("grade-min-solved-fk", ("grade", "fk", fk, *r, "--min-solved", "0.5"), ("only for",)),
        ("grade-timeout-zero", ("grade", "fk", fk, *r, "--timeout", "0"), ("--timeout",)),
        ("grade-timeout-inf", ("grade", "fk", fk, *r, "--timeout", "inf"), ("--timeout",)),
        ("grade-fifo", ("grade", "fk", "{d}/fifo.toml:fk", *r), ("no such Python file",)),
    ]


SCENARIO_FIELDS = {
    "o_s_branch.toml": ("ik.solver", "policy = 'continuous'"),
    "o_s_collision.toml": ("ik.solver", "policy = 'continuous'"),
    "o_s_missing.toml": ("ik.solver", "no such Python file"),
    "o_s_spec.toml": ("ik.solver", "expected module:function"),
    "o_s_number.toml": ("ik.solver", "expected a string"),
    "o_s_module.toml": ("ik.solver", "not a module name"),
    "o_s_timeout.toml": ("ik.timeout", "only allowed with ik.solver"),
    "o_s_timeout_big.toml": ("ik.timeout", "expected a number in"),
    "o_s_timeout_nan.toml": ("ik.timeout", "finite"),
    "o_s_broken.toml": ("ik.solver", "broken on purpose"),
    "o_s_linkage.toml": ("ik.solver", "needs a serial robot"),
}


def cases() -> list[Case]:
    """Every case of the open testbed's commands and files."""
    out: list[Case] = []
    for tag, argv, frags in _imports():
        out.append(("import", tag, argv, 2, frags))
    for tag, argv, frags in _exports():
        out.append(("export", tag, argv, 2, frags))
    for tag, argv, frags in _grades():
        out.append(("grade", tag, argv, 2, frags))
    for name, (field, words) in SCENARIO_FIELDS.items():
        argv = ("run", "{d}/" + name, "--logs", "{logs}")
        out.append(("scenario file", f"run-{name}", argv, 2, (name, field, words)))
    runs = [
        ("run-ik-missing", ("--ik", "nowhere.py:ik"), ("--ik", "no such Python file")),
        ("run-ik-spec", ("--ik", "ik"), ("--ik", "expected module:function")),
        ("run-ik-broken", ("--ik", "{d}/o_broken_user.py:ik"), ("--ik", "broken on purpose")),
        ("run-ik-empty", ("--ik", ""), ("--ik",)),
    ]
    for tag, extra, frags in runs:
        out.append(
            ("run --ik", tag, ("run", "{d}/s_good.toml", "--logs", "{logs}", *extra), 2, frags)
        )
    return out


def write_files(folder: Path) -> None:
    """Write the files the cases name into ``folder``."""
    for name, text in FILES.items():
        (folder / name).write_text(text, encoding="utf-8")
