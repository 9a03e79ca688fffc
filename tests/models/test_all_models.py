"""Every model and scene loads, steps 2 s under seeded random controls, warns nothing, stays finite."""

import mujoco
import numpy as np
import pytest

from models import MODELS_DIR
from sim.scenes import SCENES, build_scene, mujoco_warnings

MODEL_FILES = sorted(
    p for folder in MODELS_DIR.iterdir() if folder.is_dir() and not folder.name.startswith("_")
    for p in (folder / f"{folder.name}.xml", folder / "scene.xml") if p.exists()
)


def _step_randomly(model: mujoco.MjModel, seconds: float = 2.0, seed: int = 0) -> mujoco.MjData:
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    limited = model.actuator_ctrllimited.astype(bool)
    steps = int(round(seconds / model.opt.timestep))
    for k in range(steps):
        if k % 100 == 0 and model.nu:
            # a new random target every 0.1 s (at 1 kHz) inside each actuator's ctrlrange
            data.ctrl[:] = np.where(limited, rng.uniform(lo, hi), rng.uniform(-1, 1, model.nu))
        mujoco.mj_step(model, data)
    return data


def test_every_model_folder_has_files():
    assert MODEL_FILES, "no model files found"
    assert any(p.parent.name == "arm4" for p in MODEL_FILES)


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_model_file_steps_cleanly(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = _step_randomly(model)
    assert mujoco_warnings(data) == {}
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert data.time > 1.9


@pytest.mark.parametrize("name", sorted(SCENES))
def test_registered_scene_steps_cleanly(name):
    scene = build_scene(name, np.random.default_rng(0))
    data = _step_randomly(scene.model)
    assert mujoco_warnings(data) == {}
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.sensordata))


def test_unknown_scene_lists_valid_names():
    with pytest.raises(KeyError, match="valid scenes: arm, keyboard, grasp; kept as aliases: identify"):
        build_scene("kitchen", np.random.default_rng(0))
