"""Test configuration: headless MuJoCo before anything imports it."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
