"""Short chunks (a closed loop's ticks) are placed from Python: the same instants, rows and counts as numpy's."""

import numpy as np
import pytest

from sim.run import _SampleBuffer
from sim.scenes import build_scene
from sim.sensors import PhysicsChunk
from sim.sensors.wrench import WrenchSensor
from sim.streams import StreamData, StreamSpec


def _chunks(dt_s: float, lengths):
    """Consecutive chunks of these step counts, from step 0, with only the times filled in."""
    step = 0
    for n in lengths:
        t = (step + np.arange(n)) * dt_s
        empty = np.zeros((n, 0))
        yield PhysicsChunk(None, t, float((step + n) * dt_s), empty, empty, empty, empty)
        step += n


@pytest.mark.parametrize("rate_hz", [500.0, 250.0, 333.0, 15.0, 1000.0, 1200.0])
def test_instants_and_rows_equal_instants_then_step_index(rate_hz):
    scene = build_scene("identify", np.random.default_rng(0))
    spec = StreamSpec("wrench", "wrench", rate_hz=rate_hz)
    fast = WrenchSensor(spec, scene, np.random.default_rng(1))
    plain = WrenchSensor(spec, scene, np.random.default_rng(1))
    # 1-3-step chunks take the Python path, the 40-step ones numpy's; the instants of 500 Hz and 250 Hz
    # fall on physics steps (dt = 2 ms here), where the side of the search decides the row
    lengths = np.random.default_rng(2).choice([1, 2, 3, 40], size=300, p=[0.4, 0.3, 0.2, 0.1])
    placed = 0
    for chunk in _chunks(0.002, lengths):
        instants, rows = fast.instants_and_rows(chunk)
        expected = plain.instants(chunk)
        assert instants.dtype == expected.dtype and instants.tobytes() == expected.tobytes()
        expected_rows = plain.step_index(chunk, expected)
        assert rows.dtype == expected_rows.dtype and np.array_equal(rows, expected_rows)
        placed += len(instants)
    assert placed == int(np.ceil(sum(lengths) * 0.002 * rate_hz - 1e-6))


def test_available_count_equals_the_search_over_every_sample():
    buf = _SampleBuffer("wrench")
    assert buf.count_available(1.0) == 0
    t = np.arange(40) / 250.0
    for k in range(0, 40, 3):
        part = t[k:k + 3]
        buf.append(StreamData("wrench", part, part + 0.033, np.zeros((len(part), 1)), np.zeros((len(part), 1)),
                              np.ones(len(part), dtype=bool)))
        for now_s in (part[0], part[-1] + 0.033, part[-1] + 0.0329, part[-1] + 0.04, 0.0):
            expected = int(np.searchsorted(buf.view().t_available_s, now_s + 1e-9, side="right"))
            assert buf.count_available(now_s) == expected
