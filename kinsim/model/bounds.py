"""What kinsim accepts: the documented, physically sensible range of every input.

Every number a user gives (in a model file, a scenario file, on the command line or to a
constructor) is finite and inside the range below, checked once where it enters; names
are short and made of a safe character set (valid MJCF names and file names). The README
lists the same table (a test keeps the two equal).
"""

from __future__ import annotations

import math
import re

MAX_LENGTH = 100.0
"""Largest magnitude of a length [m]: link lengths and offsets, positions, sizes, strokes."""
MIN_LINK = 1e-3
"""Shortest link of a closed chain [m] (a bar MuJoCo can draw and integrate)."""
MAX_TWIST = 2.0 * math.pi
"""Largest magnitude of a constant angle [rad]: DH twists and offsets, rpy, phases."""
MAX_JOINT_ANGLE = 4.0 * math.pi
"""Largest magnitude of a revolute joint value or limit [rad] (two turns each way) in a
file or on the command line."""
MAX_JOINT_VALUE = 1e4
"""Largest magnitude of a joint value a Python call takes [rad, or m for a prismatic
joint] (``fk``, ``jacobian``, ``ik``'s ``q_ref``, a user IK function's answers ...): about
1,600 turns, a continuous joint's odometer or angles given in degrees, where FK keeps full
accuracy (cos and sin within 2 ulp, 3e-16). Beyond it the argument reduction's error grows
(1.6e-14 at 1e6 rad; 1e20 rad put the PUMA's tool 3e13 m away)."""
MAX_JOINT_RATES = (1e3, 1e6, 1e9)
"""Largest joint velocity, acceleration and jerk limit a model file may state [rad/s,
rad/s^2, rad/s^3 or m/s, m/s^2, m/s^3]."""
MAX_MASS = 1e4
"""Largest mass of one link [kg]; its inertia entries are at most ``MAX_MASS * MAX_LENGTH**2``
[kg m^2] in magnitude."""
MAX_JOINT_EFFORT = 1e6
"""Largest joint torque limit, armature, damping and friction a model file may state (the
same bound in each one's unit: N m, kg m^2, N m s/rad, N m; or N, kg, N s/m, N)."""
MAX_JOINTS = 64
"""Most joints of a serial model."""
MAX_POSITION = 1e5
"""Largest magnitude of a target's position coordinate given to IK in Python [m]
(``ik``, ``ik_batch``): five times past the farthest point of any model within these
bounds (``MAX_JOINTS`` rows of offsets and a stroke of ``MAX_LENGTH`` each, a base and a
tool: under 2e4 m), so that a target far outside any workspace is answered unreachable."""
MAX_NAME = 64
"""Longest name [characters] of a model, joint, scenario or obstacle."""
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
"""A name: letters, digits, ``_``, ``.`` and ``-``, not starting with ``.`` or ``-``."""

MAX_DURATION = 1e6
"""Longest path [s] (the sample count bounds it further: ``MAX_SAMPLES`` steps)."""
TIMESTEP = (1e-5, 0.05)
"""Physics step [s]."""
BANDWIDTH = (0.1, 1e4)
"""Servo natural frequency [rad/s] (stability is checked against the timestep too)."""
DAMPRATIO = (0.05, 10.0)
"""Servo damping ratio [-]."""
RECORD_RATE = (0.01, 1e5)
"""Recording rate of poses, points and joints [Hz] (``record.rate``)."""
MAX_POSITION_TOLERANCE = 1.0
"""Largest consistency, tracking or task tolerance [m]."""
MAX_FREQUENCY = 100.0
"""Largest Lissajous frequency [Hz]."""
MAX_TURNS = 1000.0
"""Most turns of a circle."""
MAX_WAYPOINTS = 10_000
"""Most waypoints of a path."""
MAX_OBSTACLES = 256
"""Most obstacles of a scenario."""
MAX_REDUNDANCY_VALUES = 361
"""Most values of a 7-joint arm's redundant joint a path is solved at (``ik.redundancy``)."""
MIN_JUDGED_SAMPLES = 10
"""Fewest samples a run's tracking verdict must look at (after the settle time)."""
MAX_CHECK_SAMPLES = 10_000_000
"""Most random samples of ``kinsim check`` (run in blocks, so memory stays bounded)."""
MAX_SEED = 2**32 - 1
"""Largest random seed."""
MAX_VARIANTS = 100_000
"""Most variants of a sweep (grid combinations or random samples)."""
MAX_PARAMETERS = 16
"""Most parameters a sweep varies."""
MAX_JOBS = 256
"""Most worker processes of ``kinsim run -j`` and ``kinsim sweep -j``."""
MIN_CERTIFICATE_SAMPLES = 10_000
"""Fewest random configurations an import or export certificate compares (at most
``MAX_CHECK_SAMPLES``)."""
USER_CALL_TIMEOUT = (0.001, 3600.0)
"""Time limit of one call of a user's FK or IK function [s]."""
MAX_GRADE_SAMPLES = 1_000_000
"""Most random configurations or targets of ``kinsim grade``."""
MAX_DESCRIPTION_BYTES = 64 << 20
"""Largest URDF or MJCF file ``kinsim import`` reads [bytes]."""
MAX_DESCRIPTION_LINKS = 512
"""Most links (URDF) or bodies (MJCF) of a file ``kinsim import`` reads, counted before
MuJoCo compiles it (a 3,000-link chain took MuJoCo 85 s to refuse)."""
MAX_WORKSPACE_SAMPLES = 1_000_000_000
"""Most joint-space samples of a workspace map (streamed in chunks: memory stays bounded)."""
MIN_VOXEL = 1e-4
"""Smallest voxel edge of a workspace map [m]."""
MAX_VOXELS = 2**24
"""Most voxels (grid cells) of a workspace map, ~16.8 million (about 240 MB of maps)."""
MAX_ORIENTATIONS = 4096
"""Most tool orientations of a dexterous workspace map."""
MAX_IK_SOLVES = 20_000_000
"""Most IK solves (voxels times orientations) of an orientation-aware workspace map."""


def name_problem(name: str) -> str:
    """Why ``name`` is not a valid name, or ``""`` when it is."""
    if not name:
        return "expected a non-empty name"
    if len(name) > MAX_NAME:
        return f"expected a name of at most {MAX_NAME} characters, got {len(name)}"
    if not NAME_PATTERN.fullmatch(name):
        return (
            "expected a name of letters, digits, '_', '.' and '-' (not starting with '.' "
            f"or '-'), got {name!a}"
        )
    return ""
