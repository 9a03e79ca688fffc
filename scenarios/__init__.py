"""Scenarios of the testbed (one module each, listed in ``scenarios.registry``) and the ``testbed`` CLI."""

import os

# Headless rendering by default; must be set before mujoco is first imported (see sim/__init__.py).
os.environ.setdefault("MUJOCO_GL", "egl")
# One BLAS thread unless the user set a count (common/blas.py says why).
from common.blas import default_to_one_blas_thread  # noqa: E402

default_to_one_blas_thread()
