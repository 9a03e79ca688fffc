"""The explicit registry of scenarios (name -> module) and of benchmarks."""

from __future__ import annotations

import importlib
from types import ModuleType

#: scenario name -> (module, one-line description); modules are imported only when used
SCENARIOS: dict[str, tuple[str, str]] = {
    "babble": ("scenarios.babble",
               "motor babbling on the 4-DoF arm with velocity primitives (paper 002, eq. 10), all streams recorded"),
    "play": ("scenarios.play", "a scripted demonstrator plays notes on the keyboard with the fingertip (paper 002)"),
    "forward": ("scenarios.forward", "forward models by an online ensemble of ESN, OESGP, RARX, LWPR (paper 002)"),
    "imitate": ("scenarios.imitate",
                "imitation of demonstrated notes with a constrained joint, range-search inverse model (paper 002)"),
    "identify": ("scenarios.identify",
                 "internal-force estimation from the shoulder F/T sensor: regressor, LS-SVM, LM network (paper 003)"),
    "grasp": ("scenarios.grasp",
              "one grasp of one object by the hand's controller, every stream recorded: phases, lift, pad forces, "
              "slip"),
    "collect": ("scenarios.collect",
                "collect a grasp dataset with the Barrett-style hand (objects10, bottles5, dictionary15)"),
    "audit": ("scenarios.audit",
              "checks a grasp dataset: taxel sums against contact forces, loaded fingertips, single-cue baselines"),
    "recognize": ("scenarios.recognize",
                  "online multi-kernel fusion of tactile and depth features: OM-ELM vs baselines (paper 000)"),
    "match": ("scenarios.match",
              "Optimistic Exponential Weights over a grasp dictionary with a prior from vision (paper 001)"),
}

#: benchmark name -> (module, description); each module has run_bench(...) -> dict with a "table"
BENCHMARKS: dict[str, tuple[str, str]] = {
    "sim": ("scenarios.bench.sim", "physics and streaming speed per scene, as ratios to raw mj_step"),
    "learners": ("scenarios.bench.learners", "per-sample update/prediction time of the learners"),
    "forward": ("scenarios.bench.forward", "per-call time of paper 002's forward models and their pool of 20"),
    "scale": ("scenarios.bench.scale",
              "a seed sweep serially, on 2 worker processes and on Ray: speed-up, equal results"),
}


def _lookup(table: dict[str, tuple[str, str]], name: str, what: str) -> ModuleType:
    if name not in table:
        raise KeyError(f"unknown {what} {name!r}; valid {what}s: {', '.join(table)}")
    return importlib.import_module(table[name][0])


def get_scenario(name: str) -> ModuleType:
    """The scenario module registered as ``name`` (KeyError listing the valid names otherwise)."""
    return _lookup(SCENARIOS, name, "scenario")


def get_benchmark(name: str) -> ModuleType:
    """The benchmark module registered as ``name`` (KeyError listing the valid names otherwise)."""
    return _lookup(BENCHMARKS, name, "benchmark")
