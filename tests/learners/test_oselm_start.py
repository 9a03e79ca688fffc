"""OS-ELM's initial block is solved stably: it matches an independent ridge solve for any C."""

import numpy as np
import pytest
import scipy.linalg

from learners.oselm import OSELM, initial_solution


def _block(n=40, L=150, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    centres = rng.normal(size=(L, 3))
    H = np.exp(-0.5 * ((X[:, None, :] - centres[None, :, :]) ** 2).sum(-1))
    T = np.where(rng.random((n, 3)) < 0.5, -1.0, 1.0)
    return H, T


EPS = np.finfo(float).eps


def _ridge_lstsq(H, T, C):
    # independent reference: min ||H B - T||^2 + ||B||^2 / C as one least-squares problem
    L = H.shape[1]
    A = np.vstack([H, np.eye(L) / np.sqrt(C)])
    return np.linalg.lstsq(A, np.vstack([T, np.zeros((L, T.shape[1]))]), rcond=None)[0]


@pytest.mark.parametrize("C", [1.0, 1e2, 1e6, 1e10])
def test_initial_weights_match_a_stable_ridge_solve(C):
    H, T = _block()
    _, B = initial_solution(H, T, C)
    ref = _ridge_lstsq(H, T, C)
    # the Woodbury form this replaces is off by ~2e-2 here at C = 1e10 (4e-4 at 1e6 on the paper's sizes);
    # two backward-stable solves of the same problem agree to (columns x eps x cond) of the stacked matrix
    A = np.vstack([H, np.eye(H.shape[1]) / np.sqrt(C)])
    tol = H.shape[1] * EPS * np.linalg.cond(A) * np.abs(ref).max()
    assert tol < 1e-6 * np.abs(ref).max()  # still far below the Woodbury form's error
    np.testing.assert_allclose(B, ref, rtol=0, atol=tol)


def test_the_woodbury_form_really_fails_at_large_C():
    # the reason for the SVD: the previous formula loses the digits this test demands
    H, T = _block()
    C = 1e10
    inner = np.eye(len(H)) + C * (H @ H.T)
    P = C * np.eye(H.shape[1]) - C ** 2 * (H.T @ scipy.linalg.solve(inner, H, assume_a="pos"))
    ref = _ridge_lstsq(H, T, C)
    assert np.abs(P @ (H.T @ T) - ref).max() > 1e-8 * np.abs(ref).max()


@pytest.mark.parametrize("C", [1.0, 50.0])
def test_initial_P_is_the_inverse_of_the_regularised_gram(C):
    H, T = _block(n=30, L=60, seed=1)
    P, _ = initial_solution(H, T, C)
    A = np.eye(60) / C + H.T @ H
    # two inverses of A agree to (size x eps x cond(A)) relative to the inverse's size
    inv = np.linalg.inv(A)
    np.testing.assert_allclose(P, inv, rtol=0, atol=60 * EPS * np.linalg.cond(A) * np.abs(inv).max())


def test_more_samples_than_neurons_are_solved_too():
    H, T = _block(n=80, L=20, seed=2)
    C, L = 1e6, 20
    P, B = initial_solution(H, T, C)
    ref = _ridge_lstsq(H, T, C)
    stacked = np.vstack([H, np.eye(L) / np.sqrt(C)])
    np.testing.assert_allclose(B, ref, rtol=0, atol=L * EPS * np.linalg.cond(stacked) * np.abs(ref).max())
    # P's entries are of size C and carry an absolute error of order eps * C (initial_solution's
    # docstring); times A that is at most L * eps * C * ||A||_2 in any entry of P A - I
    A = np.eye(L) / C + H.T @ H
    np.testing.assert_allclose(P @ A, np.eye(L), rtol=0, atol=L * EPS * C * np.linalg.norm(A, 2))


def test_network_at_large_C_fits_its_block_like_the_reference():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(30, 2))
    y = (X[:, 0] > 0).astype(int)
    net = OSELM(n_hidden=50, C=1e10, n_initial=30, seed=0)
    for x, label in zip(X, y):
        net.learn_one(x, label)
    H = net.hidden(X)
    T = -np.ones((30, 2))
    T[np.arange(30), [net.classes_.index(v) for v in y]] = 1.0
    ref = _ridge_lstsq(H, T, 1e10)
    stacked = np.vstack([H, np.eye(50) / np.sqrt(1e10)])
    np.testing.assert_allclose(net.beta, ref, rtol=0, atol=50 * EPS * np.linalg.cond(stacked) * np.abs(ref).max())
