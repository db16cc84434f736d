"""The hostile corpus: inputs a careless or malicious user might give kinsim.

Each case is ``(class, id, argv, exit code, fragments)``: the argv (``{d}`` is the folder
of the generated files, ``{logs}`` the log folder of the test, ``{repo}`` the source
tree), the exit status kinsim must return, and the words its one stderr line must hold
(the file and the field). :func:`write_files` writes the files the cases name.
"""

from __future__ import annotations

import os
from pathlib import Path

import corpus_open

MODEL = """name = "{name}"
convention = "modified"
angle_unit = "deg"
length_unit = "m"
{top}
[[joints]]
type = "{type}"
alpha = {alpha}
a = {a}
d = {d}
theta = {theta}
limits = {limits}
{extra}
[[joints]]
type = "R"
alpha = 0
a = 0.3
d = 0
theta = 0
limits = [-170, 170]
"""

GOOD_MODEL = {
    "name": "two_link",
    "top": "",
    "type": "R",
    "alpha": "0",
    "a": "0.4",
    "d": "0",
    "theta": "0",
    "limits": "[-170, 170]",
    "extra": "",
}


def model(**changes: str) -> str:
    """The text of a two-joint model file with some fields replaced."""
    return MODEL.format(**{**GOOD_MODEL, **changes})


def link(mass: str, inertia: str = "[1, 1, 1, 0, 0, 0]") -> str:
    """A ``[joints.link]`` sub-table for the first joint of :func:`model`."""
    return f'[joints.link]\nmass = {mass}\ncom = [0, 0, 0]\ninertia = {inertia}\nsource = "s"'


SCENARIO = """robot = "{robot}"
angle_unit = "deg"
length_unit = "m"
{top}
[path]
kind = "{kind}"
duration = {duration}
{path}
{rest}
"""

GOOD_SCENARIO = {
    "robot": "puma560",
    "top": "",
    "kind": "joint",
    "duration": "0.5",
    "path": "waypoints = [[0, 0, 0, 0, 0, 0], [10, 10, 10, 10, 10, 10]]",
    "rest": "",
}


def scenario(**changes: str) -> str:
    """The text of a short PUMA 560 joint-path scenario with some parts replaced."""
    return SCENARIO.format(**{**GOOD_SCENARIO, **changes})


LINE = "start = { xyz = [0.5, 0.15, 0.3], rpy = [180, 0, 0] }\nend = { xyz = [0.55, 0.1, 0.3] }"
TOUR = "pose = { xyz = [0.5, 0.15, 0.3], rpy = [180, 0, 0] }"
CIRCLE = "center = [0.5, 0.1, 0.3]\nradius = {r}\nrpy = [180, 0, 0]\nturns = {turns}"
PANDA_JOINT = "waypoints = [[0, 0, 0, -90, 0, 90, 0], [10, 0, 0, -90, 0, 90, 0]]"
PANDA_POSE = "pose = { xyz = [0.45, 0.0, 0.566], rpy = [180, 0, -45] }"
LISSA = "center = [0.161, 0.516]\namplitude = {amp}\nfrequency = {freq}"

FILES: dict[str, str] = {
    # model files ------------------------------------------------------------------------
    "m_a_huge.toml": model(a="1e308"),
    "m_d_inf.toml": model(d="inf"),
    "m_theta_nan.toml": model(theta="nan"),
    "m_alpha_huge.toml": model(alpha="1e300"),
    "m_limits_huge.toml": model(limits="[-1e308, 1e308]"),
    "m_stroke_huge.toml": model(type="P", limits="[0, 1e9]"),
    "m_name_slash.toml": model(name="arm/../../evil"),
    "m_name_dotdot.toml": model(name="../evil"),
    "m_name_nul.toml": model(name="arm\\u0000x"),
    "m_name_long.toml": model(name="a" * 300),
    "m_name_space.toml": model(name="my arm"),
    "m_name_dot.toml": model(name=".hidden"),
    "m_joint_name_slash.toml": model(extra='name = "j/1"'),
    "m_desc_control.toml": model(top='description = "\\u001b[2J wiped"'),
    "m_tool_huge.toml": model(top="[tool]\nxyz = [1e200, 0, 0]\n"),
    "m_base_rpy_huge.toml": model(top="[base]\nrpy = [1e10, 0, 0]\n"),
    "m_kind_bad.toml": model(top='kind = "sixbar"'),
    "m_kind_number.toml": model(top="kind = 5"),
    "m_type_bad.toml": model(type="S"),
    "m_limits_nested.toml": model(limits="[[0, 1], [2, 3]]"),
    "m_limits_strings.toml": model(limits='["a", "b"]'),
    "m_many_joints.toml": (
        'name = "long_arm"\nconvention = "modified"\nangle_unit = "deg"\nlength_unit = "m"\n'
        + '[[joints]]\ntype = "R"\nalpha = 0\na = 0.01\nd = 0\ntheta = 0\n' * 500
    ),
    "m_too_big.toml": model() + "# " + "x" * (1 << 20) + "\n",
    "m_binary.toml": "\x00\x01\x02garbage\xff",
    "m_empty.toml": "",
    "m_only_comment.toml": "# nothing\n",
    "m_velocity_negative.toml": model(extra="velocity = -10"),
    "m_velocity_zero.toml": model(extra="velocity = 0"),
    "m_velocity_nan.toml": model(extra="velocity = nan"),
    "m_acceleration_huge.toml": model(extra="acceleration = 1e300"),
    "m_jerk_string.toml": model(extra='jerk = "fast"'),
    "m_jerk_inf.toml": model(extra="jerk = inf"),
    "m_mass_negative.toml": model(extra=link("-1")),
    "m_mass_zero.toml": model(extra=link("0")),
    "m_mass_nan.toml": model(extra=link("nan")),
    "m_mass_inf.toml": model(extra=link("inf")),
    "m_inertia_not_pd.toml": model(extra=link("1", "[1, 1, -1, 0, 0, 0]")),
    "m_inertia_singular.toml": model(extra=link("1", "[1, 1, 1, 1, 0, 0]")),
    "m_torque_zero.toml": model(extra="torque = 0"),
    "m_torque_negative.toml": model(extra="torque = -10"),
    "m_link_unknown_key.toml": model(extra=link("1") + "\ncolour = 1"),
    # scenario files ---------------------------------------------------------------------
    "s_waypoint_huge.toml": scenario(path="waypoints = [[0,0,0,0,0,0],[1e300,10,10,10,10,10]]"),
    "s_waypoint_outside.toml": scenario(path="waypoints = [[0,0,0,0,0,0],[175,0,0,0,0,0]]"),
    "s_waypoint_nan.toml": scenario(path="waypoints = [[0,0,0,0,0,0],[nan,0,0,0,0,0]]"),
    "s_too_many_waypoints.toml": scenario(
        path="waypoints = [" + ",".join(["[0,0,0,0,0,0]"] * 10_001) + "]"
    ),
    "s_duration_tiny.toml": scenario(duration="0.0001"),
    "s_duration_under_settle.toml": scenario(duration="0.15"),
    "s_settle_leaves_little.toml": scenario(duration="0.205"),
    "s_settle_nan.toml": scenario(rest="[tolerances]\nsettle = nan"),
    "s_settle_given_long.toml": scenario(rest="[tolerances]\nsettle = 0.6"),
    "s_duration_huge.toml": scenario(duration="1e12"),
    "s_duration_samples.toml": scenario(duration="30000"),
    "s_memory.toml": scenario(duration="20000.5", rest="[sim]\ntimestep = 0.001"),
    "s_record_rate_zero.toml": scenario(rest="[record]\nrate = 0"),
    "s_record_rate_huge.toml": scenario(rest="[record]\nrate = 1e9"),
    "s_record_rate_nan.toml": scenario(rest="[record]\nrate = nan"),
    "s_record_rate_text.toml": scenario(rest='[record]\nrate = "fast"'),
    "s_record_errors_bad.toml": scenario(rest='[record]\nerrors = "sometimes"'),
    "s_record_unknown.toml": scenario(rest="[record]\ntransforms = 10"),
    "s_record_not_table.toml": scenario(top="record = 5"),
    "s_bandwidth_unstable.toml": scenario(rest="[sim]\nbandwidth = 5000"),
    "s_bandwidth_huge.toml": scenario(rest="[sim]\nbandwidth = 1e6"),
    "s_euler_unstable.toml": scenario(rest='[sim]\nintegrator = "Euler"\nbandwidth = 800.0'),
    "s_timestep_huge.toml": scenario(rest="[sim]\ntimestep = 1.0"),
    "s_timestep_tiny.toml": scenario(rest="[sim]\ntimestep = 1e-9"),
    "s_dampratio_huge.toml": scenario(rest="[sim]\ndampratio = 1000"),
    "s_gravity_number.toml": scenario(rest="[sim]\ngravity = 1"),
    "s_tracking_huge.toml": scenario(rest="[tolerances]\ntracking = 1e308"),
    "s_tracking_rot_huge.toml": scenario(rest="[tolerances]\ntracking_rot = 1e300"),
    "s_consistency_inf.toml": scenario(rest="[tolerances]\nconsistency = inf"),
    "s_obstacle_dup.toml": scenario(
        kind="line",
        path=LINE,
        rest=(
            '[ik]\npolicy = "collision_free"\n'
            '[[obstacles]]\nkind = "box"\nname = "crate"\npos = [0.2, 0.2, 0.45]\n'
            "size = [0.06, 0.06, 0.06]\n"
            '[[obstacles]]\nkind = "sphere"\nname = "crate"\npos = [0, 0.3, 0.1]\nsize = [0.05]'
        ),
    ),
    "s_obstacle_huge.toml": scenario(
        rest='[[obstacles]]\nkind = "box"\npos = [0, 0, 0]\nsize = [1e308, 1, 1]'
    ),
    "s_obstacle_far.toml": scenario(
        rest='[[obstacles]]\nkind = "sphere"\npos = [1e6, 0, 0]\nsize = [0.1]'
    ),
    "s_obstacle_name_slash.toml": scenario(
        rest='[[obstacles]]\nkind = "sphere"\nname = "a/b"\npos = [1, 0, 0]\nsize = [0.1]'
    ),
    "s_many_obstacles.toml": scenario(
        rest='[[obstacles]]\nkind = "sphere"\npos = [2, 0, 0]\nsize = [0.1]\n' * 300
    ),
    "s_name_slash.toml": scenario(top='name = "../../etc/x"'),
    "s_name_nul.toml": scenario(top='name = "a\\u0000b"'),
    "s_name_long.toml": scenario(top='name = "' + "n" * 300 + '"'),
    "s_name_newline.toml": scenario(top='name = "a\\nb"'),
    "s_desc_control.toml": scenario(top='description = "\\u0007 bell"'),
    "s_robot_nul.toml": scenario(robot="puma\\u0000560"),
    "s_robot_dev_zero.toml": scenario(robot="/dev/zero"),
    "s_robot_dir.toml": scenario(robot="/tmp"),
    "s_robot_missing_file.toml": scenario(robot="no_such_model.toml"),
    "s_robot_bad_model.toml": scenario(robot="m_a_huge.toml"),
    "s_radius_huge.toml": scenario(kind="circle", path=CIRCLE.format(r="1e308", turns=1)),
    "s_turns_huge.toml": scenario(kind="circle", path=CIRCLE.format(r="0.1", turns="1e9")),
    "s_radius_zero.toml": scenario(kind="circle", path=CIRCLE.format(r="0", turns=1)),
    "s_line_far.toml": scenario(
        kind="line", path=LINE.replace("[0.55, 0.1, 0.3]", "[1e300, 0.1, 0.3]")
    ),
    "s_rpy_huge.toml": scenario(kind="line", path=LINE.replace("[180, 0, 0]", "[1e300, 0, 0]")),
    "s_q_start_huge.toml": scenario(
        kind="line", path=LINE, rest="[ik]\nq_start = [1e300, 0, 0, 0, 0, 0]"
    ),
    "s_q_start_outside.toml": scenario(
        kind="line", path=LINE, rest="[ik]\nq_start = [0, 100, 0, 0, 0, 0]"
    ),
    "s_q_start_empty.toml": scenario(kind="line", path=LINE, rest="[ik]\nq_start = []"),
    "s_tour_short.toml": scenario(kind="branch_tour", duration="0.5", path=TOUR),
    "s_lissajous_freq.toml": scenario(
        robot="fivebar", kind="lissajous", path=LISSA.format(amp="[0.06, 0.03]", freq="[1e6, 2]")
    ),
    "s_lissajous_amp.toml": scenario(
        robot="fivebar",
        kind="lissajous",
        path=LISSA.format(amp="[1e308, 0.03]", freq="[1, 2]"),
    ),
    "s_lissajous_good.toml": scenario(
        robot="fivebar", kind="lissajous", path=LISSA.format(amp="[0.02, 0.01]", freq="[1, 2]")
    ),
    "s_lissajous_three.toml": scenario(
        robot="fivebar",
        kind="lissajous",
        path="center = [0, 0.2, 0]\namplitude = [0.01, 0.01, 0]\nfrequency = [1, 1, 1]",
    ),
    "s_linkage_obstacle.toml": scenario(
        robot="fivebar",
        kind="lissajous",
        path=LISSA.format(amp="[0.06, 0.03]", freq="[1, 2]"),
        rest='[[obstacles]]\nkind = "sphere"\npos = [1, 0, 0]\nsize = [0.1]',
    ),
    "s_key_newline.toml": scenario(rest='[ik]\n"a\\nb" = 1'),
    "s_key_long.toml": scenario(rest="[ik]\n" + "k" * 5000 + " = 1"),
    "s_too_big.toml": scenario() + "# " + "y" * (1 << 20) + "\n",
    "s_binary.toml": "\xff\xfe\x00\x00",
    "s_limits_model_none.toml": scenario(rest='[limits]\nvelocity = "model"'),
    "s_limits_negative.toml": scenario(rest="[limits]\nvelocity = -5"),
    "s_limits_nan.toml": scenario(rest="[limits]\nacceleration = nan"),
    "s_limits_huge.toml": scenario(rest="[limits]\njerk = 1e300"),
    "s_limits_word.toml": scenario(rest='[limits]\nvelocity = "fast"'),
    "s_limits_short.toml": scenario(rest="[limits]\nvelocity = [10, 10]"),
    "s_limits_key.toml": scenario(rest="[limits]\nspeed = 10"),
    "s_limits_linkage.toml": scenario(
        robot="fivebar",
        kind="lissajous",
        path=LISSA.format(amp="[0.01, 0.01]", freq="[0.5, 1.0]"),
        rest="[limits]\nvelocity = 10",
    ),
    "s_redundancy_puma.toml": scenario(rest="[ik]\nredundancy = 9"),
    "s_redundancy_one.toml": scenario(robot="panda", path=PANDA_JOINT, rest="[ik]\nredundancy = 1"),
    "s_redundancy_huge.toml": scenario(
        robot="panda", path=PANDA_JOINT, rest="[ik]\nredundancy = 1000"
    ),
    "s_redundancy_word.toml": scenario(
        robot="panda", path=PANDA_JOINT, rest='[ik]\nredundancy = "many"'
    ),
    "s_redundancy_fraction.toml": scenario(
        robot="panda", path=PANDA_JOINT, rest="[ik]\nredundancy = 2.5"
    ),
    "s_self_motion_puma.toml": scenario(kind="self_motion", path=PANDA_POSE + "\nrange = [0, 10]"),
    "s_self_motion_outside.toml": scenario(
        robot="panda", kind="self_motion", path=PANDA_POSE + "\nrange = [0, 200]"
    ),
    "s_self_motion_no_range.toml": scenario(robot="panda", kind="self_motion", path=PANDA_POSE),
    "s_self_motion_range_short.toml": scenario(
        robot="panda", kind="self_motion", path=PANDA_POSE + "\nrange = [0]"
    ),
    "s_self_motion_range_nan.toml": scenario(
        robot="panda", kind="self_motion", path=PANDA_POSE + "\nrange = [0, nan]"
    ),
    "s_dup_name_a.toml": scenario(top='name = "twin"'),
    "s_dup_name_b.toml": scenario(top='name = "twin"'),
    "s_good.toml": scenario(),
}

PUMA_Q = "0,0,0,0,0,0"
FK = ("fk", "{path}", "--q", "0,0")
CHECK = ("check", "{path}", "--samples", "20")

MODEL_FIELDS = {
    "m_a_huge.toml": "joints[0].a",
    "m_d_inf.toml": "joints[0].d",
    "m_theta_nan.toml": "joints[0].theta",
    "m_alpha_huge.toml": "joints[0].alpha",
    "m_limits_huge.toml": "joints[0].limits[0]",
    "m_stroke_huge.toml": "joints[0].limits[1]",
    "m_name_slash.toml": "name",
    "m_name_dotdot.toml": "name",
    "m_name_nul.toml": "name",
    "m_name_long.toml": "name",
    "m_name_space.toml": "name",
    "m_name_dot.toml": "name",
    "m_joint_name_slash.toml": "joints[0].name",
    "m_desc_control.toml": "description",
    "m_tool_huge.toml": "tool.xyz[0]",
    "m_base_rpy_huge.toml": "base.rpy[0]",
    "m_kind_bad.toml": "kind",
    "m_kind_number.toml": "kind",
    "m_type_bad.toml": "joints[0].type",
    "m_limits_nested.toml": "joints[0].limits",
    "m_limits_strings.toml": "joints[0].limits[0]",
    "m_many_joints.toml": "joints",
    "m_too_big.toml": "bytes",
    "m_binary.toml": "",
    "m_empty.toml": "name",
    "m_only_comment.toml": "name",
    "m_velocity_negative.toml": "joints[0].velocity",
    "m_velocity_zero.toml": "joints[0].velocity",
    "m_velocity_nan.toml": "joints[0].velocity",
    "m_acceleration_huge.toml": "joints[0].acceleration",
    "m_jerk_string.toml": "joints[0].jerk",
    "m_jerk_inf.toml": "joints[0].jerk",
    "m_mass_negative.toml": "joints[0].link.mass",
    "m_mass_zero.toml": "joints[0].link.mass",
    "m_mass_nan.toml": "joints[0].link.mass",
    "m_mass_inf.toml": "joints[0].link.mass",
    "m_inertia_not_pd.toml": "joints[0].link.inertia",
    "m_inertia_singular.toml": "joints[0].link.inertia",
    "m_torque_zero.toml": "joints[0].torque",
    "m_torque_negative.toml": "joints[0].torque",
    "m_link_unknown_key.toml": "joints[0].link.colour",
}

SCENARIO_FIELDS = {
    "s_redundancy_puma.toml": "ik.redundancy",
    "s_redundancy_one.toml": "ik.redundancy",
    "s_redundancy_huge.toml": "ik.redundancy",
    "s_redundancy_word.toml": "ik.redundancy",
    "s_redundancy_fraction.toml": "ik.redundancy",
    "s_self_motion_puma.toml": "path.kind",
    "s_self_motion_outside.toml": "path.range[1]",
    "s_self_motion_no_range.toml": "path.range",
    "s_self_motion_range_short.toml": "path.range",
    "s_self_motion_range_nan.toml": "path.range[1]",
    "s_waypoint_huge.toml": "path.waypoints[1][0]",
    "s_waypoint_outside.toml": "path.waypoints[1][0]",
    "s_waypoint_nan.toml": "path.waypoints[1][0]",
    "s_too_many_waypoints.toml": "path.waypoints",
    "s_duration_tiny.toml": "path.duration",
    "s_duration_under_settle.toml": "tolerances.settle",
    "s_settle_leaves_little.toml": "tolerances.settle",
    "s_settle_nan.toml": "tolerances.settle",
    "s_settle_given_long.toml": "tolerances.settle",
    "s_duration_huge.toml": "path.duration",
    "s_duration_samples.toml": "path.duration",
    "s_memory.toml": "path.duration",
    "s_record_rate_zero.toml": "record.rate",
    "s_record_rate_huge.toml": "record.rate",
    "s_record_rate_nan.toml": "record.rate",
    "s_record_rate_text.toml": "record.rate",
    "s_record_errors_bad.toml": "record.errors",
    "s_record_unknown.toml": "record.transforms",
    "s_record_not_table.toml": "record",
    "s_bandwidth_unstable.toml": "sim.bandwidth",
    "s_bandwidth_huge.toml": "sim.bandwidth",
    "s_euler_unstable.toml": "sim.bandwidth",
    "s_timestep_huge.toml": "sim.timestep",
    "s_timestep_tiny.toml": "sim.timestep",
    "s_dampratio_huge.toml": "sim.dampratio",
    "s_gravity_number.toml": "sim.gravity",
    "s_tracking_huge.toml": "tolerances.tracking",
    "s_tracking_rot_huge.toml": "tolerances.tracking_rot",
    "s_consistency_inf.toml": "tolerances.consistency",
    "s_obstacle_dup.toml": "obstacles[1].name",
    "s_obstacle_huge.toml": "obstacles[0].size[0]",
    "s_obstacle_far.toml": "obstacles[0].pos[0]",
    "s_obstacle_name_slash.toml": "obstacles[0].name",
    "s_many_obstacles.toml": "obstacles",
    "s_name_slash.toml": "name",
    "s_name_nul.toml": "name",
    "s_name_long.toml": "name",
    "s_name_newline.toml": "name",
    "s_desc_control.toml": "description",
    "s_robot_nul.toml": "robot",
    "s_robot_dev_zero.toml": "robot",
    "s_robot_dir.toml": "robot",
    "s_robot_missing_file.toml": "robot",
    "s_robot_bad_model.toml": "robot",
    "s_radius_huge.toml": "path.radius",
    "s_turns_huge.toml": "path.turns",
    "s_radius_zero.toml": "path.radius",
    "s_line_far.toml": "path.end.xyz[0]",
    "s_rpy_huge.toml": "path.start.rpy[0]",
    "s_q_start_huge.toml": "ik.q_start[0]",
    "s_q_start_outside.toml": "ik.q_start[1]",
    "s_q_start_empty.toml": "ik.q_start",
    "s_tour_short.toml": "path.duration",
    "s_lissajous_freq.toml": "path.frequency[0]",
    "s_lissajous_amp.toml": "path.amplitude[0]",
    "s_lissajous_three.toml": "path.center",
    "s_linkage_obstacle.toml": "obstacles",
    "s_key_newline.toml": "ik.",
    "s_key_long.toml": "ik.",
    "s_too_big.toml": "bytes",
    "s_binary.toml": "",
    "s_limits_model_none.toml": "limits.velocity",
    "s_limits_negative.toml": "limits.velocity",
    "s_limits_nan.toml": "limits.acceleration",
    "s_limits_huge.toml": "limits.jerk",
    "s_limits_word.toml": "limits.velocity",
    "s_limits_short.toml": "limits.velocity",
    "s_limits_key.toml": "limits.speed",
    "s_limits_linkage.toml": "limits",
}


SWEEP = 'scenario = "s_good.toml"\nangle_unit = "deg"\nlength_unit = "mm"\n{top}\n{params}\n'
RADIUS = '[[parameters]]\nfield = "sim.bandwidth"\nvalues = [50, 100]'


def sweep(top: str = 'mode = "grid"', params: str = RADIUS) -> str:
    """The text of a sweep of the good scenario with some parts replaced."""
    return SWEEP.format(top=top, params=params)


SWEEP_FILES: dict[str, tuple[str, str]] = {
    # name: (text, the field its one line must name)
    "w_no_scenario.toml": ('angle_unit = "deg"\nlength_unit = "mm"\n' + RADIUS, "scenario"),
    "w_scenario_missing.toml": (sweep().replace("s_good.toml", "nothing.toml"), "scenario"),
    "w_scenario_bad.toml": (
        sweep().replace("s_good.toml", "s_record_rate_nan.toml"),
        "record.rate",
    ),
    "w_mode_bad.toml": (sweep(top='mode = "everything"'), "mode"),
    "w_unknown_key.toml": (sweep(top='mode = "grid"\nworkers = 8'), "workers"),
    "w_no_parameters.toml": (sweep(params=""), "parameters"),
    "w_parameters_not_tables.toml": (sweep(params="parameters = [1, 2]"), "parameters"),
    "w_field_missing.toml": (sweep(params="[[parameters]]\nvalues = [1]"), "parameters[0].field"),
    "w_field_root.toml": (
        sweep(params='[[parameters]]\nfield = "robot"\nvalues = ["ur5e"]'),
        "parameters[0].field",
    ),
    "w_field_table.toml": (
        sweep(params='[[parameters]]\nfield = "obstacles.pos"\nvalues = [1]'),
        "parameters[0].field",
    ),
    "w_field_garbage.toml": (
        sweep(params='[[parameters]]\nfield = "path..radius[x]"\nvalues = [1]'),
        "parameters[0].field",
    ),
    "w_dh_field.toml": (
        sweep(params='[[parameters]]\nfield = "dh.joints[1].limits"\nvalues = [1]'),
        "parameters[0].field",
    ),
    "w_dh_joint.toml": (
        sweep(params='[[parameters]]\nfield = "dh.joints[9].a"\nvalues = [1]'),
        "parameters[0].values",
    ),
    "w_dh_huge.toml": (
        sweep(params='[[parameters]]\nfield = "dh.joints[1].a"\nvalues = [1e300]'),
        "parameters[0].values[0]",
    ),
    "w_dh_nan.toml": (
        sweep(params='[[parameters]]\nfield = "dh.joints[1].d"\nrange = [nan, 1]\nsteps = 2'),
        "parameters[0].range",
    ),
    "w_both.toml": (sweep(params=RADIUS + "\nrange = [1, 2]"), "parameters[0]"),
    "w_neither.toml": (sweep(params='[[parameters]]\nfield = "sim.bandwidth"'), "parameters[0]"),
    "w_values_empty.toml": (
        sweep(params='[[parameters]]\nfield = "sim.bandwidth"\nvalues = []'),
        "parameters[0].values",
    ),
    "w_value_out_of_bounds.toml": (
        sweep(params='[[parameters]]\nfield = "sim.timestep"\nvalues = [0.001, 1.0]'),
        "parameters[0].values",
    ),
    "w_value_wrong_type.toml": (
        sweep(params='[[parameters]]\nfield = "sim.bandwidth"\nvalues = ["fast"]'),
        "parameters[0].values",
    ),
    "w_range_reversed.toml": (
        sweep(params='[[parameters]]\nfield = "sim.bandwidth"\nrange = [100, 50]\nsteps = 2'),
        "parameters[0].range",
    ),
    "w_range_no_steps.toml": (
        sweep(params='[[parameters]]\nfield = "sim.bandwidth"\nrange = [50, 100]'),
        "parameters[0].steps",
    ),
    "w_steps_zero.toml": (
        sweep(params='[[parameters]]\nfield = "sim.bandwidth"\nrange = [50, 100]\nsteps = 0'),
        "parameters[0].steps",
    ),
    "w_grid_too_big.toml": (
        sweep(
            params='[[parameters]]\nfield = "sim.bandwidth"\nrange = [50, 100]\nsteps = 1000\n'
            '[[parameters]]\nfield = "sim.dampratio"\nrange = [0.5, 1]\nsteps = 1000'
        ),
        "parameters",
    ),
    "w_duplicate.toml": (sweep(params=RADIUS + "\n" + RADIUS), "parameters[1].field"),
    "w_random_no_samples.toml": (sweep(top='mode = "random"'), "samples"),
    "w_samples_zero.toml": (sweep(top='mode = "random"\nsamples = 0'), "samples"),
    "w_samples_huge.toml": (sweep(top='mode = "random"\nsamples = 10000000'), "samples"),
    "w_samples_on_grid.toml": (sweep(top='mode = "grid"\nsamples = 5'), "samples"),
    "w_seed_negative.toml": (sweep(top='mode = "random"\nsamples = 5\nseed = -1'), "seed"),
    "w_seed_float.toml": (sweep(top='mode = "random"\nsamples = 5\nseed = 1.5'), "seed"),
    "w_record_text.toml": (sweep(top='mode = "grid"\nrecord = "yes"'), "record"),
    "w_name_slash.toml": (sweep(top='name = "../evil"'), "name"),
    "w_units_bad.toml": (
        sweep().replace('length_unit = "mm"', 'length_unit = "inch"'),
        "length_unit",
    ),
    "w_linkage_dh.toml": (
        sweep(params='[[parameters]]\nfield = "dh.joints[0].a"\nvalues = [1]').replace(
            "s_good.toml", "s_lissajous_good.toml"
        ),
        "parameters[0].values",
    ),
    "w_binary.toml": ("\x00\x01garbage", ""),
}


def cases() -> list[tuple[str, str, tuple[str, ...], int, tuple[str, ...]]]:
    """Every in-process case (signals and the full disk are in test_faults)."""
    out: list[tuple[str, str, tuple[str, ...], int, tuple[str, ...]]] = []
    for name, field in MODEL_FIELDS.items():
        for verb in (FK, CHECK):
            argv = tuple(a.replace("{path}", "{d}/" + name) for a in verb)
            out.append(("model file", f"{verb[0]}-{name}", argv, 2, (name, field)))
    for name, field in SCENARIO_FIELDS.items():
        argv = ("run", "{d}/" + name, "--logs", "{logs}")
        out.append(("scenario file", f"run-{name}", argv, 2, (name, field)))
    for corpus in ("bad_models", "bad_scenarios"):
        folder = Path(__file__).resolve().parents[1] / "data" / corpus
        for path in sorted(folder.glob("*.toml")):
            argv = (
                ("fk", str(path), "--q", "0,0,0")
                if corpus == "bad_models"
                else ("run", str(path), "--logs", "{logs}")
            )
            out.append(
                (
                    "model file" if corpus == "bad_models" else "scenario file",
                    f"{corpus}-{path.stem}",
                    argv,
                    2,
                    (path.name,),
                )
            )
    out += [
        (
            "scenario file",
            "run-good-then-bad",
            ("run", "{d}/s_good.toml", "{d}/s_tour_short.toml", "--logs", "{logs}"),
            2,
            ("s_tour_short.toml", "path.duration"),
        ),
        (
            "scenario file",
            "run-duplicate-names",
            ("run", "{d}/s_dup_name_a.toml", "{d}/s_dup_name_b.toml", "--logs", "{logs}"),
            2,
            ("s_dup_name_b.toml", "name"),
        ),
    ]
    for name, (_, field) in SWEEP_FILES.items():
        argv = ("sweep", "{d}/" + name, "--out", "{logs}/sweep")
        out.append(("sweep file", f"sweep-{name}", argv, 2, (name, field)))
    out += _special_files()
    out += _cli_arguments()
    out += _builds()
    out += corpus_open.cases()
    return out


def _special_files() -> list[tuple[str, str, tuple[str, ...], int, tuple[str, ...]]]:
    specials = {
        "fifo": "{d}/fifo.toml",
        "dev-zero": "/dev/zero",
        "dev-null": "/dev/null",
        "directory": "{d}/folder.toml",
        "symlink-zero": "{d}/zero_link.toml",
        "missing": "{d}/missing.toml",
        "long-path": "{d}/" + "p" * 5000 + ".toml",
    }
    out: list[tuple[str, str, tuple[str, ...], int, tuple[str, ...]]] = []
    for tag, path in specials.items():
        shown = path.split("/")[-1][:40] if tag != "long-path" else "ppp"
        out.append(("special file", f"fk-{tag}", ("fk", path, "--q", "0"), 2, (shown,)))
        out.append(("special file", f"run-{tag}", ("run", path, "--logs", "{logs}"), 2, (shown,)))
        out.append(("special file", f"view-{tag}", ("view", path, "--summary"), 2, (shown,)))
        out.append(
            ("special file", f"sweep-{tag}", ("sweep", path, "--out", "{logs}/sw"), 2, (shown,))
        )
    return out


def _cli_arguments() -> list[tuple[str, str, tuple[str, ...], int, tuple[str, ...]]]:
    q = "--q"
    argvs: list[tuple[str, tuple[str, ...], tuple[str, ...]]] = [
        ("fk-empty-field", ("fk", "puma560", q, "0,,30,0,0,0"), ("--q", "empty")),
        (
            "run-viewer-port-negative",
            ("run", "puma_circle", "--spawn", "--viewer-port", "-1"),
            ("--viewer-port", "[1, 65535]"),
        ),
        (
            "run-viewer-port-huge",
            ("run", "puma_circle", "--spawn", "--viewer-port", "70000"),
            ("--viewer-port", "[1, 65535]"),
        ),
        ("fk-trailing-comma", ("fk", "puma560", q, "0,0,0,0,0,0,"), ("--q", "empty")),
        ("fk-huge", ("fk", "puma560", q, "1e308,0,0,0,0,0"), ("--q",)),
        ("fk-huge-deg", ("fk", "puma560", q, "1e5,0,0,0,0,0", "--deg"), ("--q",)),
        ("fk-nan", ("fk", "puma560", q, "nan,0,0,0,0,0"), ("--q", "finite")),
        ("fk-inf", ("fk", "puma560", q, "inf,0,0,0,0,0"), ("--q", "finite")),
        ("fk-letters", ("fk", "puma560", q, "a,b,c,d,e,f"), ("--q",)),
        ("fk-hex", ("fk", "puma560", q, "0x10,0,0,0,0,0"), ("--q",)),
        ("fk-count", ("fk", "puma560", q, "0,0"), ("--q", "6")),
        ("fk-empty", ("fk", "puma560", q, ""), ("--q",)),
        ("fk-missing-q", ("fk", "puma560"), ("kinsim fk", "--q")),
        ("fk-missing-robot", ("fk",), ("kinsim fk",)),
        ("fk-unknown-robot", ("fk", "puma561", q, PUMA_Q), ("puma561",)),
        ("fk-linkage", ("fk", "fivebar", q, "0,0"), ("fivebar", "kind")),
        ("fk-prismatic-huge", ("fk", "stanford", q, "0,0,1e9,0,0,0"), ("--q",)),
        ("fk-bad-option", ("fk", "puma560", q, PUMA_Q, "--bogus"), ("kinsim", "--bogus")),
        ("ik-pose-five", ("ik", "puma560", "--pose", "0.5,0.1,0.3,0,0"), ("--pose", "6")),
        ("ik-pose-huge", ("ik", "puma560", "--pose", "1e308,0,0,0,0,0"), ("--pose",)),
        ("ik-pose-nan", ("ik", "puma560", "--pose", "nan,0,0,0,0,0"), ("--pose",)),
        ("ik-pose-angle", ("ik", "puma560", "--pose", "0.5,0,0,1e10,0,0"), ("--pose",)),
        ("ik-pose-empty", ("ik", "puma560", "--pose", "0.5,,0.3,0,0,0"), ("--pose", "empty")),
        ("ik-matrix-15", ("ik", "puma560", "--matrix", ",".join(["0"] * 15)), ("--matrix", "16")),
        (
            "ik-matrix-bottom",
            ("ik", "puma560", "--matrix", "1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,2"),
            ("--matrix", "bottom row"),
        ),
        (
            "ik-matrix-skew",
            ("ik", "puma560", "--matrix", "1,0.1,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1"),
            ("--matrix", "orthonormal"),
        ),
        (
            "ik-matrix-mirror",
            ("ik", "puma560", "--matrix", "-1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1"),
            ("--matrix", "reflection"),
        ),
        (
            "ik-matrix-nan",
            ("ik", "puma560", "--matrix", "nan," + ",".join(["0"] * 15)),
            ("--matrix", "finite"),
        ),
        (
            "ik-matrix-far",
            ("ik", "puma560", "--matrix", "1,0,0,1e9,0,1,0,0,0,0,1,0,0,0,0,1"),
            ("--matrix",),
        ),
        (
            "ik-both",
            ("ik", "puma560", "--pose", "0.5,0,0,0,0,0", "--matrix", "1"),
            ("kinsim ik", "not allowed"),
        ),
        ("ik-neither", ("ik", "puma560"), ("kinsim ik", "required")),
        (
            "ik-qref-count",
            ("ik", "puma560", "--pose", "0.5,0.1,0.3,0,0,0", "--q-ref", "0,0"),
            ("--q-ref",),
        ),
        (
            "ik-qref-empty",
            ("ik", "puma560", "--pose", "0.5,0.1,0.3,0,0,0", "--q-ref", ",,,,,"),
            ("--q-ref", "empty"),
        ),
        ("check-samples-zero", ("check", "puma560", "--samples", "0"), ("--samples",)),
        ("check-samples-negative", ("check", "puma560", "--samples", "-1"), ("--samples",)),
        ("check-samples-huge", ("check", "puma560", "--samples", "1000000000000"), ("--samples",)),
        ("check-samples-float", ("check", "puma560", "--samples", "1.5"), ("--samples",)),
        ("check-samples-text", ("check", "puma560", "--samples", "many"), ("--samples",)),
        ("check-linkage-samples", ("check", "fivebar", "--samples", "100000"), ("--samples",)),
        ("check-seed-negative", ("check", "puma560", "--seed", "-1"), ("--seed",)),
        ("check-seed-huge", ("check", "puma560", "--seed", str(2**70)), ("--seed",)),
        ("check-unknown", ("check", "no_such_robot"), ("no_such_robot",)),
        (
            "run-logs-file",
            ("run", "{d}/s_good.toml", "--logs", "{d}/s_good.toml"),
            ("--logs", "folder"),
        ),
        ("run-logs-proc", ("run", "{d}/s_good.toml", "--logs", "/proc/kinsim-logs"), ("--logs",)),
        (
            "run-logs-under-file",
            ("run", "{d}/s_good.toml", "--logs", "{d}/s_good.toml/sub"),
            ("--logs",),
        ),
        (
            "run-conflict",
            ("run", "{d}/s_good.toml", "--baseline", "--update-baseline"),
            ("kinsim run", "not allowed"),
        ),
        (
            "run-missing-file",
            ("run", "{d}/nothing_here.toml", "--logs", "{logs}"),
            ("nothing_here.toml", "not found"),
        ),
        (
            "run-unknown-name",
            ("run", "no_such_scenario", "--logs", "{logs}"),
            ("no_such_scenario",),
        ),
        ("view-text", ("view", "{d}/s_good.toml", "--summary"), ("s_good.toml",)),
        ("run-jobs-zero", ("run", "{d}/s_good.toml", "-j", "0"), ("-j",)),
        ("run-jobs-negative", ("run", "{d}/s_good.toml", "-j", "-2"), ("-j",)),
        ("run-jobs-huge", ("run", "{d}/s_good.toml", "--jobs", "100000"), ("--jobs",)),
        ("run-jobs-text", ("run", "{d}/s_good.toml", "-j", "all"), ("-j",)),
        ("run-jobs-float", ("run", "{d}/s_good.toml", "-j", "1.5"), ("-j",)),
        ("sweep-jobs-zero", ("sweep", "{d}/w_ok.toml", "-j", "0"), ("-j",)),
        ("sweep-missing-file", ("sweep",), ("kinsim sweep",)),
        (
            "sweep-out-is-file",
            ("sweep", "{d}/w_ok.toml", "--out", "{d}/s_good.toml"),
            ("--out",),
        ),
        (
            "sweep-out-under-file",
            ("sweep", "{d}/w_ok.toml", "--out", "{d}/s_good.toml/sub"),
            ("--out",),
        ),
        ("view-garbage", ("view", "{d}/garbage.rrd", "--summary"), ("garbage.rrd",)),
        ("no-command", (), ("kinsim", "required")),
        ("unknown-command", ("fly",), ("kinsim", "fly")),
        ("top-bad-option", ("--bogus", "list"), ("kinsim", "--bogus")),
        ("list-extra", ("list", "extra"), ("kinsim", "extra")),
    ]
    return [("CLI argument", tag, argv, 2, frags) for tag, argv, frags in argvs]


def _builds() -> list[tuple[str, str, tuple[str, ...], int, tuple[str, ...]]]:
    return [
        ("build", "build-unknown", ("build", "no_such_robot"), 2, ("no_such_robot",)),
        ("build", "build-path", ("build", "../models/puma560"), 2, ("../models/puma560",)),
        ("build", "build-slash", ("build", "puma560/../../x"), 2, ("puma560/../../x",)),
        ("build", "build-empty-name", ("build", ""), 2, ("not a built-in",)),
        ("build", "build-dotdot", ("build", ".."), 2, ("..",)),
    ]


def write_files(folder: Path) -> None:
    """Write every file the cases name into ``folder`` (FIFOs, folders, links too)."""
    files = {**FILES, **{k: v[0] for k, v in SWEEP_FILES.items()}, "w_ok.toml": sweep()}
    for name, text in files.items():
        data = text.encode("utf-8") if not name.endswith("binary.toml") else text.encode("latin-1")
        (folder / name).write_bytes(data)
    os.mkfifo(folder / "fifo.toml")
    (folder / "folder.toml").mkdir()
    (folder / "zero_link.toml").symlink_to("/dev/zero")
    (folder / "garbage.rrd").write_bytes(b"RRF2" + os.urandom(256))
    corpus_open.write_files(folder)
