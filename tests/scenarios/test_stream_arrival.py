"""A stream override whose latency reaches past the end of the run is refused before any work, naming
the stream; a latency just short of it passes."""

from __future__ import annotations

import pytest

from scenarios.cli import main
from scenarios.limits import SHORTEST_RUN_S
from scenarios.registry import get_scenario

#: a stream each scenario's robot reads
STREAM = {"babble": "wrench", "forward": "vision", "imitate": "vision", "play": "sound", "identify": "wrench",
          "grasp": "tactile"}


def _shortest(name: str, quick: bool) -> float:
    module = get_scenario(name)
    config = module.default_config()
    if quick:
        for key, value in module.quick_config().items():
            config[key] = value if not isinstance(value, dict) else {**config[key], **value}
    return float(SHORTEST_RUN_S[name](config))


def test_every_scenario_with_a_shortest_run_names_a_stream_here():
    assert set(STREAM) == set(SHORTEST_RUN_S)


@pytest.mark.parametrize("name", sorted(SHORTEST_RUN_S))
def test_a_delay_past_the_run_is_refused_naming_the_stream(name, tmp_path, capsys):
    shortest = _shortest(name, quick=True)
    stream = STREAM[name]
    out = tmp_path / "r.json"
    rc = main([name, "--quick", "--no-record", "--json", str(out), "--stream", f"{stream}.delay_s={shortest * 1.01}"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("testbed: error:") and err.count("\n") == 1
    assert f"the {stream} stream's samples would arrive after the end of the run" in err
    assert not out.exists()


@pytest.mark.parametrize("name", sorted(SHORTEST_RUN_S))
def test_a_delay_within_the_run_passes(name, capsys):
    shortest = _shortest(name, quick=True)
    override = f"{STREAM[name]}.delay_s={shortest * 0.99}"
    rc = main([name, "--quick", "--no-record", "--show-config", "--stream", override])
    assert rc == 0, capsys.readouterr().err
