"""Simulation side of the testbed: scenes, sensor streams, controllers, recorder, datasets."""

import os

# Headless rendering by default: EGL with Mesa is available on the target machines, GLFW/OSMesa are not.
os.environ.setdefault("MUJOCO_GL", "egl")
# One BLAS thread unless the user set a count (common/blas.py says why).
from common.blas import default_to_one_blas_thread  # noqa: E402

default_to_one_blas_thread()


def _route_mujoco_warnings() -> None:
    # MuJoCo prints its warnings to stderr; a run counts them (data.warning) and stops with one error
    # line, so the text goes to the log instead (shown with -v) rather than around that line.
    import logging

    import mujoco

    log = logging.getLogger("sim.mujoco")
    mujoco.set_mju_user_warning(lambda message: log.info("MuJoCo: %s", message.strip()))


_route_mujoco_warnings()
