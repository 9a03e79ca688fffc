"""One-hidden-layer tanh network trained by Levenberg-Marquardt (eqs 1.16-1.19).

Fumagalli et al., "Learning to exploit proximal force sensing", section 1.3.3. The network
(eq 1.16) is

    h = tanh(W [x~; 1]),   mu(x~, w) = tanh(V [h; 1]),

with ``nu`` hidden units, inputs ``x~`` rescaled to [-1, 1] from the training ranges and outputs in the
tanh range mapped back to forces and torques. ``W`` is (nu x (n+1)) and ``V`` is (m x (nu+1)), so the
parameter count is ``(n+1) nu + (nu+1) m``. (The paper prints ``(nu+1) 2m``; with one bias per output
it is ``(nu+1) m``.) Training minimises ``Phi(w) = 1/2 sum_i |eps_i(w)|^2`` (eq 1.17), optionally plus
``lambda/2 |w|^2`` (weight decay), by the Levenberg-Marquardt step (eq 1.18)

    w <- w - (J^T J + (mu + lambda) I)^-1 (J^T eps + lambda w),

with the analytic Jacobian ``J = d eps / d w`` of eq 1.19, ``mu`` divided by 10 after a step that
lowers ``Phi`` and multiplied by 10 until one does (the Hagan-Menhaj schedule, as in Matlab's
``trainlm``: ``mu`` starts at 1e-3 and training stops when it exceeds 1e10). Weights start from
Nguyen-Widrow initialisation (seeded), applied to both layers.

Choices the paper leaves open, made here:

* Output scaling: each target axis is mapped from its training [min, max] to [-0.9, 0.9]
  (``output_margin``) rather than to the full [-1, 1], so the training extremes are reachable with
  finite weights and test values slightly beyond the training range remain representable.
* The residuals ``eps`` are measured in that normalised output space, which weights each axis by the
  inverse square of its training range; forces (N) and torques (N m) are then commensurable.
* Early stopping: a seeded ``validation_fraction`` of the training set is held out; training stops
  after ``max_fail`` consecutive epochs without a new best validation error (Matlab's default 6), and
  the weights of the best validation epoch are kept. The hidden size (default 5, 20, 50, 100, 150, the
  paper's list) with the lowest validation error is selected.

Cost. The Jacobian is analytic (eq 1.19) and never stored as an (l m) x W matrix; every epoch builds
one linear system from it by matrix products over all samples, and the damping values tried in that
epoch reuse it (only the diagonal changes):

* l m >= W (more residuals than weights): the normal equations ``J^T J`` (W x W) as blocks (see
  ``_normal_blocks``), about ``l (nu (n+1))^2 / 4 + 2 l m nu^2 (n+1)`` flops. ``J^T J`` is block
  diagonal in its output part (output j depends only on row j of V), so each damping value
  eliminates the m output blocks of size nu + 1 first (``_BlockSolver``): a symmetric rank-m (nu+1)
  update and one Cholesky factorisation of size nu (n+1) instead of one of size W;
* l m < W (small training sets, large networks): the same step in residual space (``_ResidualSystem``,
  the push-through identity), an (l m) x (l m) system built in about ``(l m)^2 nu`` flops. Without it a
  network of 150 hidden units on 12 inputs factorised a 2856 x 2856 matrix per damping value even when
  trained on 16 samples.

Training runs at most ``max_epochs`` = 200 epochs by default (Matlab's ``trainlm`` allows 1000); with
early stopping most runs end well before. Measured on the identification data (PVA: 12 inputs, 6
outputs; one BLAS thread, CPU seconds on a shared 2-core x86 machine at load about 10; the whole size
sweep 5, 20, 50, 100, 150, at most 100 epochs): 20 samples 6.0 s before the residual-space step, 0.03
s with it; 200 samples 11.7 s and 2.3 s; 2000 samples (normal equations, nu = 50, 100 and 150 all run
the 100 epochs) 211 s and 191 s. At 2000 samples and nu = 150 an epoch costs about 0.55 s for the
normal equations and 0.34 s per factorisation of the whole matrix, two damping values per epoch on
average (the schedule alternates between a rejected and an accepted value). The blocks cost 0.40 s
(the hidden block assembled without a 4-D gather) and the elimination 0.20 s per damping value
(6.2 instead of 7.8 GFlop; with 4 inputs, 0.7 instead of 1.5 GFlop); the whole PVA sweep at 2000
samples, run side by side with the factorisation of the whole matrix at load about 5, took 104 s
against 133 s. The step is the same; its rounding differs from a factorisation of the whole matrix,
which moves the identification NMSE by 1.4e-9 relative at most.

Most epochs try two damping values, the first rejected and the second (ten times larger) accepted.
Where the factorised system is large (``SCREEN_MIN_SIZE``) and the last epoch went that way, the second
value is factorised first and the first is screened by conjugate gradients preconditioned with that
factorisation (``_screen_rejection``: a few iterations of two triangular solves each, and a bound on
the cost of the exact step); it is factorised only when its rejection is not certain. Every accepted
step is the same factorisation and solve as before, so the training is the same bit for bit. The
residual-space step is screened the same way (without weight decay). Measured
on the PVA data at 2000 samples (100 epochs, one BLAS thread, CPU seconds, load about 1): nu = 100
26.2 s without the screen and 22.0 s with it, nu = 50 6.8 and 6.4 s, and with the 4 inputs of P at
nu = 150 21.0 and 19.6 s; 94 to 97 of the 100 epochs screened their first value. PVA at nu = 150, 40
epochs: 0.66 s and 0.56 s an epoch (33 screened). The whole PVA size sweep at 2000 samples of
``testbed identify`` (five sizes, at most 100 epochs) took 101 s before the screen and the cached
``A_hh`` gather and 83 s after (load about 4.5), with the same NMSE to the last bit.

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> X = rng.uniform(-1, 1, size=(200, 2)); Y = np.column_stack([np.sin(2 * X[:, 0]), X[:, 0] * X[:, 1]])
>>> net = LMNetwork(hidden_sizes=(8,), seed=0).fit(X, Y)
>>> bool(np.mean((net.predict(X) - Y) ** 2) < 1e-3)
True
"""

from __future__ import annotations

import functools
import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy.linalg.blas import dsyrk as _dsyrk
from scipy.linalg.blas import dtrsm as _dtrsm
from scipy.linalg.blas import dtrsv as _dtrsv
from scipy.linalg.lapack import dpotrf as _dpotrf
from scipy.linalg.lapack import dpotrs as _dpotrs

from .base import as_generator, check_array, check_batch_xy
from .lssvm import MinMaxScaler

__all__ = ["LMNetwork", "LMResult", "levenberg_marquardt", "nguyen_widrow_init", "network_forward",
           "n_network_params", "DEFAULT_HIDDEN_SIZES"]

log = logging.getLogger(__name__)

#: hidden sizes compared in the paper (section 1.3.3)
DEFAULT_HIDDEN_SIZES = (5, 20, 50, 100, 150)

#: samples per chunk when building the hidden-layer Jacobian (bounds memory at chunk*m*(n+1)*nu doubles)
JACOBIAN_CHUNK = 512


def n_network_params(n_in: int, n_hidden: int, n_out: int) -> int:
    """Number of weights and biases: ``(n_in + 1) n_hidden + (n_hidden + 1) n_out``."""
    return (n_in + 1) * n_hidden + (n_hidden + 1) * n_out


def _unpack(w: np.ndarray, n_in: int, n_hidden: int, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    k = (n_in + 1) * n_hidden
    return w[:k].reshape(n_hidden, n_in + 1), w[k:].reshape(n_out, n_hidden + 1)


def _nw_layer(n_in: int, n_units: int, rng: np.random.Generator) -> np.ndarray:
    # Nguyen & Widrow (1990): spread the units' active regions over the [-1, 1]^n_in input cube, with
    # weight-vector length beta = 0.7 n_units^(1/n_in) and biases uniform in [-beta, beta]
    beta = 0.7 * n_units ** (1.0 / n_in)
    weights = rng.uniform(-1.0, 1.0, size=(n_units, n_in))
    norms = np.linalg.norm(weights, axis=1, keepdims=True)
    weights = beta * weights / np.where(norms > 0.0, norms, 1.0)
    bias = rng.uniform(-beta, beta, size=(n_units, 1))
    return np.hstack([weights, bias])


def nguyen_widrow_init(n_in: int, n_hidden: int, n_out: int, seed: int | np.random.Generator) -> np.ndarray:
    """Flat parameter vector ``[W.ravel(), V.ravel()]`` with Nguyen-Widrow initialisation of both layers."""
    rng = as_generator(seed)
    W = _nw_layer(n_in, n_hidden, rng)
    V = _nw_layer(n_hidden, n_out, rng)
    return np.concatenate([W.ravel(), V.ravel()])


def network_forward(w: np.ndarray, X: np.ndarray, n_hidden: int, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """Hidden activations (l, nu) and outputs (l, m) of eq 1.16 for normalised inputs ``X`` (l, n)."""
    W, V = _unpack(w, X.shape[1], n_hidden, n_out)
    H = np.tanh(X @ W[:, :-1].T + W[:, -1])
    return H, np.tanh(H @ V[:, :-1].T + V[:, -1])


@dataclass
class LMResult:
    """Outcome of :func:`levenberg_marquardt`: final weights, per-epoch history and why it stopped.

    ``train_mse`` and ``val_mse`` are mean squared errors per residual in normalised output units
    (epoch 0 is the initial point); ``w`` are the weights of the best validation epoch when a
    validation set was given, otherwise of the last epoch. ``n_screened`` counts the damping values
    found rejected without their own factorisation (see :func:`_screen_rejection`).
    """

    w: np.ndarray
    train_mse: list = field(default_factory=list)
    val_mse: list = field(default_factory=list)
    best_epoch: int = 0
    n_epochs: int = 0
    stop_reason: str = ""
    mu: float = 0.0
    n_screened: int = 0


def _sym_index(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Upper-triangle indices of an n x n matrix and the map (n, n) -> position among them."""
    iu = np.triu_indices(n)
    pos = np.empty((n, n), dtype=np.intp)
    pos[iu] = np.arange(len(iu[0]))
    pos[iu[1], iu[0]] = pos[iu]
    return np.ravel_multi_index(iu, (n, n)), pos


@functools.lru_cache(maxsize=4)
def _hh_gather(n_hidden: int, n1: int) -> np.ndarray:
    """Flat positions in ``hh_sym`` (see :func:`_normal_blocks`) of every entry of ``A_hh`` (kh x kh).

    ``A_hh[(h, k), (g, l)] = hh_sym[(min(h, g), max(h, g)), (k, l)]`` (both factors symmetric), so one
    gather with this map copies and mirrors the triangle; it is the same for every epoch of a size.
    """
    flat_k, pos_k = _sym_index(n1)
    starts = np.concatenate([[0], np.cumsum(np.arange(n_hidden, 0, -1))])
    units = np.arange(n_hidden)
    lo, hi = np.minimum.outer(units, units), np.maximum.outer(units, units)
    pair = starts[lo] + (hi - lo)  # (h, g) -> row of hh_sym
    index = pair[:, None, :, None] * len(flat_k) + pos_k[None, :, None, :]  # (h, k, g, l)
    kh = n_hidden * n1
    dtype = np.int32 if starts[-1] * len(flat_k) < 2**31 else np.intp
    return index.reshape(kh, kh).astype(dtype)


def _normal_blocks(w: np.ndarray, X1: np.ndarray, T: np.ndarray, n_hidden: int,
                   n_out: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The blocks of ``A = J^T J`` and ``g = -J^T eps`` (= Jo^T E with Jo the output Jacobian) for eq 1.18.

    Returns ``(A_hh, A_ho, D, g)``: the hidden-hidden block (kh x kh, kh = nu (n+1)), the hidden-output
    block (kh x m (nu+1)), the m output-output blocks D (m, nu+1, nu+1) (``A`` is block diagonal there:
    output j depends only on the weights of its own row of V) and the gradient g.

    The Jacobian of eq 1.19 is analytic: with ``go_ij = 1 - O_ij^2`` and ``sh_ih = 1 - H_ih^2`` the
    hidden-layer row of residual (i, j) is ``U_ij. (x) x1_i`` (Kronecker product), ``U_ijh = go_ij V_jh sh_ih``,
    and the output row is ``go_ij [h_i; 1]`` in the block of output j. The blocks are built from these
    factors by matrix products over the samples, never storing the (l m) x W Jacobian:

    * hidden-hidden: ``sum_i (U_i^T U_i) (x) (x1_i x1_i^T)`` on the upper triangles of both symmetric
      factors. ``(U_i^T U_i)_hg = sh_ih sh_ig sum_j go_ij^2 V_jh V_jg``, so for each hidden unit h the
      row block g >= h is one product (l x m) (m x (nu - h)), two scalings and one product
      ((nu - h) x l) (l x (n+1)(n+2)/2); nothing of size l x nu^2 is formed.
    * hidden-output: ``V_jh sum_i go_ij^2 (sh_ih x1_ik) [h_i; 1]``, one matrix product for all outputs.
    * output-output: ``[h; 1]^T diag(go_.j^2) [h; 1]`` for output j.
    """
    l, n1 = X1.shape
    W, V = _unpack(w, n1 - 1, n_hidden, n_out)
    Vh = V[:, :-1]
    kh = n1 * n_hidden
    nv = n_hidden + 1
    D = np.zeros((n_out, nv, nv))
    g = np.zeros(len(w))
    flat_k, _ = _sym_index(n1)
    starts = np.concatenate([[0], np.cumsum(np.arange(n_hidden, 0, -1))])  # row h's block in hh_sym
    hh_sym = np.zeros((starts[-1], len(flat_k)))
    gh = np.zeros((n_hidden, n1))
    ho = np.zeros((kh, n_out * nv))
    for start in range(0, l, JACOBIAN_CHUNK):
        x1 = X1[start:start + JACOBIAN_CHUNK]
        c = len(x1)
        H = np.tanh(x1 @ W.T)
        H1 = np.hstack([H, np.ones((c, 1))])
        O = np.tanh(H1 @ V.T)
        E = T[start:start + JACOBIAN_CHUNK] - O
        go = 1.0 - O * O  # d tanh / dz at the outputs, (c, m)
        sh = 1.0 - H * H  # d tanh / da at the hidden units, (c, nu)
        go2 = go * go
        Q = (x1[:, :, None] * x1[:, None, :]).reshape(c, n1 * n1)[:, flat_k]
        for h in range(n_hidden):
            P = go2 @ (Vh[:, h:h + 1] * Vh[:, h:])  # sum_j go_ij^2 V_jh V_jg, g >= h
            P *= sh[:, h:h + 1]
            P *= sh[:, h:]
            hh_sym[starts[h]:starts[h + 1]] += P.T @ Q
        gh += (sh * ((go * E) @ Vh)).T @ x1  # sum_ij U_ijh E_ij x1_ik
        S = (sh[:, :, None] * x1[:, None, :]).reshape(c, kh)
        Z = (go2[:, :, None] * H1[:, None, :]).reshape(c, n_out * nv)
        ho += S.T @ Z
        for j in range(n_out):
            o = kh + j * nv
            D[j] += H1.T @ (go2[:, j:j + 1] * H1)
            g[o:o + nv] += H1.T @ (go[:, j] * E[:, j])
    A_hh = np.take(hh_sym, _hh_gather(n_hidden, n1))
    # ho[(h, k), (j, h')] carries every factor but V_jh
    v_rows = np.repeat(Vh.T, n1, axis=0)  # (kh, m): V_jh for row (h, k)
    ho = ho.reshape(kh, n_out, nv)
    ho *= v_rows[:, :, None]
    g[:kh] = gh.ravel()
    return A_hh, ho.reshape(kh, n_out * nv), D, g


def _normal_equations(w: np.ndarray, X1: np.ndarray, T: np.ndarray, n_hidden: int,
                      n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """``A = J^T J`` (W x W) and ``g = -J^T eps`` for eq 1.18, assembled from :func:`_normal_blocks`.

    Training solves with the blocks (:class:`_BlockSolver`); the assembled matrix is the reference form.
    """
    A_hh, A_ho, D, g = _normal_blocks(w, X1, T, n_hidden, n_out)
    kh, nv = len(A_hh), n_hidden + 1
    A = np.zeros((len(w), len(w)))
    A[:kh, :kh] = A_hh
    A[:kh, kh:] = A_ho
    A[kh:, :kh] = A_ho.T
    for j in range(n_out):
        o = kh + j * nv
        A[o:o + nv, o:o + nv] = D[j]
    return A, g


class _BlockSolver:
    """``(A + c I)^-1 g`` for the normal equations of eq 1.18, the output blocks eliminated first.

    ``A`` is block diagonal in its output part (``D_j``, one block of nu + 1 per output), so with
    ``D_j + c I = L_j L_j^T`` and ``Y_j = A_hj L_j^-T`` the hidden part of the step solves the Schur
    complement system

        (A_hh + c I - sum_j Y_j Y_j^T) s_h = g_h - sum_j Y_j L_j^-1 g_j,
        s_j = L_j^-T (L_j^-1 g_j - Y_j^T s_h).

    Per damping value this is one symmetric rank-k update (kh^2 m (nu+1) flops) and one Cholesky
    factorisation of size kh = nu (n+1), instead of one of size W = kh + m (nu+1): at nu = 150 with 12
    inputs 6.2 instead of 7.8 GFlop, and 0.7 instead of 1.5 GFlop with 4 inputs. It is the same step
    (block Gaussian elimination); the rounding differs from a factorisation of the whole matrix.
    Raises ``LinAlgError`` if ``A + c I`` is not positive definite. ``S`` and ``Y`` are kept between
    calls (Fortran order, so LAPACK works on them in place).
    """

    def __init__(self, kh: int, n_out: int, nv: int):
        self.kh, self.n_out, self.nv = kh, n_out, nv
        self.S = np.empty((kh, kh), order="F")
        self.Y = np.empty((kh, n_out * nv), order="F")

    def factor(self, A_hh: np.ndarray, A_ho: np.ndarray, D: np.ndarray, c: float) -> None:
        """Factorise ``A + c I`` (kept in ``S``, ``Y`` and the output blocks' factors) for :meth:`step`."""
        kh, nv = self.kh, self.nv
        self.factors = None  # a failed factorisation leaves nothing to solve with
        factors = []
        for j in range(self.n_out):
            cols = slice(j * nv, (j + 1) * nv)
            Dj = np.array(D[j], order="F")
            Dj.flat[::nv + 1] += c
            L, info = _dpotrf(Dj, lower=1, clean=1, overwrite_a=1)
            if info != 0:
                raise np.linalg.LinAlgError("output block not positive definite")
            factors.append(L)
            Yj = self.Y[:, cols]
            Yj[...] = A_ho[:, cols]
            out = _dtrsm(1.0, L, Yj, side=1, lower=1, trans_a=1, overwrite_b=1)  # A_hj L_j^-T
            if not np.shares_memory(out, Yj):
                Yj[...] = out
        S = self.S
        np.copyto(S.T, A_hh)  # A_hh is symmetric: its C-order copy is the Fortran-order matrix
        S.T.flat[::kh + 1] += c
        out = _dsyrk(-1.0, self.Y, beta=1.0, c=S, trans=0, lower=1, overwrite_c=1)
        if not np.shares_memory(out, S):
            S[...] = out
        _, info = _dpotrf(S, lower=1, clean=0, overwrite_a=1)
        if info != 0:
            raise np.linalg.LinAlgError("Schur complement not positive definite")
        self.factors, self.c = factors, c

    def step(self, g: np.ndarray) -> np.ndarray:
        """``(A + c I)^-1 g`` with the factors of the last :meth:`factor` call."""
        kh, nv = self.kh, self.nv
        z = np.empty(self.n_out * nv)
        for j, L in enumerate(self.factors):
            z[j * nv:(j + 1) * nv] = scipy.linalg.solve_triangular(L, g[kh + j * nv:kh + (j + 1) * nv], lower=True,
                                                                   check_finite=False)
        s_h, info = _dpotrs(self.S, g[:kh] - self.Y @ z, lower=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"dpotrs failed (info {info})")
        step = np.empty(len(g))
        step[:kh] = s_h
        for j, Lj in enumerate(self.factors):
            cols = slice(j * nv, (j + 1) * nv)
            step[kh + j * nv:kh + (j + 1) * nv] = scipy.linalg.solve_triangular(
                Lj, z[cols] - self.Y[:, cols].T @ s_h, lower=True, trans="T", check_finite=False)
        return step

    def solve(self, A_hh: np.ndarray, A_ho: np.ndarray, D: np.ndarray, g: np.ndarray, c: float) -> np.ndarray:
        self.factor(A_hh, A_ho, D, c)
        return self.step(g)

    # The two halves of ``(A + c I)^-1 = L^-T L^-1`` for the block factor ``L`` (output blocks first:
    # ``L = [[L_D, 0], [Y, L_S]]``), used by :func:`_screen_rejection`; vectors are ordered like ``g``.
    def _half_setup(self) -> None:
        nv = self.nv
        self._Linv = np.stack([scipy.linalg.solve_triangular(L, np.eye(nv), lower=True, check_finite=False)
                               for L in self.factors])  # (m, nv, nv): L_j^-1

    def forward(self, v: np.ndarray) -> np.ndarray:
        """``L^-1 v``."""
        kh, nv = self.kh, self.nv
        out = np.empty_like(v)
        z = np.matmul(self._Linv, v[kh:].reshape(self.n_out, nv, 1)).ravel()
        out[kh:] = z
        out[:kh] = _dtrsv(self.S, v[:kh] - self.Y @ z, lower=1)
        return out

    def backward(self, v: np.ndarray) -> np.ndarray:
        """``L^-T v``."""
        kh, nv = self.kh, self.nv
        out = np.empty_like(v)
        u = _dtrsv(self.S, v[:kh], lower=1, trans=1)
        out[:kh] = u
        r = (v[kh:] - self.Y.T @ u).reshape(self.n_out, nv, 1)
        out[kh:] = np.matmul(self._Linv.transpose(0, 2, 1), r).ravel()
        return out


def _gradient(w: np.ndarray, X1: np.ndarray, T: np.ndarray, n_hidden: int, n_out: int,
              lam: float) -> tuple[float, np.ndarray]:
    """The cost ``Phi(w)`` (eq 1.17 plus the weight decay) and its gradient ``-J^T (T - O) + lam w``."""
    W, V = _unpack(w, X1.shape[1] - 1, n_hidden, n_out)
    H = np.tanh(X1 @ W.T)
    H1 = np.hstack([H, np.ones((len(X1), 1))])
    O = np.tanh(H1 @ V.T)
    E = T - O
    goE = (1.0 - O * O) * E
    grad_h = ((1.0 - H * H) * (goE @ V[:, :-1])).T @ X1
    grad = -np.concatenate([grad_h.ravel(), (goE.T @ H1).ravel()])
    phi = 0.5 * float(np.sum(E * E))
    if lam != 0.0:
        grad += lam * w
        phi += 0.5 * lam * float(w @ w)
    return phi, grad


#: relative cost margin below which a screened damping value is not declared rejected
SCREEN_MARGIN_REL = 1e-4
#: CG iterations of a rejection screen (it gives up past them and the step is factorised)
SCREEN_MAX_ITER = 60
#: size of the factorised system (hidden block, or residuals in residual space) from which screening
#: pays (below it a factorisation costs less than the CG)
SCREEN_MIN_SIZE = 500


def _screen_rejection(solver, g: np.ndarray, c_low: float, w: np.ndarray, phi: float, X1: np.ndarray,
                      T: np.ndarray, n_hidden: int, n_out: int, lam: float, to_step=None, dual=None) -> bool:
    """True only when the step for damping ``c_low`` is certain to raise the cost (so it would be rejected).

    ``solver`` holds the factor ``L L^T`` of ``M = A + c I`` for a larger damping ``c`` (the next value
    the schedule tries). The step for ``c_low`` solves ``(M - d I) x = g``, ``d = c - c_low``; in the
    variable ``y = L^T x`` that is ``B y = L^-1 g`` with ``B = I - d L^-1 L^-T``, whose eigenvalues
    ``(lambda_i + c_low) / (lambda_i + c)`` lie in ``[c_low / c, 1]``, so conjugate gradients converge
    in a few tens of iterations, each two triangular solves instead of a factorisation. With the CG
    iterate ``y_k``, its residual ``r_k`` and ``x~ = L^-T y_k``, the exact step ``x`` satisfies to first
    order

        Phi(w + x) >= Phi(w + x~) - |L^-1 grad Phi(w + x~)| |r_k| c / c_low,

    since ``grad . (x - x~) = (L^-1 grad) . B^-1 r_k`` and ``|B^-1| <= c / c_low``. Rejection is declared
    when the bound is above ``Phi(w)`` with room to spare (twice the bound and ``SCREEN_MARGIN_REL``
    of ``Phi``, far above the rounding of the factorised step); otherwise the caller factorises.

    ``solver`` is a :class:`_BlockSolver` (``x`` is the step) or a :class:`_ResidualSystem` (``x`` is
    ``a``, the step ``J^T a``: ``to_step`` maps ``a`` to it, and the bound needs ``L^-1 J grad``, ``dual``
    maps ``grad`` to ``J grad``).
    """
    solver._half_setup()
    d = solver.c - c_low
    ratio = solver.c / c_low
    b = solver.forward(g)
    b_norm = float(np.linalg.norm(b))
    if not b_norm > 0.0:
        return False

    def apply_b(p: np.ndarray) -> np.ndarray:
        return p - d * solver.forward(solver.backward(p))

    y = np.zeros_like(b)
    r = b.copy()
    p = r.copy()
    rr = float(r @ r)
    checks = (1e-3, 1e-7)
    for it in range(SCREEN_MAX_ITER):
        q = apply_b(p)
        alpha = rr / float(p @ q)
        y += alpha * p
        r -= alpha * q
        rr_new = float(r @ r)
        if rr_new <= (checks[0] * b_norm) ** 2 or it == SCREEN_MAX_ITER - 1:
            r_true = float(np.linalg.norm(b - apply_b(y)))  # the recursion's residual drifts
            x = solver.backward(y)
            if to_step is not None:
                x = to_step(x)
            phi_x, grad = _gradient(w + x, X1, T, n_hidden, n_out, lam)
            bound = float(np.linalg.norm(solver.forward(grad if dual is None else dual(grad)))) * r_true * ratio
            if phi_x - phi > 2.0 * bound + SCREEN_MARGIN_REL * abs(phi):
                return True
            if phi_x < phi:  # a descent step (most likely accepted): factorise it
                return False
            checks = checks[1:]
            if not checks:
                return False
        p = r + (rr_new / rr) * p
        rr = rr_new
    return False


class _ResidualSystem:
    """The LM step of eq 1.18 in residual space, for fewer residuals (l m) than weights (W).

    By the push-through identity ``(J^T J + c I)^-1 J^T = J^T (J J^T + c I)^-1``, so a step needs the
    (l m) x (l m) kernel ``K = J J^T`` and one Cholesky factorisation of that size per tried damping
    value instead of one of size W. With the Jacobian rows of :func:`_normal_equations`,

        K[(i, j), (i', j')] = (U_ij . U_i'j') (x1_i . x1_i') + [j = j'] go_ij go_i'j ([h_i; 1] . [h_i'; 1]),

    which costs (l m)^2 nu, and ``J^T a`` is two small products; the Jacobian itself is never formed.
    With weight decay, ``(J^T J + c I)^-1 w = (w - J^T (K + c I)^-1 J w) / c``.
    """

    def __init__(self, w: np.ndarray, X1: np.ndarray, T: np.ndarray, n_hidden: int, n_out: int):
        l, n1 = X1.shape
        W, V = _unpack(w, n1 - 1, n_hidden, n_out)
        Z = X1 @ W.T
        H = np.tanh(Z)
        H1 = np.hstack([H, np.ones((l, 1))])
        Zo = H1 @ V.T
        O = np.tanh(Zo)
        self.E = T - O
        self.go = 1.0 - O * O
        self.U = self.go[:, :, None] * V[None, :, :-1] * (1.0 - H * H)[:, None, :]  # (l, m, nu)
        self.X1, self.H1, self.w = X1, H1, w
        Uf = self.U.reshape(l * n_out, n_hidden)
        K = Uf @ Uf.T
        K *= np.repeat(np.repeat(X1 @ X1.T, n_out, axis=0), n_out, axis=1)
        HH = H1 @ H1.T
        for j in range(n_out):
            K[j::n_out, j::n_out] += self.go[:, j, None] * HH * self.go[None, :, j]
        self.K = K
        self._Jw = None
        self._pre = (Z, Zo)

    def jt(self, a: np.ndarray) -> np.ndarray:
        """``J^T a`` for ``a`` (l, m) indexed like the residuals."""
        hidden = np.einsum("ij,ijh->ih", a, self.U).T @ self.X1
        return np.concatenate([hidden.ravel(), ((self.go * a).T @ self.H1).ravel()])

    def jw(self) -> np.ndarray:
        """``J w`` (l, m), for the weight-decay term."""
        if self._Jw is None:
            Z, Zo = self._pre
            self._Jw = np.einsum("ijh,ih->ij", self.U, Z) + self.go * Zo
        return self._Jw

    def jv(self, v: np.ndarray) -> np.ndarray:
        """``J v`` (l, m) for a vector ``v`` in weight space."""
        n1 = self.X1.shape[1]
        n_hidden = self.U.shape[2]
        kh = n1 * n_hidden
        hidden = np.einsum("ijh,ih->ij", self.U, self.X1 @ v[:kh].reshape(n_hidden, n1).T)
        return hidden + self.go * (self.H1 @ v[kh:].reshape(self.go.shape[1], -1).T)

    def factor(self, c: float) -> None:
        """Factorise ``K + c I`` for :meth:`factored_step`; raises LinAlgError if it is not positive definite."""
        self._factor = None
        M = np.array(self.K, order="F")  # the order LAPACK factorises in place (a C-order copy is copied again)
        M.flat[::M.shape[0] + 1] += c
        self._factor = scipy.linalg.cho_factor(M, lower=True, overwrite_a=True, check_finite=False)
        self.c = c

    def factored_step(self, lam: float) -> np.ndarray:
        """The step of :meth:`step` at the damping value of the last :meth:`factor` call."""
        c = self.c
        rhs = self.E if lam == 0.0 else self.E + (lam / c) * self.jw()
        a = scipy.linalg.cho_solve(self._factor, rhs.ravel(), check_finite=False).reshape(self.E.shape)
        out = self.jt(a)
        if lam != 0.0:
            out -= (lam / c) * self.w
        return out

    def step(self, c: float, lam: float) -> np.ndarray:
        """``(J^T J + c I)^-1 (J^T eps - lam w)``; raises LinAlgError if ``K + c I`` is not positive definite."""
        self.factor(c)
        return self.factored_step(lam)

    # the halves of (K + c I)^-1 = L^-T L^-1 and the maps between residual and weight space, for
    # _screen_rejection
    def _half_setup(self) -> None:
        pass

    def step_of(self, a: np.ndarray) -> np.ndarray:
        return self.jt(a.reshape(self.E.shape))

    def jv_flat(self, v: np.ndarray) -> np.ndarray:
        return self.jv(v).ravel()

    def forward(self, v: np.ndarray) -> np.ndarray:
        return _dtrsv(self._factor[0], v, lower=1)

    def backward(self, v: np.ndarray) -> np.ndarray:
        return _dtrsv(self._factor[0], v, lower=1, trans=1)


def _sse(w: np.ndarray, X: np.ndarray, T: np.ndarray, n_hidden: int, n_out: int) -> float:
    _, O = network_forward(w, X, n_hidden, n_out)
    return float(np.sum((T - O) ** 2))


def levenberg_marquardt(w0: np.ndarray, X: np.ndarray, T: np.ndarray, n_hidden: int,
                        X_val: np.ndarray | None = None, T_val: np.ndarray | None = None, *,
                        max_epochs: int = 200, max_fail: int = 6, weight_decay: float = 0.0,
                        mu_init: float = 1e-3, mu_dec: float = 0.1, mu_inc: float = 10.0,
                        mu_max: float = 1e10, goal_mse: float = 0.0, min_grad: float = 1e-10,
                        screen_rejections: bool = True) -> LMResult:
    """Train the network of eq 1.16 from ``w0`` on normalised ``X`` (l, n), ``T`` (l, m) by eq 1.18.

    Stops on: ``max_epochs``; training MSE <= ``goal_mse``; gradient norm < ``min_grad``; ``mu > mu_max``
    (no step lowers the cost); or, with a validation set, ``max_fail`` epochs in a row without a new
    best validation MSE. Deterministic given ``w0``.
    """
    n_out = T.shape[1]
    X1 = np.hstack([X, np.ones((len(X), 1))])
    w = np.asarray(w0, dtype=np.float64).copy()
    lam = float(weight_decay)
    has_val = X_val is not None and T_val is not None and len(X_val) > 0
    n_res = T.size

    def cost(v: np.ndarray) -> float:
        return 0.5 * _sse(v, X, T, n_hidden, n_out) + 0.5 * lam * float(v @ v)

    result = LMResult(w=w.copy(), mu=mu_init)
    phi = cost(w)
    result.train_mse.append(_sse(w, X, T, n_hidden, n_out) / n_res)
    best_val = np.inf
    if has_val:
        best_val = _sse(w, X_val, T_val, n_hidden, n_out) / T_val.size
        result.val_mse.append(best_val)
    mu = mu_init
    fails = 0
    # fewer residuals than weights: the step is solved in residual space (same step, smaller system)
    in_residual_space = n_res < len(w)
    solver = None
    # a rejected damping value is screened without its factorisation where that is dear (large hidden
    # block) and the last epoch's first value was rejected (the schedule then mostly alternates)
    # (in residual space without weight decay only: with it the right-hand side depends on the damping)
    screen = screen_rejections and ((X1.shape[1] * n_hidden if not in_residual_space else n_res) >= SCREEN_MIN_SIZE
                                    and (lam == 0.0 or not in_residual_space))
    first_rejected = False
    for epoch in range(1, max_epochs + 1):
        if result.train_mse[-1] <= goal_mse:
            result.stop_reason = "goal"
            break
        if in_residual_space:
            system = _ResidualSystem(w, X1, T, n_hidden, n_out)
            g = system.jt(system.E)
        else:
            if solver is None:  # its buffers are kept: fresh ones every epoch cost page faults
                solver = _BlockSolver((X1.shape[1]) * n_hidden, n_out, n_hidden + 1)
            A_hh, A_ho, D, g = _normal_blocks(w, X1, T, n_hidden, n_out)
        g -= lam * w  # descent direction of the decayed cost
        if float(np.linalg.norm(g)) < min_grad:
            result.stop_reason = "min_grad"
            break
        n_screened_before = result.n_screened
        stepped = False
        # the step of the next damping value, factorised ahead to screen this one (see _screen_rejection)
        ahead = None
        if screen and first_rejected and mu * mu_inc <= mu_max:
            try:
                if in_residual_space:
                    system.factor(mu * mu_inc + lam)
                    ahead = (mu * mu_inc, system.factored_step(lam))
                else:
                    solver.factor(A_hh, A_ho, D, mu * mu_inc + lam)
                    ahead = (mu * mu_inc, solver.step(g))
            except np.linalg.LinAlgError:
                ahead = None
            if ahead is None:
                certain = False
            elif in_residual_space:
                certain = _screen_rejection(system, system.E.ravel(), mu + lam, w, phi, X1, T, n_hidden, n_out,
                                            lam, to_step=system.step_of, dual=system.jv_flat)
            else:
                certain = _screen_rejection(solver, g, mu + lam, w, phi, X1, T, n_hidden, n_out, lam)
            if certain:
                result.n_screened += 1
                mu *= mu_inc
        first_trial = True
        while mu <= mu_max:
            # J and J^T J (or J J^T) stay the same for every damping value tried in this epoch
            try:
                if ahead is not None and ahead[0] == mu:
                    step = ahead[1]  # the same factorisation and solve as below at this damping value
                elif in_residual_space:
                    step = system.step(mu + lam, lam)
                else:
                    step = solver.solve(A_hh, A_ho, D, g, mu + lam)
            except np.linalg.LinAlgError:
                mu *= mu_inc
                first_trial = False
                continue
            w_new = w + step
            phi_new = cost(w_new)
            if phi_new < phi:
                w, phi = w_new, phi_new
                mu *= mu_dec
                stepped = True
                break
            mu *= mu_inc
            first_trial = False
        first_rejected = not first_trial or ahead is not None and result.n_screened > n_screened_before
        if not stepped:
            result.stop_reason = "mu_max"
            break
        result.n_epochs = epoch
        result.train_mse.append(_sse(w, X, T, n_hidden, n_out) / n_res)
        if has_val:
            val = _sse(w, X_val, T_val, n_hidden, n_out) / T_val.size
            result.val_mse.append(val)
            if val < best_val:
                best_val, fails = val, 0
                result.w, result.best_epoch = w.copy(), epoch
            else:
                fails += 1
                if fails >= max_fail:
                    result.stop_reason = "validation"
                    break
        else:
            result.w, result.best_epoch = w.copy(), epoch
    else:
        result.stop_reason = "max_epochs"
    if not result.stop_reason:
        result.stop_reason = "max_epochs"
    result.mu = mu
    return result


class LMNetwork:
    """Multi-output one-hidden-layer tanh network with Levenberg-Marquardt training and size selection.

    Batch learner: ``fit(X, Y)`` then ``predict(X)``; ``X`` (n, d) and ``Y`` (n, m) in physical units.
    For each size in ``hidden_sizes`` a network is initialised (Nguyen-Widrow, seeded) and trained on
    the fitting part with early stopping on the held-out part; the size with the lowest validation
    MSE is kept. With ``validation_fraction = 0`` (or fewer than 2 samples) nothing is held out, no
    early stopping happens and the first size is used.

    After fitting: ``n_hidden_``, ``results_`` ({size: LMResult}), ``val_mse_`` ({size: float}, in
    normalised output units), ``fit_time_s_`` and ``size_time_s_`` ({size: seconds}).
    """

    def __init__(self, hidden_sizes: tuple[int, ...] = DEFAULT_HIDDEN_SIZES, validation_fraction: float = 0.2,
                 max_epochs: int = 200, max_fail: int = 6, weight_decay: float = 0.0,
                 output_margin: float = 0.9, mu_init: float = 1e-3, goal_mse: float = 0.0,
                 seed: int | np.random.Generator = 0):
        sizes = tuple(int(h) for h in hidden_sizes)
        if not sizes or min(sizes) < 1:
            raise ValueError(f"LMNetwork: hidden_sizes must be positive integers, got {hidden_sizes!r}")
        if not 0.0 <= float(validation_fraction) < 1.0:
            raise ValueError(f"LMNetwork: validation_fraction must be in [0, 1), got {validation_fraction!r}")
        if not 0.0 < float(output_margin) <= 1.0:
            raise ValueError(f"LMNetwork: output_margin must be in (0, 1], got {output_margin!r}")
        if float(weight_decay) < 0.0:
            raise ValueError("LMNetwork: weight_decay must be >= 0")
        self.hidden_sizes = sizes
        self.validation_fraction = float(validation_fraction)
        self.max_epochs = int(max_epochs)
        self.max_fail = int(max_fail)
        self.weight_decay = float(weight_decay)
        self.output_margin = float(output_margin)
        self.mu_init = float(mu_init)
        self.goal_mse = float(goal_mse)
        self.rng = as_generator(seed)

    def fit(self, X: np.ndarray, Y: np.ndarray) -> "LMNetwork":
        t_start = time.perf_counter()
        X, Y = check_batch_xy(X, Y, "LMNetwork")
        n, m = Y.shape
        if n < 1:
            raise ValueError("LMNetwork: no training samples")
        self.x_scaler_ = MinMaxScaler.fit(X)
        self.y_scaler_ = MinMaxScaler.fit(Y)
        Xn = self.x_scaler_.transform(X)
        Tn = self.output_margin * self.y_scaler_.transform(Y)
        n_val = int(round(self.validation_fraction * n)) if n >= 2 else 0
        n_val = min(max(n_val, 1 if self.validation_fraction > 0 and n >= 2 else 0), n - 1)
        perm = self.rng.permutation(n)
        val_idx, fit_idx = perm[:n_val], perm[n_val:]
        Xv, Tv = (Xn[val_idx], Tn[val_idx]) if n_val else (None, None)
        self.results_: dict[int, LMResult] = {}
        self.val_mse_: dict[int, float] = {}
        self.size_time_s_: dict[int, float] = {}
        for size in self.hidden_sizes:
            t0 = time.perf_counter()
            w0 = nguyen_widrow_init(X.shape[1], size, m, self.rng)
            res = levenberg_marquardt(w0, Xn[fit_idx], Tn[fit_idx], size, Xv, Tv, max_epochs=self.max_epochs,
                                      max_fail=self.max_fail, weight_decay=self.weight_decay,
                                      mu_init=self.mu_init, goal_mse=self.goal_mse)
            self.results_[size] = res
            self.val_mse_[size] = res.val_mse[res.best_epoch] if n_val else res.train_mse[-1]
            self.size_time_s_[size] = time.perf_counter() - t0
            log.debug("LM network nu=%d: %d epochs (%s), val MSE %.3g, %.2f s", size, res.n_epochs,
                      res.stop_reason, self.val_mse_[size], self.size_time_s_[size])
        self.n_hidden_ = (min(self.val_mse_, key=self.val_mse_.get) if n_val else self.hidden_sizes[0])
        self.w_ = self.results_[self.n_hidden_].w.copy()
        self.n_features_, self.n_outputs_ = X.shape[1], m
        self.fit_time_s_ = time.perf_counter() - t_start
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Predictions (n, m) in the physical units of the training targets."""
        if not hasattr(self, "w_"):
            raise ValueError("LMNetwork: predict called before fit")
        X = check_array(X, "X", ndim=2, shape=(None, self.n_features_), owner="LMNetwork.predict")
        _, O = network_forward(self.w_, self.x_scaler_.transform(X), self.n_hidden_, self.n_outputs_)
        return self.y_scaler_.inverse(O / self.output_margin)
