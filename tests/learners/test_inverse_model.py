import numpy as np
import pytest

from common.errors import ConfigError
from learners.inverse_model import ImitationSupervisor, RangeSearchInverseModel, confidence, expected_change


def _linear_system(seed, n_sensors=3, n_joints=4, n_primitives=60, scale=0.1):
    """x' = x + B v; babbling primitives v_i give S = B A (changes over one primitive half)."""
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(n_sensors, n_joints))
    A = rng.uniform(-1, 1, (n_joints, n_primitives)) * scale
    return B, A, B @ A


def test_one_command_reaches_a_target_in_the_span_exactly():
    B, A, S = _linear_system(0)
    model = RangeSearchInverseModel(S, A, radius=10.0)  # every column is a neighbour
    x = np.array([0.2, -0.1, 0.4])
    r = x + S[:, :5] @ np.array([0.3, -0.2, 0.1, 0.5, -0.4])  # in the span of the explored changes
    cmd = model.command(r - x)
    assert not cmd.explore and cmd.neighbours.size == S.shape[1]
    x_next = x + B @ cmd.v  # the plant, one primitive half long
    np.testing.assert_allclose(x_next, r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(expected_change(cmd, 0.5, 0.5), r - x, atol=1e-12)
    # a shorter control step closes its fraction of the error
    np.testing.assert_allclose(expected_change(cmd, 0.1, 0.5), 0.2 * (r - x), atol=1e-12)


def test_sign_convention_moves_towards_the_reference():
    B, A, S = _linear_system(1)
    model = RangeSearchInverseModel(S, A, radius=10.0)
    x = np.zeros(3)
    r = np.array([0.05, 0.0, -0.02])
    cmd = model.command(r - x)
    x_next = x + B @ cmd.v
    assert np.linalg.norm(r - x_next) < 1e-12 < np.linalg.norm(r - x)
    # the opposite sign (the worked example's x - x*) would move away
    assert np.linalg.norm(r - (x + B @ model.command(x - r).v)) > np.linalg.norm(r - x)


def test_weights_are_numpys_minimum_norm_least_squares_solution():
    rng = np.random.default_rng(2)
    S = rng.normal(size=(3, 40)) * 0.2
    A = rng.normal(size=(4, 40))
    model = RangeSearchInverseModel(S, A, radius=0.5)
    eps = np.array([0.1, -0.05, 0.08])
    cmd = model.command(eps)
    assert 3 < cmd.neighbours.size < 40  # a real range search: some columns in, some out
    d = np.linalg.norm(S.T - eps, axis=1)
    np.testing.assert_array_equal(cmd.neighbours, np.flatnonzero(d <= 0.5))
    S_t = S[:, cmd.neighbours]
    w_ref = np.linalg.lstsq(S_t, eps, rcond=None)[0]  # minimum-norm solution of S~ w = eps
    np.testing.assert_allclose(cmd.w, w_ref, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(cmd.v, A[:, cmd.neighbours] @ w_ref, rtol=1e-10, atol=1e-13)
    # and it is the minimum-norm one among exact solutions (underdetermined: more columns than rows)
    null = np.linalg.svd(S_t)[2][3:]
    other = w_ref + null.T @ rng.normal(size=null.shape[0])
    np.testing.assert_allclose(S_t @ other, S_t @ w_ref, atol=1e-12)
    assert np.linalg.norm(other) > np.linalg.norm(cmd.w)


def test_target_beyond_every_radius_gives_zero_command_and_asks_for_exploration():
    B, A, S = _linear_system(3)
    model = RangeSearchInverseModel(S, A, radius=0.05)
    far = np.abs(S).max() * 10 + 1.0
    cmd = model.command(np.array([far, far, -far]))  # an empty search is no error
    assert cmd.explore and cmd.neighbours.size == 0 and cmd.w.size == 0
    np.testing.assert_array_equal(cmd.v, np.zeros(4))
    np.testing.assert_array_equal(expected_change(cmd, 0.1, 0.5), np.zeros(3))
    # new experience near the target fills the gap (the tree is rebuilt)
    model.add_columns(np.array([far, far, -far]), np.array([1.0, 0.0, 0.0, 0.0]))
    cmd = model.command(np.array([far, far, -far]))
    assert not cmd.explore and cmd.neighbours.tolist() == [S.shape[1]]
    np.testing.assert_allclose(cmd.v, [1.0, 0.0, 0.0, 0.0], atol=1e-12)


def test_constrained_joint_gets_zero_command_and_its_row_stays_in_the_search():
    rng = np.random.default_rng(4)
    # rows: vision x, vision y, joint 0's own angle change (proprioception of the held joint)
    A = rng.uniform(-1, 1, (3, 80)) * 0.1
    B = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.7]])
    S = np.vstack([B @ A, A[:1]])
    model = RangeSearchInverseModel(S, A, radius=0.08, rows=[0, 1, 2])
    eps = np.array([0.03, 0.02, 0.0])  # joint 0 must stay where it is
    cmd = model.command(eps, constrained=[0])
    assert cmd.v[0] == 0.0 and np.any(cmd.v[1:] != 0.0)
    free = model.command(eps)
    np.testing.assert_array_equal(cmd.neighbours, free.neighbours)  # same search, only the command masked
    np.testing.assert_array_equal(cmd.v[1:], free.v[1:])
    # the joint's row is searched: a model without it finds other neighbours
    no_row = RangeSearchInverseModel(S, A, radius=0.08, rows=[0, 1])
    assert not np.array_equal(no_row.command(eps[:2]).neighbours, cmd.neighbours)
    # and columns that move joint 0 a lot are out of range
    assert np.all(np.abs(A[0, cmd.neighbours]) <= 0.08)
    bool_mask = model.command(eps, constrained=np.array([True, False, False]))
    np.testing.assert_array_equal(bool_mask.v, cmd.v)


def test_rows_select_the_referenced_modalities():
    B, A, S = _linear_system(5, n_sensors=4)
    model = RangeSearchInverseModel(S, A, radius=10.0, rows=np.array([True, False, True, False]))
    assert model.rows.tolist() == [0, 2]
    cmd = model.command(np.array([0.01, -0.02]))
    np.testing.assert_allclose(S[[0, 2]][:, cmd.neighbours] @ cmd.w, [0.01, -0.02], atol=1e-12)


@pytest.mark.parametrize("kwargs, word", [
    (dict(radius=0.0), "radius"), (dict(radius=-1.0), "radius"), (dict(radius=float("nan")), "radius"),
    (dict(radius="wide"), "radius"), (dict(radius=1.0, rows=[0, 5]), "rows"), (dict(radius=1.0, rows=[]), "rows"),
    (dict(radius=1.0, rows=[1, 1]), "rows"),
])
def test_bad_construction_is_named(kwargs, word):
    B, A, S = _linear_system(6)
    with pytest.raises(ConfigError, match=word):
        RangeSearchInverseModel(S, A, **kwargs)


def test_bad_matrices_and_queries_are_named():
    B, A, S = _linear_system(7)
    S_nan = S.copy()
    S_nan[1, 3] = np.nan
    with pytest.raises(ValueError, match="S contains"):
        RangeSearchInverseModel(S_nan, A, radius=1.0)
    with pytest.raises(ValueError, match="columns"):
        RangeSearchInverseModel(S, A[:, :-1], radius=1.0)
    model = RangeSearchInverseModel(S, A, radius=1.0)
    with pytest.raises(ValueError, match="eps"):
        model.command(np.array([0.1, np.nan, 0.0]))
    with pytest.raises(ValueError, match="eps"):
        model.command(np.zeros(2))
    with pytest.raises(ValueError, match="constrained"):
        model.command(np.zeros(3), constrained=[4])
    with pytest.raises(ValueError, match="dS"):
        model.add_columns(np.zeros((2, 1)), np.zeros((4, 1)))
    with pytest.raises(ValueError, match="dA"):
        model.add_columns(np.zeros((3, 1)), np.zeros((3, 1)))
    with pytest.raises(ValueError, match="step_s"):
        expected_change(model.command(np.zeros(3)), 0.0, 0.5)
    assert model.n_columns == S.shape[1]  # nothing was added by the rejected calls


# -- Algorithm 1 ------------------------------------------------------------------------------------
def test_confidence_is_the_paper_gaussian():
    assert confidence(0.0) == 1.0
    assert confidence(0.4) == pytest.approx(np.exp(-0.5), rel=1e-15)
    assert confidence(-0.4) == confidence(0.4)
    # a vector error: its root mean square
    assert confidence([0.4, -0.4]) == pytest.approx(np.exp(-0.5), rel=1e-15)
    # the threshold 0.6 sits near one sigma
    assert confidence(0.39) > 0.6 > confidence(0.41)


def test_low_confidence_means_below_06():
    sup = ImitationSupervisor()
    assert sup.threshold == 0.6 and sup.sigma == 0.4
    assert sup.step(0.45).kappa_r == 1  # C = 0.53
    assert sup.step(0.35).kappa_r == 1  # C = 0.68: not counted
    assert sup.step(e_r=0.0, e_p=0.45).kappa_p == 1


@pytest.mark.parametrize("kappa_bar", [1, 3, 5])
def test_algorithm1_fires_on_exactly_the_kappa_bar_th_low_confidence_step_and_resets(kappa_bar):
    sup = ImitationSupervisor(kappa_bar=kappa_bar)
    good, bad = 0.05, 0.8
    fired = []
    # high-confidence steps in between do not reset or advance the count
    pattern = [bad, good, bad, good, good] + [bad] * (2 * kappa_bar + 1)
    for e in pattern:
        fired.append(sup.step(e).babble)
    low = np.cumsum([e == bad for e in pattern])
    expected = [e == bad and n % kappa_bar == 0 for e, n in zip(pattern, low)]
    assert fired == expected
    assert sup.n_babbles == sum(expected)
    assert sup.kappa_r == low[-1] % kappa_bar and sup.kappa_p == 0


def test_algorithm1_counts_prediction_errors_too_and_resets_both():
    sup = ImitationSupervisor()  # kappa_bar 5 by default
    assert sup.kappa_bar == 5
    steps = [sup.step(e_r=0.0, e_p=0.9) for _ in range(4)]
    assert [s.kappa_p for s in steps] == [1, 2, 3, 4] and not any(s.babble for s in steps)
    sup.step(e_r=0.9, e_p=0.0)  # one low tracking confidence
    last = sup.step(e_r=0.0, e_p=0.9)  # the fifth low prediction confidence
    assert last.babble and (last.kappa_r, last.kappa_p) == (1, 5)
    assert (sup.kappa_r, sup.kappa_p) == (0, 0)  # both reset
    assert not sup.step(e_r=0.9, e_p=0.9).babble


@pytest.mark.parametrize("kwargs", [dict(kappa_bar=0), dict(kappa_bar=2.5), dict(threshold=1.5),
                                    dict(sigma=0.0)])
def test_supervisor_rejects_bad_settings(kwargs):
    with pytest.raises(ConfigError, match=list(kwargs)[0]):
        ImitationSupervisor(**kwargs)
