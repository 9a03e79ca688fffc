"""The explicit registry of scenes: ``build_scene(name, rng, **options)`` and ``SCENES``.

Each builder returns a :class:`sim.scenes.base.Scene` (the edited spec, the compiled model, what was drawn
at random and the streams it declares). ``testbed scene NAME --xml OUT`` writes the compiled scene for
``python -m mujoco.viewer``.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from sim.scenes.arm import (  # noqa: F401
    ARM_JOINTS,
    ARM_STREAMS,
    add_cable,
    add_series_elastic_transmissions,
    build_arm_scene,
    build_identify_scene,
    set_actuator_mode,
)
from sim.scenes.base import Scene, load_spec, mujoco_warnings  # noqa: F401
from sim.scenes.grasp import build_grasp_scene
from sim.scenes.keyboard import build_keyboard_scene

__all__ = ["Scene", "SCENES", "SCENE_ALIASES", "scene_name", "build_scene", "build_arm_scene", "ARM_JOINTS",
           "set_actuator_mode", "mujoco_warnings"]

#: scene name -> (builder, description)
SCENES: dict[str, tuple[Callable[..., Scene], str]] = {
    "arm": (build_arm_scene, "4-DoF arm with shoulder F/T sensor on a fixed torso, head camera, payload"),
    "keyboard": (build_keyboard_scene, "4-DoF arm with a fingertip and 60 skin taxels before a 25-key MIDI keyboard"),
    "grasp": (build_grasp_scene,
              "Barrett-style hand on a position-controlled mount above a table, one object, depth camera"),
}


#: former scene name -> its name now; kept for one release
SCENE_ALIASES: dict[str, str] = {"identify": "arm"}


def scene_name(name: str) -> str:
    """The registered name of scene ``name`` (an alias resolved; KeyError listing the valid names otherwise)."""
    name = SCENE_ALIASES.get(name, name)
    if name not in SCENES:
        aliases = ", ".join(f"{old} (= {new})" for old, new in SCENE_ALIASES.items())
        raise KeyError(f"unknown scene {name!r}; valid scenes: {', '.join(SCENES)}; kept as aliases: {aliases}")
    return name


def build_scene(name: str, rng: np.random.Generator, **options: Any) -> Scene:
    """Build the scene registered as ``name`` or one of its ``SCENE_ALIASES`` (KeyError listing the valid
    names otherwise)."""
    return SCENES[scene_name(name)][0](rng, **options)
