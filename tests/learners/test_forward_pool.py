"""What ``ForwardPool`` computes when a state is committed: the reservoirs' recurrent term ``W s`` and leak
term ``(1 - lr) s``, the RARX models' shifted histories, the LWPRs' packed trusted fields. Each next step
must be the one its members compute from their committed states alone, whatever committed them."""

import numpy as np
import pytest

from learners.esn import Reservoir
from learners.forward_eval import synthetic_arm_sequences
from learners.forward_pool import build_pool

SMALL = {"esn_units": [8, 10, 12, 14, 16], "oesgp_units": [8] * 5, "oesgp_capacity": 15}


def _from_scratch(pool, u):
    """Every member's prediction and next internal state for ``u``, by its own code from its committed state."""
    preds = np.stack([m.predict_one(u) for m in pool.members])
    states = {}
    for i, m in enumerate(pool.members):
        if hasattr(m, "reservoir"):
            states[i] = m.reservoir.next_state(m.state, u)
        elif hasattr(m, "regressor"):
            states[i] = m.regressor(u)[:-1]
    return preds, states


def _check_states(pool, states):
    for i, s in states.items():
        np.testing.assert_array_equal(pool.members[i].state, s, err_msg=pool.names[i])


def test_each_step_after_a_commit_equals_the_step_from_scratch():
    pool = build_pool(4, 2, SMALL, seed=4)
    assert pool._res_in_step is not None  # the recurrent term is computed at commit (the path under test)
    U, Y = synthetic_arm_sequences(8, 20, seed=9)
    for t, (u, y) in enumerate(zip(U, Y)):
        if t % 23 == 7:  # one member of each family learns on its own: the pool takes its arrays back
            for i in (1, 6, 11, 16):
                pool.members[i].predict_one(u)
                pool.members[i].learn_one(u, y)
            continue
        if t % 17 == 5:  # a step for another input first: the pool's step must not use up the commit's terms
            pool.predict(U[t - 1])
        preds, states = _from_scratch(pool, u)
        np.testing.assert_allclose(pool.predict(u), preds, rtol=0, atol=1e-12)
        if t % 13 == 12:  # a test-run step: the state advances, nothing learns
            pool.advance(u)
        else:
            pool.learn(u, y)
        _check_states(pool, states)
        if t % 29 == 28:
            pool.reset_state()
            assert all(np.all(m.state == 0.0) for m in pool.members if hasattr(m, "state"))
        if t == 60:  # members reset on their own
            pool.members[0].reset_state()
            pool.members[12].reset_state()
    assert all(m.n_fields.sum() > 4 for m in pool.members[15:])  # LWPR fields were made and trusted
    assert all(np.abs(m.W_out).max() > 0.1 for m in pool.members[:5])


def test_members_states_are_read_only_views_of_the_pool():
    """The recurrent terms follow the committed states: a member's own methods assign new arrays (which
    the pool takes back), and an assignment into the views is refused."""
    pool = build_pool(4, 2, SMALL, families=("esn", "rarx"), seed=0)
    for m in pool.members:
        with pytest.raises(ValueError, match="read-only"):
            m.state[0] = 1.0


def test_sparse_step_split_sums_as_the_whole_product():
    rng = np.random.default_rng(3)
    r = Reservoir(6, 40, connectivity=0.2, seed=1)
    step = r._step()
    split = step.split_columns(40)
    assert split is not None
    first, second = split
    for _ in range(20):
        s, u = rng.uniform(-1, 1, 40), rng.uniform(-1, 1, 6)
        y = first(s)
        second.accumulate(u, y)
        np.testing.assert_array_equal(y, step(np.concatenate([s, u])))
    step._fast = False  # the public product may sum otherwise: no split is promised
    assert step.split_columns(40) is None


@pytest.mark.parametrize("bad, message", [(np.array([np.nan, 0, 0, 0, 0, 0]), "non-finite"),
                                          (np.array([0, 0, np.inf, 0, 0, 0]), "non-finite"),
                                          (np.full(6, 1e300), "magnitude"), (np.zeros(5), "shape")])
def test_predict_rejects_a_bad_input_by_name(bad, message):
    pool = build_pool(4, 2, SMALL, families=("esn", "rarx"), seed=0)
    U, Y = synthetic_arm_sequences(1, 10, seed=1)
    for u, y in zip(U, Y):
        pool.predict(u)
        pool.learn(u, y)
    with pytest.raises(ValueError, match=message):
        pool.predict(bad)
    u = U[-1] * 0.9
    first = pool.predict(u)
    assert np.abs(first).max() > 0.0
    np.testing.assert_array_equal(pool.predict(u.tolist()), first)  # any array-like, checked the long way


def test_the_five_lwpr_members_hold_different_fields_and_predict_differently():
    """Paper 002 varies LWPR's activation threshold for new fields (w_gen) over its five instances: with the
    inputs divided by their range (as the experiment sets them up) the instances must differ, in their fields
    and in what they predict, or the family is one model counted five times."""
    U, Y = synthetic_arm_sequences(40, 20, seed=0)
    Ut, _ = synthetic_arm_sequences(5, 20, seed=1)
    span = np.ptp(U, axis=0)
    pool = build_pool(4, 2, families=("lwpr",), seed=0, input_range=np.where(span > 0, span, 1.0))
    for u, y in zip(U, Y):
        pool.predict(u)
        pool.learn(u, y)
    fields = [tuple(m.n_fields) for m in pool.members]
    assert len(set(fields)) == 5, fields
    assert all(min(f) > 1 for f in fields), fields  # the fields cover the babbled region, not one per output
    P = np.stack([np.stack([m.predict_one(u) for u in Ut]) for m in pool.members])
    # predictions are O(0.1-1); two members with different fields differ far above round-off (1e-15)
    for i in range(5):
        for j in range(i):
            assert np.max(np.abs(P[i] - P[j])) > 1e-9, (pool.names[i], pool.names[j])
