"""``testbed bench learners``: per-sample cost of the learners, measured in one run.

Combines the recognition learners' benchmark (``scenarios.bench.recognize``: update and prediction
time per sample at the ``objects10`` scale, against the paper's 6.36-65.51 ms per sample) and the
dictionary matcher's (``scenarios.bench.oew``: time per OEW / Exponential Weights round at K = 15
and K = 1000, against the paper's 0.128 s for 50 rounds).
"""

from __future__ import annotations

from types import SimpleNamespace

from . import forward as bench_forward
from . import oew as bench_oew
from . import recognize as bench_recognize


def _recognize(seed: int, quick: bool) -> dict:
    return bench_recognize.run_bench(seed=seed, quick=quick)


def _oew(seed: int, quick: bool) -> dict:
    # its scenario entry builds the timing table and the notes around run_bench
    return bench_oew.run({"quick": quick, "tables": False}, SimpleNamespace(seed=seed))


def _forward(seed: int, quick: bool) -> dict:
    return bench_forward.run_bench(seed=seed, quick=quick)


PARTS = {"bench_recognize": _recognize, "bench_oew": _oew, "bench_forward": _forward}


def run_bench(seed: int = 0, quick: bool = False) -> dict:
    results: dict = {"benchmark": "learners", "parts": {}, "extra_tables": [], "notes": []}
    for name, fn in PARTS.items():
        part = fn(seed, quick)
        results["parts"][name] = part
        tables = [part.get("table")] + list(part.get("extra_tables", []))
        results["extra_tables"].extend(t for t in tables if t)
        results["notes"].extend(part.get("notes", []))
    if results["extra_tables"]:
        results["table"] = results["extra_tables"].pop(0)
    return results
