"""The pool of forward models of paper 002: five ESNs, five OESGPs, five RARX models and five LWPRs.

Paper 002, section 3.1: "we instantiate five models for each learning algorithm by using different
initialisation parameters: for example different numbers of internal units in the ESNs, different
length scales for the Gaussian distributions in the OESGPs, different orders for the polynomials of
the RARX models and different weight activation thresholds for new local models to be generated for
LWPR". :func:`default_pool_config` lists those per-member settings (every one can be changed), and
:func:`build_pool` turns them into a :class:`ForwardPool`, the one factory that the forward-model
experiment, its benchmark and the tests share.

Inputs are ``u = [x, m]`` (``n_state`` sensory values then ``n_command`` motor commands), targets the
next ``x``. The paper normalises the sensory data to [0, 1]; the defaults below (input scalings, GP
length scales, LWPR's ``init_D``) assume inputs of that order.

LWPR lives in ``learners.lwpr``; when that module cannot be imported its family is left out with a
warning, and the pool holds the other fifteen models.

The pool computes each family as one batch (:class:`ForwardPool`): one sparse product steps all ten
reservoirs, one product per family gives the readouts, the LWPRs' receptive fields sit in one store.
What the next step needs from the committed states alone is computed when they are committed (in
``learn``, ``advance``, ``reset_state``): the reservoirs' recurrent term ``W s`` and leak term
``(1 - lr) s``, the RARX models' shifted histories, the LWPRs' trusted fields packed for one product;
``predict`` adds the input's part. Its states and learned parameters equal those of the members run
one by one bit for bit, and its predictions equal theirs to round-off (the stacked readouts sum in
another order).

>>> import numpy as np
>>> pool = build_pool(2, 1, families=("esn", "rarx"), seed=0)
>>> pool.names[:2], len(pool)
(['esn-0', 'esn-1'], 10)
>>> pool.predict(np.zeros(3)).shape
(10, 2)
"""

from __future__ import annotations

import operator
import warnings
from typing import Any, Callable, Sequence

import numpy as np
import scipy.sparse

from .base import MAX_ABS_INPUT, OnlineRegressor, check_array
from .esn import ESN, SparseStep
from .oesgp import OESGP
from .rarx import RARX

__all__ = ["FAMILIES", "default_pool_config", "build_pool", "ForwardPool", "lwpr_class", "input_range"]

_WITHIN_MAX = float(MAX_ABS_INPUT)
_TINY = float(np.nextafter(0.0, 1.0))
_F64 = np.dtype(np.float64)

#: the four families, in the order of paper 002's Fig. 9
FAMILIES = ("esn", "oesgp", "rarx", "lwpr")


def default_pool_config() -> dict:
    """Per-member settings of the pool: one list of five values per varied setting, and shared settings.

    * ESN: reservoir sizes 50-200 units (paper 002 varies the number of units without giving it; a 300-unit
      member would cost more than the other four together); the rest reservoirpy's documented defaults
      (``Reservoir``: leak rate 1.0, spectral radius 1.0, input scaling 1.0, recurrent connectivity 0.1,
      bias 0; ``RLS``: ``alpha = 1e-6``, i.e. an initial covariance of 1e6 I, no forgetting); the readout
      ``tanh`` of the linear one (paper 002, Jaeger 2001: :mod:`learners.esn`);
    * OESGP: the settings of the OESGP authors' examples (OTL ``test_oesgp.py``: 100 units, connectivity
      0.1, spectral radius 0.9, input weight 1, no leak (OTL ``leak_rate = 0``, 1.0 in this testbed's
      convention), noise 0.01, novelty threshold 1e-3, capacity 100, kernel amplitude 1), OTL's sparse GP
      update, and RBF length scales 0.5-4 (paper 002 varies the length scale; OTL's examples use 1);
    * RARX: orders ``(na, nb)`` from (1, 1) to (3, 3), no forgetting;
    * LWPR as the library's manual (Klanke, Vijayakumar and Schaal, "LWPR: a scalable method for
      incremental online learning in high dimensions", the library's documentation, sections "How to use
      LWPR" and the parameter list) and Vijayakumar et al. (2005, section 3) set it up: inputs divided by
      their expected range (``norm_in``, given to :func:`build_pool` as ``input_range``: the experiment
      passes the training inputs' range, so the babbled region spans about one unit per input), the
      library's ``init_D = 25`` (fields about 0.2 of that range wide) and ``init_alpha = 50`` for inputs
      of that scale, meta-learning of the metric on (``meta``, ``meta_rate = 250``: the manual's "usually
      results in a better (at least faster) adaptation"), and the five members differing by ``w_gen``
      (paper 002: "different weight activation thresholds for new local models"), 0.1 (the library's
      default) to 0.5: a larger threshold makes fields sooner, so the members hold different fields.
    """
    return {
        "esn_units": [50, 75, 100, 150, 200],
        "esn_leak_rate": 1.0,
        "esn_input_scaling": 1.0,
        "esn_spectral_radius": 1.0,
        "esn_connectivity": 0.1,
        "esn_bias_scaling": 0.0,
        "esn_initial_cov": 1e6,
        "esn_readout": "tanh",
        "oesgp_units": [100, 100, 100, 100, 100],
        "oesgp_length_scale": [0.5, 1.0, 1.5, 2.0, 4.0],
        "oesgp_leak_rate": 1.0,
        "oesgp_capacity": 100,
        "oesgp_noise_var": 0.01,
        "oesgp_eps": 1e-3,
        "oesgp_input_scaling": 1.0,
        "oesgp_update_rule": "otl",
        "rarx_na": [1, 1, 2, 2, 3],
        "rarx_nb": [1, 2, 1, 2, 3],
        "rarx_forgetting": 1.0,
        "lwpr_w_gen": [0.1, 0.2, 0.3, 0.4, 0.5],
        "lwpr_init_D": 25.0,
        "lwpr_init_alpha": 50.0,
        "lwpr_meta": True,
        "lwpr_meta_rate": 250.0,
    }


def lwpr_class() -> type | None:
    """``learners.lwpr.LWPR`` when that module imports, else None."""
    try:
        from .lwpr import LWPR
    except ImportError:
        return None
    return LWPR


def _per_member(config: dict, key: str, n: int) -> list:
    value = config[key]
    values = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value] * n
    if len(values) != n:
        raise ValueError(f"build_pool: {key} has {len(values)} values, expected {n} (one per member)")
    return values


def input_range(sequences: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Each input's range (max - min) over the ``(U, X_next)`` sequences: LWPR's ``norm_in`` (the
    library's manual: "set the input normalization to the expected range of the input data"); an input
    that never varies gets 1 (any scale leaves it constant)."""
    U = np.vstack([np.asarray(u, dtype=float) for u, _ in sequences])
    span = np.ptp(U, axis=0)
    return np.where(span > 0.0, span, 1.0)


def _lwpr(n_in: int, n_out: int, norm_in: np.ndarray | None, **kw) -> OnlineRegressor:
    model = lwpr_class()(n_in, n_out, **kw)
    if norm_in is not None and hasattr(model, "set_normalization"):
        model.set_normalization(norm_in=norm_in)
    return model


def _factories(n_state: int, n_command: int, config: dict, seed: int,
               norm_in: np.ndarray | None = None) -> dict[str, list[Callable[[], OnlineRegressor]]]:
    n_in, n_out = n_state + n_command, n_state
    out: dict[str, list[Callable[[], OnlineRegressor]]] = {}
    n = len(config["esn_units"])
    lr, sc, sr, cn, bs = (_per_member(config, k, n) for k in
                          ("esn_leak_rate", "esn_input_scaling", "esn_spectral_radius", "esn_connectivity",
                           "esn_bias_scaling"))
    cov, ro = _per_member(config, "esn_initial_cov", n), _per_member(config, "esn_readout", n)
    out["esn"] = [
        (lambda i=i: ESN(n_in, n_out, int(config["esn_units"][i]), leak_rate=lr[i], input_scaling=sc[i],
                         spectral_radius=sr[i], connectivity=cn[i], bias_scaling=bs[i], initial_cov=cov[i],
                         readout=ro[i], seed=seed + 101 + i))
        for i in range(n)]
    n = len(config["oesgp_length_scale"])
    units, lr, cap, nv, ep, sc, rule = (_per_member(config, k, n) for k in
                                        ("oesgp_units", "oesgp_leak_rate", "oesgp_capacity", "oesgp_noise_var",
                                         "oesgp_eps", "oesgp_input_scaling", "oesgp_update_rule"))
    out["oesgp"] = [
        (lambda i=i: OESGP(n_in, n_out, int(units[i]), length_scale=config["oesgp_length_scale"][i],
                           leak_rate=lr[i], capacity=cap[i], noise_var=nv[i], eps=ep[i], input_scaling=sc[i],
                           update_rule=rule[i], seed=seed + 201 + i))
        for i in range(n)]
    n = len(config["rarx_na"])
    nb, lam = _per_member(config, "rarx_nb", n), _per_member(config, "rarx_forgetting", n)
    out["rarx"] = [
        (lambda i=i: RARX(n_state, n_command, na=config["rarx_na"][i], nb=nb[i], forgetting=lam[i]))
        for i in range(n)]
    n = len(config["lwpr_w_gen"])
    init_d, init_a, meta, rate = (_per_member(config, k, n) for k in
                                  ("lwpr_init_D", "lwpr_init_alpha", "lwpr_meta", "lwpr_meta_rate"))
    out["lwpr"] = [
        (lambda i=i: _lwpr(n_in, n_out, norm_in, init_D=init_d[i], init_alpha=init_a[i], w_gen=config["lwpr_w_gen"][i],
                           meta=bool(meta[i]), meta_rate=rate[i], seed=seed + 401 + i))
        for i in range(n)]
    return out


def _rls_in_place(W: np.ndarray, P: np.ndarray, D: np.ndarray, y: np.ndarray, lam: float, work: np.ndarray) -> None:
    """``learners.linear_id.rls_update`` for one regressor row ``D`` (1, p), in place on ``W`` and ``P``.

    The same products in the same order as rls_update (so the same numbers), without its new arrays:
    ``work`` is a (p, p) scratch array.
    """
    PDt = P @ D.T
    gain = PDt / (lam * 1.0 + float(D[0] @ PDt[:, 0]))
    W += gain @ (y - D @ W)
    np.matmul(gain, PDt.T, out=work)
    np.subtract(P, work, out=work)
    if lam != 1.0:  # a division by 1 changes nothing
        work /= lam
    np.add(work, work.T, out=P)
    P *= 0.5


def _rows(rows: Sequence[int]) -> slice | list[int]:
    """``rows`` as a slice when they are consecutive (a cheaper assignment), else the list."""
    if rows and list(rows) == list(range(rows[0], rows[0] + len(rows))):
        return slice(rows[0], rows[0] + len(rows))
    return list(rows)


def _pad_index(blocks: Sequence[Sequence[int]], width: int, pad: int) -> np.ndarray:
    """(len(blocks), width) index array: each block's indices, then ``pad``."""
    idx = np.full((len(blocks), width), pad, dtype=np.intp)
    for k, b in enumerate(blocks):
        idx[k, :len(b)] = b
    return idx


class _Refs:
    """The arrays a batch handed to its members as views; ``stale()`` is True once a member holds another one
    (it was updated, reset or restored on its own), and the batch then takes the members' values back."""

    def __init__(self) -> None:
        self.objects: list[Any] = []
        self.names: list[str] = []
        self.values: list[Any] = []

    def keep(self, obj: Any, name: str) -> None:
        """Watch ``obj.name`` as it is now."""
        self.objects.append(obj)
        self.names.append(name)
        self.values.append(getattr(obj, name))

    def set(self, obj: Any, name: str, value: Any) -> None:
        setattr(obj, name, value)
        self.keep(obj, name)

    def extend(self, other: "_Refs") -> None:
        self.objects += other.objects
        self.names += other.names
        self.values += other.values

    def stale(self) -> bool:
        # identity checks in C loops (map), called at every step
        return not all(map(operator.is_, map(getattr, self.objects, self.names), self.values))


class _LWPRUnion:
    """The receptive fields of several LWPR members in one store, each member's ``_store`` a block of views.

    Every member keeps its own rows (its own capacity; unused rows are empty, untrusted fields), so its
    own methods work unchanged on the views. Predictions are one product over the trusted fields, packed
    after every update (:meth:`pack`), and the members' weighted means one ``bincount`` with a group per
    member and output; learning gathers the fields that the sample activates in any member and updates
    them in one ``_update_fields`` call (the update is row by row, with settings the members share), then
    each member adds or prunes its own fields (``LWPR._add_or_prune``). When a member's store grows the
    union is rebuilt.
    """

    def __init__(self, members: Sequence[Any]):
        from . import lwpr

        self._gathered, self._updated, self._min_activation = lwpr._GATHERED, lwpr._UPDATED, lwpr.UPDATE_MIN_ACTIVATION
        self.members = list(members)
        self.n_out = int(self.members[0].n_out)
        self.adopt()

    def adopt(self) -> None:
        ms = self.members
        caps = [int(m._store["out"].shape[0]) for m in ms]
        edges = np.concatenate([[0], np.cumsum(caps)]).astype(int)
        self.offsets = edges[:-1].tolist()
        store = {k: np.concatenate([m._store[k] for m in ms]) for k in ms[0]._store}
        for m, a, c in zip(ms, edges[:-1], caps):
            for value in store.values():
                value[a + m._n_rf:a + c] = 0  # rows past _n_rf hold nothing the member reads; empty fields
        self.store = store
        self.refs = _Refs()
        M = len(ms)
        self.mean_x = np.stack([m.mean_x for m in ms])
        self.var_x = np.stack([m.var_x for m in ms])
        for i, (m, a, c) in enumerate(zip(ms, edges[:-1], caps)):
            self.refs.set(m, "_store", {k: v[a:a + c] for k, v in store.items()})
            self.refs.set(m, "mean_x", self.mean_x[i])
            self.refs.set(m, "var_x", self.var_x[i])
            self.refs.keep(m, "norm_in")
            self.refs.keep(m, "norm_out")
        self.member_of_row = np.repeat(np.arange(M), caps)
        self.local_row = np.concatenate([np.arange(c) for c in caps])
        self.group_offset = self.member_of_row * self.n_out
        self.norm_in = ms[0].norm_in
        self.norm_out = np.stack([m.norm_out for m in ms])
        self.unit_in, self.unit_out = bool(np.all(self.norm_in == 1.0)), bool(np.all(self.norm_out == 1.0))
        self.cutoff = float(ms[0].cutoff)
        self.w_gen = np.repeat([float(m.w_gen) for m in ms], self.n_out)
        self.w_prune = np.repeat([float(m.w_prune) for m in ms], self.n_out)
        N = int(ms[0].n_in)
        self._features = np.zeros(2 * N + 1)  # [x^2, x, 1]
        self._features[2 * N] = 1.0
        self.pack()

    def pack(self) -> None:
        """The trusted fields as one array, for ``predict``: ``q = D.x^2 - 2 Dc.x + cDc`` and
        ``y_k = slope.x + icpt`` of all of them are one product with the features ``[x^2, x, 1]``.

        Only trusted fields weigh in a prediction (the others' weight is multiplied by 0, and a group's
        sum is the same without its zero terms), so the array holds those alone, in storage order: row
        ``k`` is field ``k``'s ``[D, -2 Dc, cDc]`` times -0.5 (the exponent ``-q / 2``; a power of two
        scales every product and sum exactly) and row ``K + k`` its ``[0, slope, icpt]``. Built after every
        update (``learn``) and whenever the store is adopted; a member's own ``learn_one`` makes the pool
        adopt it again.
        """
        st = self.store
        rows = np.flatnonzero(st["trust"])
        K, N = len(rows), st["D"].shape[1]
        packed = np.zeros((2 * K, 2 * N + 1))
        np.multiply(st["D"][rows], -0.5, out=packed[:K, :N])
        packed[:K, N:2 * N] = st["Dc"][rows]
        np.multiply(st["cDc"][rows], -0.5, out=packed[:K, 2 * N])
        packed[K:, N:2 * N] = st["slope"][rows]
        packed[K:, 2 * N] = st["icpt"][rows]
        self._packed = packed
        group = st["out"][rows] + self.group_offset[rows]
        # one bincount gives the weights' sums (bins 0..n-1) and the weighted outputs' (n..2n-1)
        self._packed_group = np.concatenate([group, group + len(self.members) * self.n_out])
        self._n_trusted = K

    @staticmethod
    def compatible(members: Sequence[Any]) -> bool:
        """Members that one union can serve: same sizes, update settings, input scales and cutoff."""
        keys = ("n_in", "n_out", "_R", "penalty", "init_lambda", "final_lambda", "tau_lambda", "cutoff", "meta",
                "meta_rate")
        m0 = members[0]
        if not all(hasattr(m, k) for m in members for k in keys + ("_store", "_n_rf", "norm_in", "norm_out")):
            return False
        return all(all(getattr(m, k) == getattr(m0, k) for k in keys) and np.array_equal(m.norm_in, m0.norm_in)
                   for m in members)

    def predict(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(n_members, n_out): ``LWPR._predict_normalised`` of every member at once (into ``out`` if given,
        a contiguous array of that shape).

        ``q`` and ``y_k`` of every trusted field come from one product of the packed fields (:meth:`pack`)
        with the features, so they differ from a member's own at round-off; the weighted means sum each
        member's fields in its own order, as its ``bincount`` does.
        """
        xn = u if self.unit_in else u / self.norm_in  # a division by 1 changes nothing
        f = self._features
        N = xn.shape[0]
        np.multiply(xn, xn, out=f[:N])
        f[N:2 * N] = xn
        K = self._n_trusted
        M, n = len(self.members), len(self.members) * self.n_out
        mean = np.empty((M, self.n_out)) if out is None else out
        if K == 0:  # no trusted field yet: every member predicts zeros, as LWPR does
            mean[:] = 0.0
            return mean
        r = self._packed @ f  # [-q / 2 (K), y_k (K)]
        w = r[:K]
        np.minimum(w, 0.0, out=w)  # -max(q, 0) / 2
        np.exp(w, out=w)
        if self.cutoff > 0.0:
            w *= w > self.cutoff
        r[K:] *= w
        sums = np.bincount(self._packed_group, r, minlength=2 * n)
        # a weight sum of 0 has only zero terms beside it (weights are >= 0): the smallest positive
        # double as its divisor leaves the mean 0, as LWPR's own where=den > 0 does, and changes no other
        np.maximum(sums[:n], _TINY, out=sums[:n])
        np.divide(sums[n:], sums[:n], out=mean.reshape(n))
        if not self.unit_out:
            mean *= self.norm_out
        return mean

    def _to_add_or_prune(self, w_all: np.ndarray, n_rf: np.ndarray) -> np.ndarray:
        """The members for which ``LWPR._add_or_prune`` has something to do, from all activations at once.

        A member acts on an output with no field, with no activation above its ``w_gen`` (a new field),
        or with a second largest activation above its ``w_prune`` (pruning); the others are left as
        they are, so calling it only for the members found here changes nothing.
        """
        valid = np.flatnonzero(self.local_row < n_rf[self.member_of_row])
        M, n_out = len(self.members), self.n_out
        group = self.store["out"][valid] + self.group_offset[valid]
        w = w_all[valid]
        order = np.lexsort((w, group))  # by group, then by activation: a group's last entry is its maximum
        count = np.bincount(group, minlength=M * n_out)
        last = np.cumsum(count) - 1
        has = count > 0
        w_max = np.full(M * n_out, -1.0)
        w_max[has] = w[order[last[has]]]
        two = count > 1
        w_sec = np.full(M * n_out, -1.0)
        w_sec[two] = w[order[last[two] - 1]]
        act = (~has) | (w_max <= self.w_gen) | (two & (w_sec > self.w_prune))
        return np.flatnonzero(act.reshape(M, n_out).any(axis=1))

    def learn(self, u: np.ndarray, y: np.ndarray) -> None:
        """``LWPR.learn_one`` of every member on the validated sample ``(u, y)``."""
        ms = self.members
        n_data = np.array([m.n_data for m in ms]) + 1
        for m, n in zip(ms, n_data.tolist()):
            m.n_data = n
        # Welford's update, in place on the members' views (LWPR._count_sample)
        mean_old = self.mean_x.copy()
        self.mean_x += (u - mean_old) / n_data[:, None]
        self.var_x += ((u - mean_old) * (u - self.mean_x) - self.var_x) / n_data[:, None]
        xn = u / self.norm_in
        yn = y / self.norm_out
        st = self.store
        n_rf = np.array([m._n_rf for m in ms])
        dx = xn - st["c"]
        w_all = np.exp(-0.5 * np.einsum("kd,kd->k", st["D"], dx * dx))
        act = np.flatnonzero((self.local_row < n_rf[self.member_of_row]) & (w_all > self._min_activation))
        if act.size:
            g = {key: np.take(st[key], act, axis=0) for key in self._gathered}  # take: half of [act]'s time
            ms[0]._update_fields(g, xn, yn[self.member_of_row[act], g["out"]], w_all[act], dx[act])
            for key in self._updated:
                st[key][act] = g[key]
        for i in self._to_add_or_prune(w_all, n_rf).tolist():
            a, k = self.offsets[i], int(n_rf[i])
            ms[i]._add_or_prune(xn, yn[i], w_all[a:a + k])
        if self.refs.stale():  # a member outgrew its rows
            self.adopt()
        else:
            self.pack()


class ForwardPool:
    """The members of the pool with their names and families; inputs are validated once per call.

    ``predict(u)`` returns one row per member (members compute their next internal state, as
    ``predict_one`` does), ``learn(u, y)`` has every member learn the sample, ``advance(u)`` moves the
    stateful members on without learning, ``reset_state()`` starts a new independent sequence.
    ``family_slices`` gives each family's rows.

    Each family is computed as one batch (members of exactly the classes ESN, OESGP, RARX, LWPR; any
    other member is called one by one):

    * ESNs and OESGPs: one sparse step for all their reservoirs (the reservoirs are fixed;
      ``learners.esn.Reservoir.step_matrix``), the members' states read-only views of one vector. Its
      recurrent columns are summed when a state is committed (``W s``, with ``(1 - lr) s``) and its
      input columns in ``predict`` (``W_in u``), carrying on from those partial sums: the same terms in
      the same order as the member's own product (``learners.esn.SparseStep.split_columns``);
    * ESN readouts and RARX parameters: zero-padded stacks (the members' ``W_out`` and ``theta`` are
      views into them), one product for each family's five predictions; the recursive least-squares
      updates run member by member in place (:func:`_rls_in_place`, the member's own arithmetic). The
      RARX regressors sit in one padded array whose history entries are shifted in at commit;
      ``predict`` writes the input's entries;
    * OESGP: the GPs' bases and weights in zero-padded stacks, one kernel product for the five means;
      the updates (each GP's own Csato-Opper step, whose basis can grow or shrink) run member by member;
    * LWPR: :class:`_LWPRUnion`.

    ``predict`` keeps what ``learn`` needs (next states, regressors), so predict-then-learn advances every
    state once. States and learned parameters are those of the members run one by one, bit for bit (the
    stacked reservoir product sums each row in the member's own order); the predictions agree to
    round-off (the stacked readout products sum in another order). A member changed on its own (its own
    ``learn_one``, ``reset_state``) holds new arrays, and the pool takes them back before its next step
    (one identity check over every array it handed out); the states it hands out are read-only, since
    the terms computed at commit follow them.
    """

    def __init__(self, members: Sequence[OnlineRegressor], names: Sequence[str], families: Sequence[str]):
        if not members:
            raise ValueError("ForwardPool: no members (every family was left out?)")
        self.members = list(members)
        self.names = list(names)
        self.families = list(families)
        self.n_features = int(self.members[0].n_features)
        self.n_outputs = int(self.members[0].n_outputs)
        self._preds = np.empty((len(self.members), self.n_outputs))
        self._u_shape = (self.n_features,)
        kinds = [type(m) for m in self.members]
        self._esn_rows = [i for i, k in enumerate(kinds) if k is ESN]
        tanh_rows = [i for i in self._esn_rows if self.members[i].readout == "tanh"]
        self._esn_tanh = _rows(tanh_rows) if tanh_rows else None
        self._gp_rows = [i for i, k in enumerate(kinds) if k is OESGP]
        self._res_rows = [i for i, k in enumerate(kinds) if k is ESN or k is OESGP]
        self._arx_rows = [i for i, k in enumerate(kinds) if k is RARX and self.members[i].n_features == self.n_features]
        cls = lwpr_class()
        lw = [i for i, k in enumerate(kinds) if cls is not None and k is cls]
        self._lwpr_members = lw if lw and _LWPRUnion.compatible([self.members[i] for i in lw]) else []
        batched = set(self._res_rows) | set(self._arx_rows) | set(self._lwpr_members)
        self._one_by_one = [i for i in range(len(self.members)) if i not in batched]
        self._out_rows = {f: _rows(r) for f, r in (("esn", self._esn_rows), ("gp", self._gp_rows),
                                                   ("arx", self._arx_rows), ("lwpr", self._lwpr_members))}
        self._fast_predict = {i: getattr(self.members[i], "_predict_checked", self.members[i].predict_one)
                              for i in self._one_by_one}
        self._fast_learn = {i: getattr(self.members[i], "_learn_checked", self.members[i].learn_one)
                            for i in self._one_by_one}
        self._lwpr = _LWPRUnion([self.members[i] for i in self._lwpr_members]) if self._lwpr_members else None
        # each family's rows of the predictions as a (rows, 1, n_outputs) view, for a product's ``out``
        self._out_view = {f: self._preds[r][:, None, :] if isinstance(r, slice) else None
                          for f, r in self._out_rows.items()}
        self._build_reservoirs()
        self._build_arx()
        self._rewatch()
        self._pending_u: np.ndarray | None = None

    # -- construction: the stacks, and the members' arrays as views of them -----------------------
    def _build_reservoirs(self) -> None:
        """One block-diagonal sparse step for every ESN and OESGP reservoir; the readout stacks."""
        rows = self._res_rows
        self._res_refs = _Refs()
        if not rows:
            return
        reservoirs = [self.members[i].reservoir for i in rows]
        sizes = [r.n_units for r in reservoirs]
        edges = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        n = int(edges[-1])
        self._res_slice = {i: slice(int(a), int(b)) for i, a, b in zip(rows, edges[:-1], edges[1:])}
        # [W_1 .. W_M (block diagonal)  W_in (stacked)]: every row holds its reservoir's Reservoir.step_matrix
        # row, in the same column order, so the product with [s; u] is each member's own step exactly
        parts = []
        for a, k, r in zip(edges[:-1], sizes, reservoirs):
            A = r.step_matrix.tocoo()
            cols = np.where(A.col < k, A.col + a, n + A.col - k)
            parts.append((A.data, A.row + a, cols))
        data, r_idx, c_idx = (np.concatenate(x) for x in zip(*parts))
        self._res_step = SparseStep(scipy.sparse.csr_matrix((data, (r_idx, c_idx)), shape=(n, n + self.n_features)))
        # the recurrent part W s once s is committed, the input part W_in u added in predict: the same
        # terms summed in the same order (SparseStep.split_columns), or the whole product where that fails
        split = self._res_step.split_columns(n)
        self._res_rec_step, self._res_in_step = split if split is not None else (None, None)
        self._b_all = np.concatenate([r.b for r in reservoirs])
        self._lr_all = np.concatenate([np.full(k, r.leak_rate) for k, r in zip(sizes, reservoirs)])
        self._keep_all = 1.0 - self._lr_all
        self._res_state = np.zeros(n)
        self._res_keep_s = np.zeros(n)
        # the extended next state [s_next, 1, 0], written by each step: gathers give the padded regressors
        # [s; 1; 0...], and its first n entries are the next state that a commit takes; after a commit they
        # hold the recurrent term W s, on which the next step adds W_in u
        self._res_ext = np.zeros(n + 2)
        self._res_ext[n] = 1.0
        self._res_next = self._res_ext[:n]
        self._rec_ready = False
        one, zero = n, n + 1
        self._esn_p = max([self.members[i].reservoir.n_units + 1 for i in self._esn_rows], default=0)
        self._esn_phi_idx = _pad_index([list(range(self._res_slice[i].start, self._res_slice[i].stop)) + [one]
                                        for i in self._esn_rows], self._esn_p, zero)
        self._gp_d = max([self.members[i].reservoir.n_units for i in self._gp_rows], default=0)
        self._gp_s_idx = _pad_index([list(range(self._res_slice[i].start, self._res_slice[i].stop))
                                     for i in self._gp_rows], self._gp_d, zero)
        # the GPs' states and kernels in arrays that stay (with views in the shapes the products take)
        # GP reservoirs of one size side by side: their states are a fixed reshaped view of ext, no gather
        gp_sl = _rows(list(self._gp_s_idx.ravel()))
        self._gp_s_slice = gp_sl if isinstance(gp_sl, slice) else None
        M = len(self._gp_rows)
        self._gp_S = np.zeros((M, self._gp_d)) if self._gp_s_slice is None else self._res_ext[gp_sl].reshape(M, -1)
        self._gp_S3 = self._gp_S[:, :, None]
        gps = [self.members[i].gp for i in self._gp_rows]
        self._gp_cap = max([gp.capacity for gp in gps], default=0)
        self._gp_factor = np.array([-0.5 / (gp.length_scale * gp.length_scale) for gp in gps])[:, None]
        signal = np.array([gp.signal_var for gp in gps])[:, None]
        self._gp_signal = None if np.all(signal == 1.0) else signal  # a product with 1 changes nothing
        self._gp_d2 = np.zeros((M, self._gp_cap))
        self._gp_d2_3, self._gp_k3 = self._gp_d2[:, :, None], self._gp_d2[:, None, :]
        self._gp_ss = np.zeros(M)
        self._gp_ss2 = self._gp_ss[:, None]
        self._adopt_reservoirs()

    def _adopt_reservoirs(self) -> None:
        refs = self._res_refs = _Refs()
        for i in self._res_rows:
            self._res_state[self._res_slice[i]] = self.members[i].state
            view = self._res_state[self._res_slice[i]]
            # read-only: the recurrent term is computed from the committed state, which only a commit or a
            # member's own method (assigning a new array, which the pool takes back) may change
            view.flags.writeable = False
            refs.set(self.members[i], "state", view)
        self._refresh_recurrent()
        M, p, o = len(self._esn_rows), self._esn_p, self.n_outputs
        self._esn_W = np.zeros((M, p, o))
        self._esn_work = []
        for k, i in enumerate(self._esn_rows):
            m = self.members[i]
            q = m.W_out.shape[0]
            self._esn_W[k, :q] = m.W_out
            refs.set(m, "W_out", self._esn_W[k, :q])
            refs.set(m, "cov", np.array(m.cov))  # updated in place from now on
            self._esn_work.append(np.empty_like(m.cov))
        M, c, d = len(self._gp_rows), self._gp_cap, self._gp_d
        self._gp_B2 = np.zeros((M, c, d))
        self._gp_bsq = np.zeros((M, c))
        self._gp_alpha = np.zeros((M, c, o))
        self._gp_seen: list = [None] * M
        self._sync_gps()

    def _refresh_recurrent(self) -> None:
        """The parts of the next reservoir step that the committed state fixes: ``W s`` and ``(1 - lr) s``.

        ``W s`` goes where the next step writes its pre-activations, so the step adds ``W_in u`` to it
        in place; a second step before the next commit computes it again.
        """
        s = self._res_state
        if self._res_rec_step is not None:
            self._res_next[:] = 0.0
            self._res_rec_step.accumulate(s, self._res_next)
            self._rec_ready = True
        np.multiply(self._keep_all, s, out=self._res_keep_s)

    def _sync_gps(self) -> None:
        """Copy each GP's basis and weights into the padded stacks where they changed (every update does)."""
        for k, i in enumerate(self._gp_rows):
            gp = self.members[i].gp
            seen = self._gp_seen[k]
            if seen is not None and seen[0] is gp.alpha and seen[1] is gp.basis:
                continue
            n, d = gp.basis.shape
            if seen is None or seen[1] is not gp.basis:
                np.multiply(gp.basis, -2.0, out=self._gp_B2[k, :n, :d])
                self._gp_B2[k, n:] = 0.0
                self._gp_bsq[k, :n] = gp.basis_sq_norm
                self._gp_bsq[k, n:] = 0.0
            self._gp_alpha[k, :n] = gp.alpha
            self._gp_alpha[k, n:] = 0.0  # padding rows weigh nothing in the mean
            self._gp_seen[k] = (gp.alpha, gp.basis)

    def _build_arx(self) -> None:
        """RARX histories as views of one vector, regressors in one zero-padded array, parameters zero-padded."""
        rows = self._arx_rows
        self._arx_refs = _Refs()
        if not rows:
            return
        ms = [self.members[i] for i in rows]
        sizes = [len(m.state) for m in ms]
        edges = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        n = int(edges[-1])
        self._arx_slice = {i: slice(int(a), int(b)) for i, a, b in zip(rows, edges[:-1], edges[1:])}
        self._arx_p = p = max(sizes) + 1
        # the padded regressors [psi_k, 1, 0...] of every member, row k; RARX._next says where each entry of
        # the next psi comes from: the committed history (written at commit) or the input (in predict)
        phi = np.zeros((len(ms), p))
        hist_dst, hist_src, u_dst, u_src, state_pos = [], [], [], [], []
        for k, (m, a, L) in enumerate(zip(ms, edges[:-1], sizes)):
            nx, nm, ax = m.n_state, m.n_command, m.na * m.n_state
            phi[k, L] = 1.0
            base = k * p
            u_dst += [base + j for j in range(nx)] + [base + ax + j for j in range(nm)]
            u_src += list(range(nx)) + [nx + j for j in range(nm)]
            hist_dst += [base + nx + j for j in range(ax - nx)] + [base + ax + nm + j for j in range(L - nm - ax)]
            hist_src += [a + j for j in range(ax - nx)] + [a + ax + j for j in range(L - nm - ax)]
            state_pos += [base + j for j in range(L)]
        self._arx_phi = phi
        self._arx_phi_flat = phi.reshape(-1)
        self._arx_phi3 = phi[:, None, :]
        self._arx_hist_dst, self._arx_hist_src = np.array(hist_dst, np.intp), np.array(hist_src, np.intp)
        self._arx_u_dst, self._arx_u_src = np.array(u_dst, np.intp), np.array(u_src, np.intp)
        self._arx_state_pos = np.array(state_pos, np.intp)
        self._arx_state = np.zeros(n)
        self._adopt_arx()

    def _adopt_arx(self) -> None:
        refs = self._arx_refs = _Refs()
        M, p, o = len(self._arx_rows), self._arx_p, self.n_outputs
        self._arx_W = np.zeros((M, p, o))
        self._arx_work = []
        for k, i in enumerate(self._arx_rows):
            m = self.members[i]
            self._arx_state[self._arx_slice[i]] = m.state
            view = self._arx_state[self._arx_slice[i]]
            view.flags.writeable = False  # the next regressors are prepared from it at commit
            refs.set(m, "state", view)
            q = m.theta.shape[0]
            self._arx_W[k, :q] = m.theta
            refs.set(m, "theta", self._arx_W[k, :q])
            refs.set(m, "cov", np.array(m.cov))  # updated in place from now on
            self._arx_work.append(np.empty_like(m.cov))
        self._refresh_history()

    def _refresh_history(self) -> None:
        """The entries of the next regressors that the committed histories fix (the shifted past)."""
        self._arx_phi_flat[self._arx_hist_dst] = self._arx_state[self._arx_hist_src]

    def _rewatch(self) -> None:
        """One watch over every array the batches handed out and every GP's basis and weights."""
        watch = self._watch = _Refs()
        for refs in (self._res_refs, self._arx_refs, self._lwpr.refs if self._lwpr is not None else None):
            if refs is not None:
                watch.extend(refs)
        self._watch_gp_at = len(watch.values)
        for i in self._gp_rows:
            watch.keep(self.members[i].gp, "alpha")
            watch.keep(self.members[i].gp, "basis")

    def _take_back(self) -> None:
        """Take back the arrays of members that were changed on their own since the pool's last step."""
        if not self._watch.stale():
            return
        if self._res_rows:
            if self._res_refs.stale():
                self._adopt_reservoirs()
            self._sync_gps()
        if self._arx_rows and self._arx_refs.stale():
            self._adopt_arx()
        if self._lwpr is not None and self._lwpr.refs.stale():
            self._lwpr.adopt()
        self._rewatch()

    def _watch_gps(self) -> None:
        """After the pool's own GP updates (new weights, maybe a new basis): watch the new arrays."""
        at = self._watch_gp_at
        self._watch.values[at:] = [a for i in self._gp_rows for a in (self.members[i].gp.alpha,
                                                                         self.members[i].gp.basis)]

    def __len__(self) -> int:
        return len(self.members)

    @property
    def family_slices(self) -> dict[str, np.ndarray]:
        fams = np.array(self.families)
        return {f: np.flatnonzero(fams == f) for f in dict.fromkeys(self.families)}

    def _check_vector(self, v: Any, name: str, n: int) -> np.ndarray:
        """``check_array(v, name, ndim=1, shape=(n,))``: a finite float copy within ``MAX_ABS_INPUT``.

        One comparison per value covers NaN, inf and the magnitude of a well-formed input (a NaN
        compares false); anything else goes to ``check_array`` for its error message.
        """
        if type(v) is np.ndarray and v.dtype is _F64 and v.shape == (n,):
            arr = v.copy()
            if all(map(_WITHIN_MAX.__ge__, map(abs, arr.tolist()))):
                return arr
        return check_array(v, name, ndim=1, shape=(n,), owner="ForwardPool")

    def _check_u(self, u: Any) -> np.ndarray:
        return self._check_vector(u, "u", self.n_features)

    # -- the batched step ------------------------------------------------------------------------
    def _step(self, u: np.ndarray) -> None:
        """Next states and every member's prediction for the validated ``u``, kept for ``learn``/``advance``.

        The parts that do not depend on ``u`` were computed when the states were committed
        (:meth:`_refresh_recurrent`, :meth:`_refresh_history`, ``_LWPRUnion.pack``).
        """
        out = self._preds
        if self._res_rows:
            ext = self._res_ext
            nxt = self._res_next  # ext's first n entries
            if self._res_in_step is not None:
                if not self._rec_ready:  # a step since the last commit used it up
                    nxt[:] = 0.0
                    self._res_rec_step.accumulate(self._res_state, nxt)
                self._rec_ready = False
                self._res_in_step.accumulate(u, nxt)  # W s + W_in u, summed as the member sums it
            else:
                nxt[:] = self._res_step(np.concatenate([self._res_state, u]))
            nxt += self._b_all
            np.tanh(nxt, out=nxt)
            nxt *= self._lr_all
            nxt += self._res_keep_s  # (1 - lr) s + lr tanh(...), the member's sum (a sum commutes exactly)
            if self._esn_rows:
                self._esn_phi = phi = ext[self._esn_phi_idx]  # a gather: faster than one into a kept array
                view = self._out_view["esn"]
                if view is not None:
                    np.matmul(phi[:, None, :], self._esn_W, out=view)
                else:
                    out[self._out_rows["esn"]] = np.matmul(phi[:, None, :], self._esn_W)[:, 0, :]
                if self._esn_tanh is not None:  # the tanh readouts (ESN._readout)
                    if isinstance(self._esn_tanh, slice):
                        np.tanh(out[self._esn_tanh], out=out[self._esn_tanh])
                    else:
                        out[self._esn_tanh] = np.tanh(out[self._esn_tanh])
            if self._gp_rows:
                if self._gp_s_slice is None:
                    self._gp_S[:] = ext[self._gp_s_idx]
                # SparseOnlineGP._k: |b|^2 - 2 b.s + |s|^2 (the stack holds -2 b: a power of two scales exactly)
                d2 = self._gp_d2
                np.matmul(self._gp_B2, self._gp_S3, out=self._gp_d2_3)
                d2 += self._gp_bsq
                np.vecdot(self._gp_S, self._gp_S, out=self._gp_ss)
                d2 += self._gp_ss2
                np.maximum(d2, 0.0, out=d2)
                d2 *= self._gp_factor
                np.exp(d2, out=d2)
                if self._gp_signal is not None:
                    d2 *= self._gp_signal
                view = self._out_view["gp"]
                if view is not None:
                    np.matmul(self._gp_k3, self._gp_alpha, out=view)
                else:
                    out[self._out_rows["gp"]] = np.matmul(self._gp_k3, self._gp_alpha)[:, 0, :]
        if self._arx_rows:
            self._arx_phi_flat[self._arx_u_dst] = u[self._arx_u_src]
            view = self._out_view["arx"]
            if view is not None:
                np.matmul(self._arx_phi3, self._arx_W, out=view)
            else:
                out[self._out_rows["arx"]] = np.matmul(self._arx_phi3, self._arx_W)[:, 0, :]
        if self._lwpr is not None:
            rows = self._out_rows["lwpr"]
            if isinstance(rows, slice):
                self._lwpr.predict(u, out[rows])
            else:
                out[rows] = self._lwpr.predict(u)
        for i in self._one_by_one:
            out[i] = self._fast_predict[i](u)
        self._pending_u = u

    def _ensure_step(self, u: np.ndarray) -> None:
        if self._pending_u is None or not np.array_equal(self._pending_u, u):
            self._take_back()
            self._step(u)

    def _commit(self) -> None:
        """Make the next states the committed ones (the members' ``state`` views follow), and prepare the
        next step's parts that they fix."""
        if self._res_rows:
            self._res_state[:] = self._res_next
            self._refresh_recurrent()
        if self._arx_rows:
            self._arx_state[:] = self._arx_phi_flat[self._arx_state_pos]
            self._refresh_history()
        for i in self._res_rows + self._arx_rows:
            self.members[i]._pending_u = self.members[i]._pending_state = None
        self._pending_u = None

    def predict(self, u: Any) -> np.ndarray:
        """Every member's prediction for input ``u``: (n_members, n_outputs), a fresh array."""
        # _check_u's and _take_back's common cases written out: the fewer calls, the faster a step that
        # follows a learning step, which leaves the caches cold
        if type(u) is np.ndarray and u.dtype is _F64 and u.shape == self._u_shape:
            u = u.copy()
            if not all(map(_WITHIN_MAX.__ge__, map(abs, u.tolist()))):
                u = self._check_u(u)  # raises the error that names the bad value
        else:
            u = self._check_u(u)
        if not all(map(operator.is_, map(getattr, self._watch.objects, self._watch.names), self._watch.values)):
            self._take_back()
        self._step(u)
        return self._preds.copy()

    def learn(self, u: Any, y: Any) -> None:
        u = self._check_u(u)
        y = self._check_vector(y, "y", self.n_outputs)
        self._ensure_step(u)
        # the readouts' recursive least squares member by member, each in its own size: the same products
        # as the member's own step, so the same numbers (a zero-padded batch sums in another order, which
        # RLS's ill-conditioned covariance (P0 = 1e3 to 1e4 I) turns into differences of some 1e-12
        # relative), and for the ESNs' covariances (51 to 201 rows) padding would cost 2.5 times the work
        y_row = y[None, :]
        y_tanh = None  # arctanh of the clipped target, the tanh readouts' least-squares target (ESN.target)
        for k, i in enumerate(self._esn_rows):
            m = self.members[i]
            if m.readout == "linear":
                target = y_row
            else:
                if y_tanh is None:
                    y_tanh = m.target(y)[None, :]
                target = y_tanh
            _rls_in_place(m.W_out, m.cov, self._esn_phi[k:k + 1, :m.W_out.shape[0]], target, m.forgetting,
                          self._esn_work[k])
        for k, i in enumerate(self._arx_rows):
            m = self.members[i]
            _rls_in_place(m.theta, m.cov, self._arx_phi[k:k + 1, :m.theta.shape[0]], y_row, m.forgetting,
                          self._arx_work[k])
        for k, i in enumerate(self._gp_rows):
            gp = self.members[i].gp
            n, d = gp.basis.shape
            gp._update(self._gp_S[k, :d], y)
            gp.n_seen += 1
        if self._lwpr is not None:
            self._lwpr.learn(u, y)  # a store that grew is adopted anew: the next step's watch takes it back
        for i in self._one_by_one:
            self._fast_learn[i](u, y)
        for i in self._res_rows + self._arx_rows:
            self.members[i].n_seen += 1
        self._commit()
        if self._gp_rows:
            self._sync_gps()
            self._watch_gps()

    def advance(self, u: Any) -> None:
        u = self._check_u(u)
        self._ensure_step(u)
        self._commit()
        for i in self._one_by_one:
            m = self.members[i]
            if hasattr(m, "_advance_checked"):
                m._advance_checked(u)

    def reset_state(self) -> None:
        self._take_back()
        if self._res_rows:
            self._res_state[:] = 0.0
            self._refresh_recurrent()
        if self._arx_rows:
            self._arx_state[:] = 0.0
            self._refresh_history()
        self._pending_u = None
        for i in self._res_rows + self._arx_rows:
            self.members[i]._pending_u = self.members[i]._pending_state = None
        for i in self._one_by_one:
            m = self.members[i]
            if hasattr(m, "reset_state"):
                m.reset_state()


def build_pool(n_state: int, n_command: int, config: dict | None = None, *, families: Sequence[str] = FAMILIES,
               seed: int = 0, input_range: Any = None) -> ForwardPool:
    """The pool of ``families`` (default all four, five members each) for ``u = [x (n_state), m (n_command)]``.

    ``config`` overrides :func:`default_pool_config` key by key. ``input_range``: each input's expected
    range (:func:`input_range` of the training data), the LWPRs' ``norm_in``; None leaves their inputs
    undivided (the library's default). Members are named ``<family>-<i>``.
    LWPR is left out with a ``UserWarning`` when ``learners.lwpr`` does not import.
    """
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        raise ValueError(f"build_pool: unknown famil{'ies' if len(unknown) > 1 else 'y'} {unknown}; "
                         f"valid: {', '.join(FAMILIES)}")
    cfg = default_pool_config()
    if config:
        bad = [k for k in config if k not in cfg]
        if bad:
            raise ValueError(f"build_pool: unknown setting(s) {bad}; valid: {', '.join(cfg)}")
        cfg.update(config)
    norm_in = None
    if input_range is not None:
        norm_in = check_array(input_range, "input_range", ndim=1, shape=(int(n_state) + int(n_command),),
                              owner="build_pool")
        if np.any(norm_in <= 0.0):
            raise ValueError(f"build_pool: input_range must be positive, got {norm_in.tolist()}")
    factories = _factories(int(n_state), int(n_command), cfg, int(seed), norm_in)
    members, names, fams = [], [], []
    for family in families:
        if family == "lwpr" and lwpr_class() is None:
            warnings.warn("build_pool: learners.lwpr is not importable; the pool is built without the LWPR family",
                          UserWarning, stacklevel=2)
            continue
        for i, make in enumerate(factories[family]):
            members.append(make())
            names.append(f"{family}-{i}")
            fams.append(family)
    return ForwardPool(members, names, fams)
