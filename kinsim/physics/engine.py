"""The one place kinsim imports MuJoCo and dm_control.

``MUJOCO_GL`` must be set before either is first imported: without a display, dm_control
otherwise warns about GLFW (an ImportError under ``-W error``). EGL renders headless.

dm_control (``mjcf``, which writes the models) is imported on first use of ``mjcf``:
~0.13 s of every process that runs, where a run whose model text is kept on disk
(:mod:`kinsim.physics.stored`) never writes one.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import TYPE_CHECKING, Any

import mujoco
from mujoco import batch

from kinsim.errors import ParameterError

__all__ = ["batch", "compile_model", "mjcf", "mujoco"]

if TYPE_CHECKING:
    from dm_control import mjcf


def __getattr__(name: str) -> Any:
    """``mjcf``: dm_control's module, imported here on first use (see the module)."""
    if name == "mjcf":
        from dm_control import mjcf

        globals()["mjcf"] = mjcf
        return mjcf
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def compile_model(xml: str, what: str) -> Any:
    """Compile MJCF text; a model MuJoCo refuses is one :class:`ParameterError` line."""
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        reason = " ".join(str(exc).split())
        raise ParameterError(what, f"MuJoCo cannot compile the model: {reason}") from None
