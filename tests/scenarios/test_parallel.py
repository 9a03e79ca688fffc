"""The process pool: order, shared data, one BLAS thread per worker, errors, seeds drawn up front."""

import os

import numpy as np
import pytest

from scenarios.parallel import blas_thread_counts, check_workers, draw_seeds, parallel_imap, parallel_map


def _square_after(item):
    import time

    value, sleep_s = item
    time.sleep(sleep_s)
    return value * value


def _offset(shared, item):
    return shared["offset"] + item


def _noisy_sum(seed):
    return float(np.random.default_rng(seed).normal(size=1000).sum())


def _fail_on_three(item):
    if item == 3:
        raise ValueError(f"item {item} is bad")
    return item


def test_two_workers_keep_the_items_order_share_data_and_give_one_blas_thread_each(monkeypatch):
    # the parent asks for two BLAS threads: the workers must still run with one
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    # the first item finishes last: the results still come back in the items' order
    assert parallel_map(_square_after, [(1, 0.6), (2, 0.0), (3, 0.0), (4, 0.0)], workers=2) == [1, 4, 9, 16]
    assert parallel_map(_offset, [1, 2, 3], workers=2, shared={"offset": 10}) == [11, 12, 13]
    counts = parallel_map(blas_thread_counts, [0, 1], workers=2)
    assert all(c and set(c) == {1} for c in counts), counts
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2"  # the parent's setting is left as it was


def test_ordered_iterator_yields_each_result_in_order_as_it_is_ready():
    # the first item finishes last: nothing is yielded before it, then the rest in order
    items = [(1, 0.8), (2, 0.0), (3, 0.0), (4, 0.0), (5, 0.0)]
    assert list(parallel_imap(_square_after, items, workers=2, window=2)) == [1, 4, 9, 16, 25]
    assert list(parallel_imap(_offset, [1, 2, 3], workers=2, shared={"offset": 10})) == [11, 12, 13]
    assert list(parallel_imap(_offset, [1, 2], workers=1, shared={"offset": 1})) == [2, 3]
    # one worker computes an item only when its result is asked for
    seen = []
    lazy = parallel_imap(seen.append, [1, 2, 3], workers=1)
    next(lazy)
    assert seen == [1]
    with pytest.raises(ValueError, match="item 3 is bad") as info:
        list(parallel_imap(_fail_on_three, [1, 2, 3, 4], workers=2))
    assert any("parallel_imap item 2" in note for note in info.value.__notes__)


def test_seeds_drawn_up_front_give_the_same_results_with_any_number_of_workers():
    seeds = draw_seeds(np.random.default_rng(0), 5)
    assert seeds == [int(np.random.default_rng(0).integers(2**31)) for _ in range(1)] + seeds[1:]
    serial = parallel_map(_noisy_sum, seeds, workers=1)
    assert parallel_map(_noisy_sum, seeds, workers=2, weights=[1, 5, 2, 4, 3]) == serial


def test_a_failing_item_raises_its_own_error_naming_the_item():
    with pytest.raises(ValueError, match="item 3 is bad") as info:
        parallel_map(_fail_on_three, [1, 2, 3, 4], workers=2)
    assert any("parallel_map item 2" in note for note in info.value.__notes__)
    with pytest.raises(ValueError, match="item 3 is bad"):
        parallel_map(_fail_on_three, [1, 2, 3], workers=1)


@pytest.mark.parametrize("bad", [0, -1, 65, 1000, 1.5, "2", True])
def test_bad_worker_counts_are_refused(bad):
    with pytest.raises(ValueError, match="whole number from 1 to 64"):
        check_workers(bad)


@pytest.mark.parametrize("good", [1, 2, 64])
def test_worker_counts_up_to_the_bound_are_taken(good):
    assert check_workers(good) == good


@pytest.mark.slow
def test_recognize_with_two_workers_equals_one_worker_apart_from_timings(tmp_path):
    import json

    from scenarios.cli import main
    from scenarios.sweep import without_timings

    out = {}
    for workers in (1, 2):  # the first run collects the quick dataset, the second reuses it
        out[workers] = tmp_path / f"rec{workers}.json"
        assert main(["recognize", "objects10", "--quick", "--no-record", "--no-progress", "--workers", str(workers),
                     "--data-dir", str(tmp_path / "data"), "--set", "epochs=2", "--set", "p_sweep=[1.5,2.0]",
                     "--json", str(out[workers])]) == 0
    one, two = (json.loads(out[w].read_text()) for w in (1, 2))
    assert without_timings(one) == without_timings(two)
    assert set(one["p_sweep"]) == {"1.5", "2.0"} and one["single_cues"]
