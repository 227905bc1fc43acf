"""The implicit operator of the linearly implicit stepper: A = I - h M_c (J + contact), factored.

M_c is the regularized mobility, slip included, kept only within clusters: blocks of
``block`` consecutive nodes of one rod, merged with the blocks of other rods that come within
``reach`` x eps of them (:func:`clusters`); J is the Jacobian of the rods' elastic loads
(block-tridiagonal along each rod), and the contact pairs add their normal stiffness.  The
stiff modes of a rod are a few blobs long (NUMERICS.md, "Taking large steps"), so M_c J holds
them, whereas a band of M (indefinite) is worse than explicit; near another flagellum a
rod's stiff modes move that flagellum's points almost as much as its own, which is why close
blocks of different rods share a cluster.  Principal submatrices of a positive definite
matrix are positive definite, so M_c is too.

:class:`ClusterOperator` keeps one factorization (cluster by cluster, :class:`ClusterLU`)
for many substeps, turned with each node's triad in between (co-rotation), and takes the
contacts by low-rank (Woodbury) terms on it (:class:`ContactBasis`), along their lab-frame
lines of centres, so that it does not go stale in a bundle either.  Motor nodes' rows are
the identity: their increment is prescribed.  Which substeps it serves and when it is
refactored is the step controller's business (:mod:`flagsim.dynamics.implicit`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.settings import check
from flagsim.kernels.contact import close_pairs
from flagsim.kernels.implicit import (
    cluster_blocks,
    cluster_correct,
    cluster_solve,
    contact_columns,
    term_products,
)
from flagsim.kernels.rod import corotate
from flagsim.model.scene import Scene


def node_blocks(scene: Scene, block: int) -> tuple[np.ndarray, np.ndarray]:
    """First node and size of each block of at most ``block`` nodes within one flagellum."""
    starts, sizes = [], []
    for f in range(scene.n_flagella):
        lo, hi = int(scene.offsets[f]), int(scene.offsets[f + 1])
        for s in range(lo, hi, block):
            starts.append(s)
            sizes.append(min(block, hi - s))
    return np.array(starts, dtype=np.int64), np.array(sizes, dtype=np.int64)


def clusters(
    scene: Scene, X: np.ndarray, block: int, reach: float, cap: int
) -> tuple[np.ndarray, np.ndarray]:
    """Disjoint clusters of nodes for the implicit mobility: (members, cstart).

    Blocks of ``block`` consecutive nodes of one flagellum (:func:`node_blocks`), then blocks
    of different flagella with points closer than ``reach`` (um) merged, closest first, as
    long as a cluster stays within ``cap`` nodes: near another flagellum a rod's stiff modes
    move its neighbour's points too (their mobilities are close to a point's own), and that
    coupling must be implicit as well.  Cluster q is members[cstart[q]:cstart[q + 1]].
    """
    start, size = node_blocks(scene, block)
    parent = np.arange(start.size)
    nodes = size.copy()
    if scene.n_flagella > 1 and reach > 0:
        of = np.repeat(np.arange(start.size), size)  # block of each node
        pairs = close_pairs(X, scene.owner, reach)
        if pairs.shape[0]:
            d = np.linalg.norm(X[pairs[:, 0]] - X[pairs[:, 1]], axis=1)
            order = np.argsort(d)
            _, first = np.unique(of[pairs[order]], axis=0, return_index=True)
            for i, j in of[pairs[order[np.sort(first)]]]:
                ri, rj = _root(parent, i), _root(parent, j)
                if ri != rj and nodes[ri] + nodes[rj] <= cap:
                    parent[rj] = ri
                    nodes[ri] += nodes[rj]
    roots = np.array([_root(parent, q) for q in range(start.size)])
    groups = np.argsort(roots, kind="stable")
    members = np.concatenate([np.arange(start[q], start[q] + size[q]) for q in groups])
    cstart = np.concatenate([[0], np.cumsum(nodes[np.unique(roots)])]).astype(np.int64)
    return members.astype(np.int64), cstart


def _root(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return int(i)


LAPACK_ROWS = 768  # unknowns (128 nodes) from which a cluster's one column goes to LAPACK


class ClusterLU:
    """A = I - h M_c J factored cluster by cluster: :meth:`solve` gives A^-1 b.

    M_c couples nodes only within a cluster, so A is block diagonal by cluster but for the
    rod's elastic coupling across a cluster's two ends, a few columns (6 per node a
    cluster's rows reach outside it).  Each cluster's block B_q (``blocks``, flat,
    column-major at ``offset[q]``, as :func:`flagsim.kernels.implicit.cluster_blocks` writes
    it) is factored dense in place by LAPACK, in the blocks' precision, and the coupling
    entries (COO ``rows``, ``cols``, ``vals``) by the Woodbury identity, A^-1 b = y - Z S^-1
    y[c], y = B^-1 b, Z = B^-1 U, S = I + Z[c] (c the coupling columns; Z and S in float64,
    each column of Z kept only in the cluster it touches).  A single right-hand side is
    substituted by LAPACK's getrs on a big cluster and by Numba loops on the small ones
    (where a Python call each would cost more than its solve); several right-hand sides by
    the Numba loops; a contact basis' columns, all on a few clusters, by LAPACK's BLAS-3
    triangular solves (:meth:`solve_within`): whichever is the faster for that shape
    (``python benchmarks/run.py substep`` times a substep's parts).  flagsim keeps BLAS to
    one thread unless the user chose: BLAS threads left spinning slow the flow sums after.
    Against a dense solve of the same A: the same solution to
    1e-10 in float64; in float32 the dense blocks' within ~1e-4 of float64's, far inside the
    step's own error.  Raises numpy.linalg.LinAlgError if a block is singular.
    """

    def __init__(self, blocks, offset, rows, cols, vals, members, cstart):
        n = 6 * members.size
        bstart = 6 * cstart
        dofs = (6 * members[:, None] + np.arange(6)).ravel()
        cluster = np.empty(n, dtype=np.int64)
        cluster[dofs] = np.repeat(np.arange(cstart.size - 1), np.diff(bstart))
        local = np.empty(n, dtype=np.int64)
        local[dofs] = np.arange(n) - np.repeat(bstart[:-1], np.diff(bstart))
        pivots = [
            _factor_dense(blocks[offset[q] : offset[q + 1]], q) for q in range(offset.size - 1)
        ]
        self._blocks = (
            blocks,
            offset,
            np.concatenate(pivots).astype(np.int64),
            bstart,
            dofs,
        )
        self._big = np.diff(bstart) >= LAPACK_ROWS  # clusters LAPACK solves one column for
        self._none = np.zeros(max(1, self._big.size), dtype=bool)  # no cluster skipped
        self._cols, column = np.unique(cols, return_inverse=True)
        m = self._cols.size
        if m == 0:
            return
        # Z_q = B_q^-1 U_q over the coupling columns that cluster q's rows hold
        z, z_start, zcols, zcol_start = [], [0], [], [0]
        S = np.eye(m)
        for q, piv in enumerate(pivots):
            mine = cluster[rows] == q
            cq = np.unique(column[mine])
            U = np.zeros((bstart[q + 1] - bstart[q], cq.size))
            U[local[rows[mine]], np.searchsorted(cq, column[mine])] = vals[mine]
            if cq.size:
                lu = blocks[offset[q] : offset[q + 1]].reshape(piv.size, piv.size).T
                U = la.lu_solve((lu, piv), U, check_finite=False)
            at = np.flatnonzero(cluster[self._cols] == q)  # coupling columns inside q
            S[np.ix_(at, cq)] += U[local[self._cols[at]]]
            z.append(U.ravel())
            z_start.append(z_start[-1] + U.size)
            zcols.append(cq)
            zcol_start.append(zcol_start[-1] + cq.size)
        self._z = (
            np.concatenate(z),
            np.array(z_start[:-1], dtype=np.int64),
            np.concatenate(zcols).astype(np.int64),
            np.array(zcol_start, dtype=np.int64),
        )
        S = S.T.ravel()  # column-major, as the blocks
        piv = _factor_dense(S, -1).astype(np.int64)
        self._S = (S, np.zeros(1, np.int64), piv, np.array([0, m]), np.arange(m), self._none[:1])

    def solve(self, b: np.ndarray) -> np.ndarray:
        """A^-1 b for b (6N,) or (6N, k), float64."""
        b2 = np.ascontiguousarray(b.reshape(b.shape[0], -1), np.float64)
        y = np.empty_like(b2)
        one = b2.shape[1] == 1
        cluster_solve(*self._blocks, self._big if one else self._none, b2, y)
        for q in np.flatnonzero(self._big) if one else ():
            self._lapack(q, b2, y)
        return self._coupled(y).reshape(b.shape)

    def solve_within(self, clusters: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A^-1 b for b (6N, k) zero outside the unknowns of ``clusters``, float64: those
        B_q alone solved, the k columns at once by LAPACK (a bundle's contact basis, up to
        hundreds of columns on a few clusters: BLAS-3 triangular solves)."""
        y = np.zeros(b.shape)
        for q in clusters:
            self._lapack(q, b, y)
        return self._coupled(y)

    def _lapack(self, q: int, b: np.ndarray, y: np.ndarray) -> None:
        """y[dofs of q] = B_q^-1 b[dofs of q] by LAPACK, in the factors' precision."""
        blocks, offset, piv, bstart, dofs = self._blocks
        lo, hi = bstart[q], bstart[q + 1]
        lu = blocks[offset[q] : offset[q + 1]].reshape(hi - lo, hi - lo).T
        rhs = b[dofs[lo:hi]].astype(lu.dtype)
        y[dofs[lo:hi]] = la.lu_solve((lu, piv[lo:hi]), rhs, check_finite=False)

    def _coupled(self, y: np.ndarray) -> np.ndarray:
        """B^-1 b (6N, k) -> A^-1 b, in place: the elastic coupling across clusters."""
        if self._cols.size:
            v = np.empty((self._cols.size, y.shape[1]))
            cluster_solve(*self._S, y[self._cols], v)
            z, z_start, zcols, zcol_start = self._z
            cluster_correct(z, z_start, zcols, zcol_start, self._blocks[3], self._blocks[4], v, y)
        return y


class ContactBasis:
    """The contacts' normal stiffness on a factored rod operator B (no contacts in it), by
    the Woodbury identity in the basis of the translational dofs of the nodes they touch.

    A contact term t is a force along d_t on at most two nodes (a pair: +e, -e; a point whose
    partner is a motor node or out of its reach, alone: e), of stiffness k_t, so A = B + h M_n
    P^T K P with P the basis dofs, K = sum_t k_t a_t a_t^T (a_t: d_t in the basis) and M_n the
    mobility from a basis node to the nodes of its own cluster and of the clusters near it
    (those holding a node of another flagellum within the clusters' reach).  With Y = B^-1 h
    M_n P^T, one column per basis dof (:meth:`add`, solved once, when a node first touches),
    A^-1 b = y - Y_a (I + K S)^-1 K y_a, y = B^-1 b, S = P Y, over the basis nodes the terms
    touch now: K is rebuilt every substep, in each node's frame of the factorization, so the
    contacts stay along the lab-frame line of centres while the operator turns with the rods
    (:meth:`LinearlyImplicit._apply_inverse`).  Y is kept in ``precision``, the factors'
    (float32 at both presets: Y is as exact as the factors that solved it)."""

    def __init__(self, n_nodes: int, precision: np.dtype | str = "float64"):
        self.size = 0
        self._index = np.full(n_nodes, -1, dtype=np.int64)  # each node's place in the basis
        # Y^T, a node's columns contiguous, in the factors' precision (it is swept every
        # substep: in a bundle hundreds of columns of all unknowns)
        self._Yt = np.empty((0, 6 * n_nodes), dtype=precision)
        self._rows = np.empty(0, dtype=np.int64)  # the basis dofs, in basis order
        self._S = np.empty((0, 0))  # P Y over the whole basis, grown with it

    def missing(self, nodes: np.ndarray) -> np.ndarray:
        """The nodes of ``nodes`` (any shape, -1 none) not in the basis yet, once each."""
        nodes = np.unique(nodes[nodes >= 0])
        return nodes[self._index[nodes] < 0]

    def add(self, nodes: np.ndarray, Y: np.ndarray) -> None:
        """Take nodes (m,) with their columns Y = B^-1 h M_c e (6N, 3m), axis by axis."""
        m, n = self.size, self.size + nodes.size
        if 3 * n > self._Yt.shape[0]:  # room for twice as many, so growing is rare
            grown = np.empty((6 * n, self._Yt.shape[1]), dtype=self._Yt.dtype)
            grown[: 3 * m] = self._Yt[: 3 * m]
            self._Yt = grown
            S = np.empty((6 * n, 6 * n))
            S[: 3 * m, : 3 * m] = self._S[: 3 * m, : 3 * m]
            self._S = S
        self._index[nodes] = np.arange(m, n)
        self._Yt[3 * m : 3 * n] = Y.T
        self._rows = np.concatenate([self._rows, (6 * nodes[:, None] + np.arange(3)).ravel()])
        old, new = slice(0, 3 * m), slice(3 * m, 3 * n)
        self._S[: 3 * n, new] = Y[self._rows]
        self._S[new, old] = self._Yt[old][:, self._rows[new]].T
        self.size = n

    def correct(self, y: np.ndarray, nodes: np.ndarray, dirs: np.ndarray, k: np.ndarray) -> None:
        """y <- A^-1 b from y = B^-1 b (6N,), in place, for terms on ``nodes`` (T, 2) (-1
        none) along ``dirs`` (T, 2, 3) (the basis' frames) of stiffness h-free ``k`` (T,).

        In the terms' own space: with G (3n x T) the terms' directions in the basis (six
        entries a column), C = I + G^T S G K (T x T), and y -= Y G K C^-1 G^T y_a: a
        bundle's hundreds of pairs cost a T x T solve and one sweep of Y a substep."""
        if not k.size:
            return
        on = nodes >= 0
        idx = np.where(on, self._index[nodes], 0)
        idx = (3 * idx[:, :, None] + np.arange(3)).reshape(-1, 6)  # G's rows, in the basis
        val = np.where(on[:, :, None], dirs, 0.0).reshape(-1, 6)
        C = np.empty((k.size, k.size))
        term_products(self._S, idx, val, C)
        C = np.eye(k.size) + C * k
        v = np.linalg.solve(C, (val * y[self._rows][idx]).sum(axis=1))
        z = np.bincount(idx.ravel(), (val * (k * v)[:, None]).ravel(), 3 * self.size)
        y -= z.astype(self._Yt.dtype) @ self._Yt[: 3 * self.size]


def _factor_dense(flat: np.ndarray, q: int) -> np.ndarray:
    """LAPACK's LU of the square block ``flat`` (column-major), in place; its pivots
    (0-based)."""
    n = math.isqrt(flat.size)
    a = flat.reshape(n, n).T  # column-major: LAPACK factors it without a copy
    with warnings.catch_warnings():  # a zero pivot is reported just below
        warnings.simplefilter("ignore", la.LinAlgWarning)
        lu, piv = la.lu_factor(a, overwrite_a=True, check_finite=False)
    if not np.shares_memory(lu, flat):
        a[...] = lu
    if not np.all(np.diagonal(lu)):
        raise np.linalg.LinAlgError(f"cluster {q} of the implicit matrix is singular")
    return piv


def _near_clusters(
    sc: Scene, X: np.ndarray, cluster: np.ndarray, n_clusters: int, reach: float
) -> np.ndarray:
    """(N, n_clusters) bool: the clusters that hold the node or a node of another flagellum
    within ``reach`` (um) of it: those a contact on the node moves (ContactBasis columns)."""
    near = np.zeros((sc.n_nodes, n_clusters), dtype=bool)
    near[np.arange(sc.n_nodes), cluster] = True
    pairs = close_pairs(X, sc.owner, reach)
    if pairs.shape[0]:
        near[pairs[:, 0], cluster[pairs[:, 1]]] = True
        near[pairs[:, 1], cluster[pairs[:, 0]]] = True
    return near


@dataclass(frozen=True)
class OperatorSettings:
    """What the implicit operator keeps implicit, and when its factorization is stale.

    ``block``: nodes a block of one rod holds; ``reach`` (in eps): blocks of different rods
    with points closer than this share a cluster; ``max_contact_nodes``: nodes the contact
    basis may gain after its first contacts before the operator is refactored;
    ``contact_hold`` (in D_m): a pair that has left D_m since the factorization keeps a term
    fading to nothing at this distance; ``max_stale_turn`` (rad): a triad turned this far
    since the factorization makes it stale.
    """

    block: int = 32  # nodes a block of one rod holds
    reach: float = 3.0  # eps: blocks of different rods closer than this share a cluster
    max_contact_nodes: int = 256  # contact nodes the basis may gain before a refactorization
    contact_hold: float = 1.001  # D_m: a pair that left D_m keeps a term fading out to here
    max_stale_turn: float = 0.5  # rad: a triad turned this far makes the factorization stale

    def __post_init__(self):
        inf = math.inf
        check(self, block=(2, 4096), reach=(0, inf), max_contact_nodes=(0, 1e6))
        check(self, contact_hold=(1.0 + 1e-9, 2.0), max_stale_turn=(1e-6, math.pi))


class ClusterOperator:
    """A = I - h M_c J factored cluster by cluster at one state, and solved at nearby states
    with the contacts of each (module docstring).

    ``cluster_blocks`` is how many blocks a cluster may hold when it is next factored (the
    step controller grows it); ``factorizations`` counts them; ``h`` is the step it was
    factored for (nan: none yet or failed).
    """

    def __init__(self, settings: OperatorSettings, cluster_blocks: int):
        self.settings = settings
        self.cluster_blocks = cluster_blocks
        self.factorizations = 0
        self.h = math.nan
        self._lu = None
        self._scene = None
        self._buffers = {}  # arrays reused by each factorization (_scratch)

    @property
    def factored(self) -> bool:
        """Whether a factorization is there to solve with."""
        return self._lu is not None

    def invalidate(self) -> None:
        """Drop the factorization: the next substep refactors."""
        self._lu = None

    def prepare(self, model: Model) -> None:
        """Take ``model``'s scene: its slip mobilities and motor nodes."""
        sc = model.scene
        self._scene = sc
        self._slip = 1.0 / (sc.fluid.drag * sc.ds_node)
        self._held = np.zeros(sc.n_nodes, dtype=bool)
        self._held[model.motor_increments(0.0, 0.0)[0]] = True

    def factor(self, model: Model, state: State, h: float) -> bool:
        """Factor A at ``state`` for the step ``h`` (s); False if it is singular."""
        if self._scene is not model.scene:
            self.prepare(model)
        sc, s = model.scene, self.settings
        cap = self.cluster_blocks * s.block
        members, cstart = clusters(sc, state.X, s.block, s.reach * sc.eps, cap)
        cluster = np.empty(sc.n_nodes, dtype=np.int64)
        cluster[members] = np.repeat(np.arange(cstart.size - 1), np.diff(cstart))
        self._X_factored, self._source_factored = state.X.copy(), model.source_table(state.X)
        J = model.load_jacobian(state)  # the contacts: ContactBasis
        sizes = 6 * np.diff(cstart)
        offset = np.concatenate([[0], np.cumsum(sizes**2)]).astype(np.int64)
        blocks = self._scratch("blocks", offset[-1], model.precision)
        work = self._scratch("work", sizes.max(initial=0) ** 2, np.float64)
        coupling = cluster_blocks(
            state.X,
            members,
            cstart,
            sc.owner,
            J,
            self._slip,
            self._held,
            h,
            self._source_factored,
            sc.fluid.viscosity,
            offset,
            blocks,
            work,
        )
        self.factorizations += 1
        self.h = h
        self._D_factored = state.D.copy()
        self._cluster_of = (members, cstart, cluster)
        self._near = _near_clusters(sc, state.X, cluster, cstart.size - 1, s.reach * sc.eps)
        self._basis = ContactBasis(sc.n_nodes, model.precision)
        self._basis_start = -1  # nodes in the basis with its first contacts
        self._pairs = model.pairs.copy()  # every contact pair since the factorization
        try:
            self._lu = ClusterLU(blocks, offset, *coupling, members, cstart)
        except np.linalg.LinAlgError:  # exactly singular: a failed step
            self._lu = None
        return self._lu is not None

    def _scratch(self, name: str, size: int, dtype) -> np.ndarray:
        """A reused array of ``size`` entries: a fresh array of tens of MB pays its page
        faults on first touch, each factorization (Fig. 8's bundle: 75 MB of cluster blocks
        and as much of scratch)."""
        buf = self._buffers.get(name)
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = self._buffers[name] = np.empty(size, dtype=dtype)
        return buf[:size]

    def stale(self, state: State, h: float) -> bool:
        """Whether ``state`` and ``h`` need a new factorization: none yet, another h, or a
        triad turned by ``max_stale_turn`` since.  Co-rotation turns each node's block with
        its triad, not the couplings between nodes, which go stale as the rod turns: a
        coarse rod at 100 steps a motor turn, refactored every 50 steps (half a turn), ends
        0.094 um from Euler, 0.032 with refreshes at 0.5 rad (0.028 at 1 rad, 0.033 at 0.2;
        tests/test_implicit.py, at thirty times the step where Euler blows up)."""
        if self._lu is None or h != self.h:
            return True
        cos = (np.einsum("nij,nij->n", state.D, self._D_factored) - 1.0) / 2.0
        return cos.min(initial=1.0) < math.cos(self.settings.max_stale_turn)

    def contact_terms(self, model: Model, state: State, pairs: np.ndarray):
        """The contact pairs as terms (nodes (T, 2), -1 none; lab-frame directions (T, 2, 3)
        now; stiffness (T,)): the normal stiffness C_s w / D_m along the line of centres,
        which resists approach (the transverse part, the force turning with the pair, is
        positive and stays explicit); ``pairs`` those of the substep's loads.

        A pair is one term (e at i, -e at j) with the mobility of the clusters near its
        nodes (ContactBasis), so its relative motion is implicit with its true mobility even
        where the cap on a cluster's size splits the pair between two clusters.  Taken there
        as two terms, each point alone with its own cluster's mobility (their cross
        mobility, nearly their own at D_m < eps, left explicit), such a pair held a mode of
        the step map past -1 in Fig. 8's bundle at the paper's physics (0.706 s): the
        largest node speed of the rates grew 20-fold over 32 steps of 5 us, alternating
        between the two flagella, then burst (2.8e4 um/s; tests/test_implicit.py), and at
        the default step such bursts made the bundle's flux 14-25 % too high
        (docs/accuracy.md).  Motor nodes, whose rows are their prescribed motion, take none.
        A pair that has left D_m since the factorization keeps a term that fades to nothing
        at ``contact_hold`` x D_m: a pair at the edge of D_m, in and out from substep to
        substep, switched its term on and off with it, and the operator flickering so grew a
        zigzag beside Fig. 8's first contact at quick (0.2054 s) until a substep was
        rejected.  The fade is short because stiffness where there is no force is a wrong
        Jacobian, and in a bundle, where many pairs sit just outside D_m, it shows: faded to
        1.01 D_m the nodes of Fig. 10's bundled pair ended 5x further from a converged
        Euler's (docs/accuracy.md)."""
        sc = model.scene
        dm, hold = sc.contact.distance, self.settings.contact_hold
        if self._pairs.shape[0]:
            i, j = self._pairs.T
            near = np.linalg.norm(state.X[i] - state.X[j], axis=1) < hold * dm
            self._pairs = np.unique(np.concatenate([self._pairs[near], pairs]), axis=0)
        else:
            self._pairs = pairs
        i, j = self._pairs.T
        cluster = self._cluster_of[2]
        e = state.X[i] - state.X[j]
        d = np.linalg.norm(e, axis=1)
        e /= d[:, None]
        fade = np.clip((hold - d / dm) / (hold - 1.0), 0.0, 1.0)
        k = sc.contact.stiffness * 0.5 * (sc.ds_node[i] + sc.ds_node[j]) / dm * fade
        hi, hj = self._held[i], self._held[j]
        pair = self._near[i, cluster[j]] & self._near[j, cluster[i]] & ~hi & ~hj
        alone_i, alone_j = ~pair & ~hi, ~pair & ~hj
        none, zero = np.full(i.size, -1), np.zeros_like(e)
        kinds = (
            ((i, j), (e, -e), pair),
            ((i, none), (e, zero), alone_i),
            ((j, none), (e, zero), alone_j),
        )
        nodes = np.concatenate([np.stack(n, 1)[w] for n, _, w in kinds])
        dirs = np.concatenate([np.stack(v, 1)[w] for _, v, w in kinds])
        return nodes, dirs, np.concatenate([k[w] for *_, w in kinds])

    def _basis_columns(self, model: Model, new: np.ndarray) -> np.ndarray:
        """h (M_n + slip) e_a at the factorization's positions for each of the three axes a
        of each node of ``new`` (6N, 3 new.size), M_n reaching the clusters near the node:
        the right-hand sides of ContactBasis.add."""
        sc = model.scene
        members, cstart, _ = self._cluster_of
        nodes = np.stack([np.repeat(new, 3), np.full(3 * new.size, -1)], 1)
        reached = [np.flatnonzero(row) for row in self._near[new]]
        near = np.full((3 * new.size, max(map(len, reached))), -1, dtype=np.int64)
        for r, c in enumerate(reached):
            near[3 * r : 3 * r + 3, : c.size] = c
        dirs = np.zeros((3 * new.size, 2, 3))
        dirs[:, 0] = np.tile(np.eye(3), (new.size, 1))
        U = np.zeros((6 * sc.n_nodes, 3 * new.size))
        contact_columns(
            self._X_factored, members, cstart, near, self._held, self._slip, nodes, dirs,
            np.full(3 * new.size, self.h), self._source_factored, sc.fluid.viscosity, U,
        )  # fmt: skip
        return U

    def solve(
        self, model: Model, state: State, rhs: np.ndarray, pairs: np.ndarray
    ) -> np.ndarray | None:
        """A^-1 rhs (N, 6) for the operator of ``state`` with the contact ``pairs``: the
        factored rod operator turned with each node's triad (co-rotation), the contacts
        along their lab-frame directions (ContactBasis); None if a refactorization the
        contact basis needed turned out singular.

        Within one rod loads and mobility turn with its nodes: with R_k = D_k^T D_k(factored)
        each node's turn since the factorization, B_now^-1 ~ R B_factored^-1 R^T, and the
        spinning rod's operator follows it between refreshes.  A contact's stiffness does not
        turn with either rod (it lies along the line between two rods' points, each rod
        spinning about its own axis): turned with the triads it would be off by the angle
        turned since the factorization (0.16 rad at 100 Hz over 50 steps of 5 us), at
        stiffness x step ~ 100, which drove Fig. 8's bundle unstable; and kept in the lab
        frame with its nodes' rod blocks it left their stiff strains off the
        slow manifold in proportion to that angle, a sawtooth in the loads between
        refreshes (docs/accuracy.md).  So the contacts are taken apart from the rod's
        operator, by the Woodbury identity, in each node's frame of the factorization."""
        D, ref = state.D, self._D_factored
        if not (pairs.shape[0] or self._pairs.shape[0]):  # no contact term: the rods alone
            x = self._lu.solve(corotate(D, ref, rhs, True).ravel())
            return corotate(D, ref, x.reshape(-1, 6), False)
        nodes, dirs, k = self.contact_terms(model, state, pairs)
        new = self._basis.missing(nodes)
        grown = self._basis.size + new.size - self._basis_start
        if self._basis_start >= 0 and grown > self.settings.max_contact_nodes:
            if not self.factor(model, state, self.h):
                return None
            nodes, dirs, k = self.contact_terms(model, state, pairs)  # the clusters changed
            new = self._basis.missing(nodes)
        if new.size:
            cluster = self._cluster_of[2]
            for q in np.unique(cluster[new]):  # a node's columns reach the clusters near it
                mine = new[cluster[new] == q]
                reached = np.flatnonzero(self._near[mine].any(axis=0))
                self._basis.add(
                    mine, self._lu.solve_within(reached, self._basis_columns(model, mine))
                )
            if self._basis_start < 0:  # the first contacts after a refresh
                self._basis_start = self._basis.size
        x = self._lu.solve(corotate(D, ref, rhs, True).ravel())
        # each term's directions in its nodes' frames of the factorization: R_k^T d
        turned = np.einsum("tpji,tpjk,tpk->tpi", ref[nodes], D[nodes], dirs)
        self._basis.correct(x, nodes, turned, k)
        return corotate(D, ref, x.reshape(-1, 6), False)

    @property
    def slip(self) -> np.ndarray:
        """(N,) each node's slip mobility 1 / (alpha ds), um/s per g um/s^2."""
        return self._slip

    @property
    def held(self) -> np.ndarray:
        """(N,) bool: the motor nodes, whose rows are the identity."""
        return self._held

    @property
    def pairs(self) -> np.ndarray:
        """Every contact pair the operator has taken since its factorization (P, 2)."""
        return self._pairs

    def clusters_of(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(members, cstart, cluster of each node) of the factorization (see clusters)."""
        return self._cluster_of

    def near(self) -> np.ndarray:
        """(N, clusters) bool: the clusters a contact on each node moves."""
        return self._near
