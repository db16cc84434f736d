"""Names vulture cannot see used (`vulture kinsim tests .ci/vulture_whitelist.py`).

Each is used by something outside Python's static view: dm_control and MuJoCo
attributes set for the MJCF writer or the compiled model, command handlers that
``kinsim.cli.main`` imports by name, PEP 562 module hooks, and public record fields.
"""

# ruff: noqa
from kinsim import __dir__, __getattr__
from kinsim.cli.calibrate import cmd_calibrate
from kinsim.cli.describe import cmd_export, cmd_import
from kinsim.cli.grade import cmd_grade
from kinsim.cli.kinematics import cmd_fk, cmd_ik, cmd_list
from kinsim.cli.models import cmd_build, cmd_check
from kinsim.cli.runs import cmd_run, cmd_view
from kinsim.cli.sweeps import cmd_sweep
from kinsim.cli.workspace import cmd_workspace
from kinsim.physics.rig import SimTrace

# PEP 562 hooks of the package, and the handlers kinsim.cli.main imports by name
__dir__, __getattr__
_.error  # argparse calls ArgumentParser.error, which kinsim.cli.parser.Parser overrides
cmd_fk, cmd_ik, cmd_list, cmd_build, cmd_check, cmd_run, cmd_view, cmd_import, cmd_export
cmd_grade, cmd_workspace, cmd_sweep, cmd_calibrate

# dm_control.mjcf element attributes and MuJoCo model options, set to be written or used
_ = object()
_.autolimits, _.contype, _.conaffinity, _.density, _.armature, _.solref
_.disableflags, _.writeable
# MjSpec attributes set before a kinematics-only compile (kinsim.physics.description)
_.material, _.fusestatic, _.boundmass, _.boundinertia

# the feed-forward force a run applied: a record field for users of a trace
SimTrace.qfrc_feedforward

# tqdm asks a stream whether it is a terminal (the progress tests' fake one)
_.isatty

# pytest reads the module-level marks of the physics tests
pytestmark  # type: ignore[name-defined]

# kinsim.testing is a pytest plugin: pytest calls its hooks and fixtures by name, users
# call its assertions; pytest reads pytest_plugins of a test module
_.pytest_addoption, _.pytest_configure, _.kinsim_simulation
_.assert_fk_matches, _.assert_ik_valid, _.assert_tracks
_.pytest_plugins, _._loaded_before_pytester
_._no_kept_models  # autouse fixtures pytest runs by itself

# tests/data/user: users' functions, called by name ("mistakes.py:fk_raises") from the tests
_.fk_degrees, _.fk_without_tool, _.fk_raises, _.fk_hangs, _.fk_text, _.fk_3x4, _.fk_nan
_.fk_exits, _.ik_degrees, _.ik_always_zero, _.ik_wrapped_out, _.ik_wrong_length, _.ik_turned
_.NOT_A_FUNCTION

# MjSpec elements: MuJoCo reads the fields kinsim sets on them when it compiles the spec
_.meshname, _.ipos, _.iquat, _.explicitinertial

# numba calls an event listener's hooks, multiprocessing a context's Process, numba reads
# an object's _numba_type_ and functools-aware tools its __wrapped__
_.on_start, _.on_end, _.Process, _.__wrapped__, _._numba_type_

# tqdm's attribute the progress test moves back (a compile's pause)
_.last_print_t

# pytest calls the hooks of the tests' conftest files by name
_.pytest_report_header, _.pytest_collection_modifyitems
