"""The one place kinsim imports MuJoCo and dm_control.

``MUJOCO_GL`` must be set before either is first imported: without a display, dm_control
otherwise warns about GLFW (an ImportError under ``-W error``). EGL renders headless.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import Any

import mujoco
from dm_control import mjcf
from mujoco import batch

from kinsim.errors import ParameterError

__all__ = ["batch", "compile_model", "mjcf", "mujoco"]


def compile_model(xml: str, what: str) -> Any:
    """Compile MJCF text; a model MuJoCo refuses is one :class:`ParameterError` line."""
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        reason = " ".join(str(exc).split())
        raise ParameterError(what, f"MuJoCo cannot compile the model: {reason}") from None
