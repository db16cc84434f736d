"""Names vulture cannot see used (`vulture kinsim tests .ci/vulture_whitelist.py`).

Each is used by something outside Python's static view: dm_control and MuJoCo
attributes set for the MJCF writer or the compiled model, command handlers that
``kinsim.cli.main`` imports by name, PEP 562 module hooks, and public record fields.
"""

# ruff: noqa
from kinsim import __dir__, __getattr__
from kinsim.cli.kinematics import cmd_fk, cmd_ik, cmd_list
from kinsim.cli.models import cmd_build, cmd_check
from kinsim.cli.runs import cmd_run, cmd_view
from kinsim.cli.workspace import cmd_workspace
from kinsim.physics.rig import SimTrace

# PEP 562 hooks of the package, and the handlers kinsim.cli.main imports by name
__dir__, __getattr__
_.error  # argparse calls ArgumentParser.error, which kinsim.cli.parser.Parser overrides
cmd_fk, cmd_ik, cmd_list, cmd_build, cmd_check, cmd_run, cmd_view, cmd_workspace

# dm_control.mjcf element attributes and MuJoCo model options, set to be written or used
_ = object()
_.autolimits, _.contype, _.conaffinity, _.density, _.armature, _.solref
_.disableflags, _.writeable

# the feed-forward force a run applied: a record field for users of a trace
SimTrace.qfrc_feedforward

# pytest reads the module-level marks of the physics tests
pytestmark  # type: ignore[name-defined]
