"""The one place kinsim imports MuJoCo and dm_control.

``MUJOCO_GL`` must be set before either is first imported: without a display, dm_control
otherwise warns about GLFW (an ImportError under ``-W error``). EGL renders headless.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
from dm_control import mjcf
from mujoco import batch

__all__ = ["batch", "mjcf", "mujoco"]
