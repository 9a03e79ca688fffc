"""Simulation side of the testbed: scenes, sensor streams, controllers, recorder, datasets."""

import os

# Headless rendering by default: EGL with Mesa is available on the target machines, GLFW/OSMesa are not.
os.environ.setdefault("MUJOCO_GL", "egl")
# Single-threaded BLAS by default: the testbed's matrices are small to medium, and OpenBLAS threads
# spin-waiting on busy cores made solves 25-60x slower when other work shares the CPU (measured on
# a 2-core machine). Set OPENBLAS_NUM_THREADS (or OMP_NUM_THREADS) yourself to override; it must be
# set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
