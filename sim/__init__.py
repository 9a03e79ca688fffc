"""Simulation side of the testbed: scenes, sensor streams, controllers, recorder, datasets."""

import os

# Headless rendering by default: EGL with Mesa is available on the target machines, GLFW/OSMesa are not.
os.environ.setdefault("MUJOCO_GL", "egl")
