"""Property: any wrong input to any subcommand is refused before work starts, as one line, exit status 2.

Hypothesis draws, per subcommand, a configuration key or flag and a wrong value for it (wrong type,
out of its declared range in scenarios/limits.py, NaN, inf, an empty list or an empty list item, a
worker count outside 1-64, an unwritable or clashing output path). ``scenarios.cli.main`` runs
in-process with a guard: a scenario's ``run``, a recorder or a Ray start fails the test, so nothing
may have started before the refusal. No file may be left in the run's folder.
"""

from __future__ import annotations

import contextlib
import io
import math
import sys
import tempfile
import types
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scenarios.base import _leaves
from scenarios.cli import main
from scenarios.limits import LIMITS
from scenarios.registry import SCENARIOS, get_scenario

#: examples drawn per subcommand (a refusal takes a few ms; the whole file stays within seconds)
EXAMPLES = 150

SCENARIO_ARGS = {name: [name] for name in SCENARIOS}
SCENARIO_ARGS["collect"] = ["collect", "objects10"]


def _bad_values(default, limit) -> list[str]:
    """Texts that ``--set KEY=TEXT`` must refuse for a key with this default and limit."""
    bad = []
    numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
    elements = default if isinstance(default, list) else None
    if elements is not None and elements and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                 for v in elements):
        numeric = True
    if numeric:
        bad += ["nan", "inf", "-inf", "abc", "true"]
        if limit is not None:
            for bound, step in ((limit.gt, 0), (limit.ge, -1), (limit.lt, 0), (limit.le, 1)):
                if bound is not None:
                    below = limit.gt is not None and bound == limit.gt or limit.ge is not None and bound == limit.ge
                    value = bound - (1 if below else -1) * max(1.0, abs(bound)) if step else bound
                    bad.append(repr(float(value)) if isinstance(default, float) or elements is not None
                               and any(isinstance(v, float) for v in elements) else str(int(math.floor(value))))
    if isinstance(default, bool):
        bad += ["maybe", "2"]
    if elements is not None:
        if limit is not None and limit.min_length:
            bad += ["[]"]
        if elements:
            first = str(elements[0])
            bad += [f"{first},,{first}", f"{first},"]
    if limit is not None and limit.choices is not None and isinstance(default, str):
        bad += ["no-such-choice"]
    return bad


def _cases(name: str) -> list[list[str]]:
    module = get_scenario(name)
    config = module.default_config()
    limits = LIMITS.get(name, {})
    cases = []
    for key, default in _leaves(config):
        if key == "stream_overrides":
            continue
        for text in _bad_values(default, limits.get(key)):
            cases.append(["--set", f"{key}={text}"])
    cases += [["--set", "no_such_key=1"], ["--set", "novalue"]]
    return cases


FLAG_CASES = [["--workers", w] for w in ("0", "-1", "65", "1000", "abc", "1.5", "")] + \
             [["--seed", s] for s in ("-1", "abc", "1e3", "")] + [["--data-seed", "-5"]] + \
             [["--stream", s] for s in ("wrench.noise_std=nan", "wrench.noise_std=-1", "proprio.rate_hz=inf",
                                        "proprio.rate_hz=0", "proprio.delay_s=-1", "nofield=1")]
SCENARIO_FLAGS = {
    "play": [["--notes", n] for n in ("", ",", "60,,64", "60,", "200", "Q9", "60,abc")] + [["--midi", ""]],
    "imitate": [["--notes", n] for n in ("", "60,,64", "300")] + [["--radius", "nan"], ["--repeat", "0"],
                                                                   ["--primitives", "x"]],
    "recognize": [["--learners", ""], ["--learners", "OM-ELM,,OMCL"], ["--p", "nan"], ["--p", "5"]],
    "match": [["--individual", "99"], ["--individual", "-99"], ["--methods", ""], ["--methods", "OEW,,EW"],
              ["--M", "7"]],
    "babble": [["--scene", "moon"]],
}


def _path_cases(tmp: Path) -> list[list[str]]:
    same = str(tmp / "same.out")
    return [["--out", "/proc/nope.rrd"], ["--json", "/proc/nope.json"], ["--out", same, "--json", same],
            ["--json", str(tmp)], ["--data-dir", "/proc/nope"],
            ["--json", str(tmp / "d"), "--data-dir", str(tmp / "d")]]


@contextlib.contextmanager
def _nothing_may_start(name: str):
    """Fail if the scenario runs, a recording opens or Ray starts."""
    import sim.recorder

    module = get_scenario(name)
    saved_run, saved_rec = module.run, sim.recorder.Recorder
    saved_ray = sys.modules.get("ray")

    def refuse(*a, **k):
        raise AssertionError(f"work started for a refused command of {name}")

    fake_ray = types.ModuleType("ray")
    fake_ray.init = refuse
    module.run, sim.recorder.Recorder = refuse, refuse
    sys.modules["ray"] = fake_ray
    try:
        yield
    finally:
        module.run, sim.recorder.Recorder = saved_run, saved_rec
        if saved_ray is None:
            sys.modules.pop("ray", None)
        else:
            sys.modules["ray"] = saved_ray


def _refused(name: str, argv: list[str], tmp: Path) -> None:
    err = io.StringIO()
    out = io.StringIO()
    with _nothing_may_start(name), contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = main(argv)
    lines = [line for line in err.getvalue().splitlines() if line.strip()]
    assert rc == 2, (argv, rc, lines)
    assert len(lines) == 1 and lines[0].startswith("testbed: error: "), (argv, lines)
    assert not [p for p in tmp.rglob("*") if p.is_file()], (argv, list(tmp.rglob("*")))


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_a_wrong_input_is_refused_before_anything_runs(name, data):
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        choices = _cases(name) + FLAG_CASES + SCENARIO_FLAGS.get(name, []) + _path_cases(tmp)
        bad = data.draw(st.sampled_from(choices), label="wrong input")
        quick = data.draw(st.booleans(), label="--quick")
        extra = [] if "--out" in bad else ["--out", str(tmp / "run.rrd")]
        if "--json" not in bad:
            extra += ["--json", str(tmp / "run.json")]
        if "--data-dir" not in bad:
            extra += ["--data-dir", str(tmp / "data")]
        argv = SCENARIO_ARGS[name] + (["--quick"] if quick else []) + ["--no-progress"] + extra + bad
        _refused(name, argv, tmp)


SWEEP_CASES = [["--seeds", s] for s in ("", "x", "-1", "3-1", "0,0")] + \
              [["--grid", g] for g in ("duration_s=1,0", "duration_s=nan", "duration_s=1,,2", "nokey=1", "=1")] + \
              [["--set", "duration_s=-1"], ["--set", "record_rate_hz=1e9"], ["--num-cpus", "0"],
               ["--num-cpus", "1000"], ["--stream", "wrench.noise_std=nan"], ["--json", "/proc/x.json"]]


@settings(max_examples=EXAMPLES, deadline=None)
@given(bad=st.sampled_from(SWEEP_CASES), quick=st.booleans())
def test_a_wrong_sweep_is_refused_before_ray_starts(bad, quick):
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        argv = ["sweep", "babble", "--no-progress", "--data-dir", str(tmp / "data")] + (["--quick"] if quick else [])
        _refused("babble", argv + bad, tmp)
