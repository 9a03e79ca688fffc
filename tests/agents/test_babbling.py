"""Motor babbling on the keyboard: no MuJoCo warnings, S and A as computed by hand, seeded, saved and loaded."""

import numpy as np
import pytest

import sim  # noqa: F401  (sets MUJOCO_GL before anything renders)
from agents.babbling import run_keyboard_babbling


@pytest.fixture(scope="module")
def babble():
    return run_keyboard_babbling(3, 2, primitive_duration_s=0.4, v_max_rad_s=0.1)



def test_babbling_steps_without_mujoco_warnings(babble):
    data, run = babble
    assert run.warnings() == {} and data.info["mujoco_warnings"] == {}
    assert len(run.samples("proprio")) == 4 and len(run.samples("vision")) == 4



def test_s_and_a_equal_a_primitive_computed_by_hand(babble):
    data, run = babble
    proprio = run.samples("proprio")
    ranges = np.array(data.info["joint_ranges"])
    q = proprio.value[:, :4]
    np.testing.assert_allclose(data.x[:, :4], ((q - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0]))[:-1])
    vision = run.samples("vision")
    np.testing.assert_allclose(data.x[:, 4:6], (vision.value / [320, 240])[:-1])
    # primitive 1 starts at 0.4 s (sample 2), its half ends at 0.6 s (sample 3 = x_next of step 2)
    i0 = 2
    expected = data.x_next[i0, :7] - data.x[i0, :7]
    np.testing.assert_allclose(data.S[:7, 1], expected)
    assert data.S[7, 1] == data.notes[1] / 127.0
    # A holds the velocity of each joint: +v in the first half of eq. 10, -v in the second
    np.testing.assert_allclose(data.m[0], data.A[:, 0])
    np.testing.assert_allclose(data.m[1], -data.A[:, 0])
    assert np.all(np.abs(data.A) <= 0.1)
    assert data.S.shape == (8, 2) and data.A.shape == (4, 2)



def test_same_seed_same_s_and_a(babble):
    data, _ = babble
    again, _ = run_keyboard_babbling(3, 2, primitive_duration_s=0.4, v_max_rad_s=0.1)
    np.testing.assert_array_equal(again.S, data.S)
    np.testing.assert_array_equal(again.A, data.A)



def test_sensorimotor_data_saves_and_loads(babble, tmp_path):
    from agents.sensorimotor import SensorimotorData

    data, _ = babble
    back = SensorimotorData.load(data.save(tmp_path / "sm.npz"))
    np.testing.assert_array_equal(back.S, data.S)
    np.testing.assert_array_equal(back.x_next, data.x_next)
    assert back.x_names == data.x_names and back.info == data.info
    assert back.events.dtype == data.events.dtype
