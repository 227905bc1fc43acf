"""The large-step integrator: linearly implicit Euler with a cluster-Jacobi mobility.

One step (``solver.integrator=implicit``) is

    y+ = y + h (I - h M_c J)^-1 f(y),

f(y) the rod-fluid velocities (the full regularized Stokes sums, as Euler's), J the
Jacobian of the elastic loads (block-tridiagonal along each rod, plus the contact pairs'
normal stiffness) and M_c the regularized mobility, slip included, kept only within
clusters: blocks of ``block`` consecutive nodes of one rod, merged with the blocks of other
rods that come within ``reach`` x eps of them (:func:`clusters`).  The stiff modes of a rod
are a few blobs long (NUMERICS.md, "Taking large steps"), so M_c J holds them: the stable
step is ~100 x Euler's limit for blocks of 8 nodes at the paper's physics and grows as
(block ds / eps)^2.7 (docs/stability.md), whereas a band of M (indefinite) is worse than
explicit.  Near another flagellum a rod's stiff modes move that flagellum's points almost as
much as its own, which is why close blocks of different rods share a cluster: without it two
flagella 0.17 um apart go unstable at 1e-5 s.  The far field and everything slow stay
explicit, in f.  The step is first order whatever J and M_c are (a W-method), so the
Jacobian and its factorization (cluster by cluster, :class:`ClusterLU`) are reused for
``refresh`` steps, turned with each
node's triad in between (co-rotation, :meth:`LinearlyImplicit._apply_inverse`), and
refreshed early when the substep changes or a triad has turned by ``max_stale_turn`` rad
(at the paper's 5e-6 s and 100 Hz, the 50 steps between refreshes turn a rod by 0.16 rad:
the schedule comes first).  The contacts are not in the factorization: their normal stiffness
is taken at every substep, along its lab-frame line of centres, by low-rank (Woodbury)
terms on the co-rotated rod operator (:class:`ContactBasis`), so the operator does not go
stale in a bundle either (docs/accuracy.md, "The implicit operator between refreshes"); a
contact's force moves the nodes of every cluster near it, so a pair that the cap on a
cluster's size splits between two still moves with its true relative mobility.

Motor nodes' rows are the identity with their prescribed increment on the right, so the
motor turns exactly and its neighbours respond to it implicitly; the triads turn by the
solved rotation vectors (Rodrigues), orthonormal to round-off; a state at rest (f = 0)
stays exactly at rest.

Step control.  A substep whose factorization is singular, whose solution is not finite, or
which moves a point by more than ``max_move`` x eps or turns a triad by more than
``max_turn`` rad (far past any physical motion in one step, and past the at most D_m < eps
by which a contact pushes two points apart; the signature of a diverging step), or whose
largest strain jumps (:meth:`LinearlyImplicit._strained`), or which pushes two flagella
deep into contact (:meth:`LinearlyImplicit._overlapping`) is rejected: the state is kept
and the substep retried (below).  Before that, a step map gone unstable shows as a
sawtooth in time: the point velocities zigzag from substep to substep, the zigzag growing
geometrically (:meth:`LinearlyImplicit._watch`); once it has grown ``wobble_steps`` in a
row the clusters grow (twice the blocks each, up to ``merge``) or, at that cap, the
substep halves, the step kept (the mode is still ~1e-3 eps); a rejected substep does the
same, and so does a mode past +1, which grows without a zigzag: the largest strain rising
geometrically (:meth:`LinearlyImplicit._creeping`).  Which substeps are stable is found
this way, not predicted: it depends on how the flagella touch, and not even monotonically
on h (Fig. 8's ring zigzags at 2.5e-6 s as its flagella first touch, 0.151 s, and not at
5e-6 s; in the tight bundle at 0.25 s, the other way round).  A substep shortened for a
mode is held for ``hold`` substeps, then doubles, up to dt (grown clusters stay grown): the
mode is still there.  One shortened for a rejected substep, mostly a transient (a stretch
of two flagella coming into contact, retried on clusters of their present contacts), is
held only ``retry_hold`` substeps.  Fig. 12's bundle at 1.06 s, 3 ms: held 1000 substeps
after each of its 6 rejections it took 3168 substeps, 20 factorizations and 102 s; held
30, 861 substeps for 12 rejections, 34 factorizations and 74 s, the tips within 0.007 um
(with the alternatives that did worse, measured: in a bundle
rejections come in runs, each a transient).  A cause that persists costs a rejected
substep and two factorizations per ``retry_hold`` + 1 substeps at most, and some
accuracy: fig4a's corner, a hook the point motor shears (a strain jump every few tens of
substeps), follows Euler's shear to 0.003 (4 %) at 5 ms, to 1e-4 held 1000
(tests/test_implicit.py).  The substep a mode set is kept under a rejection's
shortening, its hold counted through it.  Below dt / 2^``max_halvings`` the run stops
(:class:`BlowupError`).
Steps that saturate instead of diverging are the blow-up guard's to catch
(flagsim.simulation.guard).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as la

from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.steppers import BlowupError
from flagsim.kernels.contact import close_pairs
from flagsim.kernels.implicit import (
    cluster_blocks,
    cluster_correct,
    cluster_solve,
    contact_columns,
    term_products,
)
from flagsim.kernels.rod import corotate, rotate_frames, strains
from flagsim.model.geometry import segment_turns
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


# why the step control grew the clusters or halved the substep (LinearlyImplicit.remedies):
# a substep that failed (singular, not finite, moved past max_move/max_turn), jumped the
# strain, overlapped two flagella, or an accepted one on which the watch saw a growing
# zigzag or the strain creeping
REMEDY_CAUSES = ("failed", "strain_jump", "overlap", "wobble", "creep")
REJECTIONS = REMEDY_CAUSES[:3]  # the causes that reject the substep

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
    each column of Z kept only in the cluster it touches).  Which code substitutes is
    measured (AMD EPYC, one thread, float32 factors): a substep's one right-hand side goes
    to LAPACK's getrs on a big cluster (Fig. 12's bundle, clusters of up to 512 nodes: 6.3
    and 9.4 ms a solve against 10.4 and 19.3 by the Numba loops; its sums in float32 move
    the solution by 2e-5-5e-5 of its size, inside the float32 factors' own ~1e-4), to the
    Numba loops on the small ones (where a Python call each would cost more than its
    solve), and so do several right-hand sides; a contact basis' columns, all on one
    cluster, to LAPACK (:meth:`solve_within`: 22-25 ms for 3-9 columns against 29-63 by
    the loops).  (flagsim keeps BLAS to one thread unless the user chose: BLAS threads
    left spinning slow the flow sums after.)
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


class LinearlyImplicit:
    """The linearly implicit cluster-Jacobi stepper (module docstring).

    Clusters are blocks of ``block`` nodes merged across flagella within ``reach`` x eps, up
    to ``merge`` blocks.  Both were set by the step map's eigenvalues (docs/stability.md):
    four flagella in a tight bundle (Fig. 8 at 0.316 s) need blocks of 32 (16: -1.33), and
    where Fig. 12's outer flagella cross near the central one a cluster must hold 128 nodes
    (64: -1.03).  Clusters start at ``first_merge`` blocks and grow to ``merge``
    (:meth:`_remedy`) where the step map goes past -1: from Fig. 8's bundle at 0.44 s,
    clusters held at 4 blocks shortened the substep to 6e-7 s (1489 substeps in 2 ms of
    5e-6 s), held at 8 to 8e-8 s on one trajectory (1020), grown from 4 to 16 they took 454
    (docs/stability.md, "Step control"); grown, they stay (:meth:`_remedy`).
    A substep shortened for a mode is held ``hold`` substeps, one shortened for a rejected
    substep ``retry_hold`` (module docstring).
    Contacts since a refresh are taken by :class:`ContactBasis`, up to ``max_contact_nodes``
    nodes more than with its first contacts (then a refresh), a pair's term fading out
    between D_m and ``contact_hold`` x D_m
    (:meth:`_contact_terms`).
    ``h`` (s) is the substep in force (inf: the loop's dt) and ``cluster_blocks`` the blocks
    a cluster may hold now.  Counters of the run (kept in checkpoints with ``h``: a resumed
    run counts on): ``accepted`` and ``rejected`` substeps, ``factorizations``, and
    ``remedies``, the times the step control stepped in, by cause (``REMEDY_CAUSES``): where
    a run's substeps go.
    """

    def __init__(
        self,
        block: int = 32,
        refresh: int = 50,
        reach: float = 3.0,
        merge: int = 16,
        first_merge: int = 4,
        max_contact_nodes: int = 256,
        contact_hold: float = 1.001,
        max_move: float = 2.0,
        max_turn: float = 1.0,
        max_strain_jump: float = 0.01,
        max_overlap: float = 0.1,
        max_halvings: int = 10,
        max_stale_turn: float = 0.5,
        wobble: float = 1e-2,
        wobble_steps: int = 8,
        creep: float = 0.02,
        creep_floor: float = 0.02,
        hold: int = 1000,
        retry_hold: int = 30,
    ):
        self.block = block
        self.refresh = refresh
        self.reach = reach
        self.merge = merge
        self.first_merge = min(first_merge, merge)
        self.cluster_blocks = self.first_merge  # blocks a cluster may hold now
        self.max_contact_nodes = max_contact_nodes
        self.contact_hold = contact_hold
        self.max_move = max_move
        self.max_turn = max_turn
        self.max_strain_jump = max_strain_jump
        self.max_overlap = max_overlap
        self.max_halvings = max_halvings
        self.max_stale_turn = max_stale_turn
        self.wobble = wobble
        self.wobble_steps = wobble_steps
        self.creep = creep
        self.creep_floor = creep_floor
        self.hold = hold
        self.retry_hold = retry_hold
        self.h = math.inf
        self._held_for = 0  # accepted substeps at a shortened h
        self._mode_h = math.inf  # the substep a mode shortened h to (inf: none)
        self._mode_held_for = 0  # accepted substeps since (at any h)
        self._rate = None  # the last substep's point velocities (N, 3), um/s
        self._change = None  # their change from the substep before, um/s
        self._wobble = 0.0  # its velocity jump, in eps (see _watch)
        self._growing = 0  # substeps the jump has grown in a row
        self._strain_change = 0.0  # the last substep's change of the largest strain
        self._creeping_for = 0  # substeps it has grown by more than `creep` in a row
        self._jumped_at = ""  # where the last rejected try jumped the strain (for errors)
        self.accepted = 0
        self.rejected = 0
        self.factorizations = 0
        self.remedies = np.zeros(len(REMEDY_CAUSES), dtype=np.int64)
        self._lu = None
        self._scene = None
        self._buffers = {}  # arrays reused by each factorization (_scratch)

    def _prepare(self, model: Model) -> None:
        sc = model.scene
        self._scene = sc
        self._slip = 1.0 / (sc.fluid.drag * sc.ds_node)
        self._held = np.zeros(sc.n_nodes, dtype=bool)
        self._held[model.motor_increments(0.0, 0.0)[0]] = True

    def _factor(self, model: Model, state: State, h: float) -> None:
        sc = model.scene
        cap = self.cluster_blocks * self.block
        members, cstart = clusters(sc, state.X, self.block, self.reach * sc.eps, cap)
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
        self._h_factored = h
        self._D_factored = state.D.copy()
        self._cluster_of = (members, cstart, cluster)
        self._near = _near_clusters(sc, state.X, cluster, cstart.size - 1, self.reach * sc.eps)
        self._basis = ContactBasis(sc.n_nodes, model.precision)
        self._basis_start = -1  # nodes in the basis with its first contacts
        self._pairs = model.pairs.copy()  # every contact pair since the factorization
        try:
            self._lu = ClusterLU(blocks, offset, *coupling, members, cstart)
        except np.linalg.LinAlgError:  # exactly singular: a failed step
            self._lu = None

    def _scratch(self, name: str, size: int, dtype) -> np.ndarray:
        """A reused array of ``size`` entries: a fresh array of tens of MB pays its page
        faults on first touch, each factorization (Fig. 8's bundle: 75 MB of cluster blocks
        and as much of scratch)."""
        buf = self._buffers.get(name)
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = self._buffers[name] = np.empty(size, dtype=dtype)
        return buf[:size]

    def _stale(self, state: State, h: float, scheduled: bool) -> bool:
        """Whether to refactor: on schedule, when h changes, or once a triad has turned by
        ``max_stale_turn`` since the factorization.  Co-rotation turns each node's block with
        its triad, not the couplings between nodes, which go stale as the rod turns: a
        coarse rod at 100 steps a motor turn, refactored every 50 steps (half a turn), ends
        0.094 um from Euler, 0.032 with refreshes at 0.5 rad (0.028 at 1 rad, 0.033 at 0.2;
        tests/test_implicit.py, at thirty times the step where Euler blows up)."""
        if self._lu is None or scheduled or h != self._h_factored:
            return True
        cos = (np.einsum("nij,nij->n", state.D, self._D_factored) - 1.0) / 2.0
        return cos.min(initial=1.0) < math.cos(self.max_stale_turn)

    def _contact_terms(self, model: Model, state: State):
        """The contact pairs as terms (nodes (T, 2), -1 none; lab-frame directions (T, 2, 3)
        now; stiffness (T,)): the normal stiffness C_s w / D_m along the line of centres,
        which resists approach (the transverse part, the force turning with the pair, is
        positive and stays explicit).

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
        dm = sc.contact.distance
        if self._pairs.shape[0]:
            i, j = self._pairs.T
            near = np.linalg.norm(state.X[i] - state.X[j], axis=1) < self.contact_hold * dm
            self._pairs = np.unique(np.concatenate([self._pairs[near], model.pairs]), axis=0)
        else:
            self._pairs = model.pairs
        i, j = self._pairs.T
        cluster = self._cluster_of[2]
        e = state.X[i] - state.X[j]
        d = np.linalg.norm(e, axis=1)
        e /= d[:, None]
        fade = np.clip((self.contact_hold - d / dm) / (self.contact_hold - 1.0), 0.0, 1.0)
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
            np.full(3 * new.size, self._h_factored), self._source_factored, sc.fluid.viscosity, U,
        )  # fmt: skip
        return U

    def _apply_inverse(self, model: Model, state: State, rhs: np.ndarray) -> np.ndarray:
        """A^-1 rhs (N, 6) for the operator of ``state``: the factored rod operator turned
        with each node's triad (co-rotation), the contacts of the last loads along their
        lab-frame directions (ContactBasis).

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
        nodes, dirs, k = self._contact_terms(model, state)
        new = self._basis.missing(nodes)
        grown = self._basis.size + new.size - self._basis_start
        if self._basis_start >= 0 and grown > self.max_contact_nodes:
            self._factor(model, state, self._h_factored)
            if self._lu is None:
                return None
            nodes, dirs, k = self._contact_terms(model, state)  # the clusters changed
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
        D, ref = state.D, self._D_factored
        x = self._lu.solve(corotate(D, ref, rhs, True).ravel())
        # each term's directions in its nodes' frames of the factorization: R_k^T d
        turned = np.einsum("tpji,tpjk,tpk->tpi", ref[nodes], D[nodes], dirs)
        self._basis.correct(x, nodes, turned, k)
        return corotate(D, ref, x.reshape(-1, 6), False)

    def _solve(self, model: Model, state: State, t: float, h: float, scheduled: bool):
        """Increments (N, 6) and tracer velocities of one substep, or None if it fails."""
        V, W, U = model.rates(state, t)
        if self._stale(state, h, scheduled):
            self._factor(model, state, h)
        if self._lu is None:
            return None, U
        rhs = h * np.hstack([V, W])
        nodes, motor = model.motor_increments(t, t + h)
        rhs[nodes] = motor
        dq = self._apply_inverse(model, state, rhs)
        return (dq if dq is not None and self._acceptable(dq, model) else None), U

    def _acceptable(self, dq: np.ndarray, model: Model) -> bool:
        if not np.isfinite(dq).all():
            return False
        move = np.abs(dq[:, :3]).max(initial=0.0) / model.scene.eps
        turn = np.sqrt((dq[:, 3:] ** 2).sum(axis=1)).max(initial=0.0)
        return move <= self.max_move and turn <= self.max_turn

    def _strained(self, model: Model, new: State) -> tuple[bool, float, float]:
        """Whether the substep to ``new`` raised the largest shear/stretch strain by more
        than ``max_strain_jump`` where that is no smooth rise (the watch sees the point
        velocities zigzag, growing, two substeps in a row, or the last substep lowered it),
        and that strain before and after.  Two modes of the step map outrun the watch's eight
        zigzags.  One doubles a substep: Fig. 10's pair at quick (120 nm hook at a/40,
        0.425 s), a contact pair split between two clusters (then each point's own block alone
        implicit, their relative motion half explicit; now one term,
        :meth:`_contact_terms`), grew its largest move a substep 0.0015 -> 0.077 um in nine
        substeps and its strain at the contact 0.02, 0.037, 0.086, 0.12, 0.27 in the last
        four, which stopped the sweep's job on the guard.  The other oscillates over ~6
        substeps, so the velocities never zigzag: a 10.5 um flagellum on a point motor at
        eps = 5.5 ds (fig4a's corner), whose hook the paper's Euler step shears smoothly to
        0.116 by 12 ms, left that track at 5e-6 s from 2.5 ms, its strain swinging +-1e-4,
        then +0.012 after -0.010 at 2.78 ms, to 0.22 against Euler's 0.037 at 3 ms and
        erratic after (docs/modelling.md, "A hook sheared by its own motor").  Such a substep
        is rejected at its first jump, and the remedy grows the clusters or halves the
        substep.  Physical strains change by ~1e-4 a substep, by < 5e-3 in Fig. 8's tight
        bundle at the paper's physics, and by up to 0.03 a substep, rising smoothly, as a
        coarse rod relaxes from far out of equilibrium
        (`test_the_implicit_step_converges_at_first_order`): not a failed substep."""
        sc = model.scene
        omega, sigma = np.empty_like(model.omega), np.empty_like(model.sigma)
        strains(new.X, new.D, sc.seg, sc.ds, omega, sigma)
        before = np.abs(model.sigma).max(initial=0.0)  # of the state the substep left
        change = np.abs(sigma).max(initial=0.0) - before
        unsmooth = self._growing >= 2 or self._strain_change < 0
        jumped = bool(unsmooth and not change <= self.max_strain_jump)
        self._jumped_at = _where_strained(sc, new, sigma) if jumped else ""
        return jumped, float(before), before + change

    def _creeping(self, before: float, after: float) -> bool:
        """Whether the largest shear/stretch strain has grown by more than ``creep`` a
        substep, past ``creep_floor``, ``wobble_steps`` substeps in a row: a mode of the step
        map beyond +1, which grows without the zigzag :meth:`_watch` looks for.  Fig. 10's
        pair at the paper's physics (60 nm hook at a/80, cell body, 0.5158 s, clusters of 4
        blocks) grew the strain of one segment astride two clusters from 0.012 to 0.078 in
        35 substeps (5 % a substep, no zigzag, no jump past ``max_strain_jump``), to 0.4 by
        0.5165 s, where the blow-up guard stopped the run (shear + stretch 58 % of the
        elastic energy); clusters of 8 blocks, taken at the first rejected substep, brought
        it back down (docs/stability.md, "Step control").  Physical strains stay below
        5e-3 in a bundle and grow far slower than 1 % a substep (a hook the point motor
        shears to 0.12 takes ~2400 substeps)."""
        grew = after > self.creep_floor and after > (1.0 + self.creep) * before
        self._creeping_for = self._creeping_for + 1 if grew else 0
        return self._creeping_for >= self.wobble_steps

    def _overlapping(self, model: Model, state: State, new: State) -> bool:
        """Whether the substep to ``new`` pushed points of two flagella deeper into contact
        than ``max_overlap`` x D_m where they were not that deep before, or brought new
        pairs within D_m whose depths add up to more than that.  Contacts under load sit
        within 0.5 % of D_m (Figs. 8 and 12's bundles: 0.0795-0.08 um for D_m = 0.08 um); a
        substep that brings a new stretch of two flagella together is explicit in their
        repulsion, and in Fig. 12's bundle one such 5 us substep (1.3355 s) put 121 new
        pairs within D_m, down to 80 % inside it, the strain there to 0.6 and shear +
        stretch to half the elastic energy, which stopped the run on the guard (the frame
        at 0.67 s, the same).  Shallow but many does the same to a frame: at quick (Fig. 12,
        0.465 s) one 1e-5 s substep brought 58 new pairs within D_m, none 2 % inside, their
        depths adding to 0.25 D_m (a bundle's pairs together: ~0.01), and the frame's
        contact force and flux jumped (-158 um^3/s between 30s).  Such a substep is
        rejected and retried shorter (``max_overlap`` = 1: never)."""
        sc = model.scene
        if sc.n_flagella < 2 or self.max_overlap >= 1:
            return False
        dm = sc.contact.distance
        close = close_pairs(new.X, sc.owner, dm)
        if not close.shape[0]:
            return False
        i, j = close.T
        inside = 1.0 - np.linalg.norm(new.X[i] - new.X[j], axis=1) / dm  # depth, in D_m
        was = 1.0 - np.linalg.norm(state.X[i] - state.X[j], axis=1) / dm
        deeper = (inside > self.max_overlap) & (was < self.max_overlap)
        return bool(deeper.any() or inside[was <= 0].sum() > self.max_overlap)

    def memory(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps so that a resumed run repeats this one (the factorization
        is not kept: checkpoints fall on refreshes)."""
        m = {
            "h": np.float64(self.h),
            "held_for": np.int64(self._held_for),
            "mode_h": np.float64(self._mode_h),
            "mode_held_for": np.int64(self._mode_held_for),
            "merge": np.int64(self.cluster_blocks),
            "wobble": np.float64(self._wobble),
            "growing": np.int64(self._growing),
            "strain_change": np.float64(self._strain_change),
            "creeping": np.int64(self._creeping_for),
            "accepted": np.int64(self.accepted),
            "rejected": np.int64(self.rejected),
            "factorizations": np.int64(self.factorizations),
            "remedies": self.remedies.copy(),
        }
        for key in ("rate", "change"):
            if getattr(self, f"_{key}") is not None:
                m[key] = getattr(self, f"_{key}")
        return m

    def recall(self, memory: dict[str, np.ndarray]) -> None:
        """Take up :meth:`memory` from a checkpoint."""
        self.h = float(memory.get("h", math.inf))
        self._held_for = int(memory.get("held_for", 0))
        # a checkpoint from before rejections' holds were short did not tell them from a
        # mode's: in a bundle nearly all are rejections, and a mode left is seen again
        self._mode_h = float(memory.get("mode_h", math.inf))
        self._mode_held_for = int(memory.get("mode_held_for", 0))
        # within this run's cap, which a resumed run may have lowered
        self.cluster_blocks = min(int(memory.get("merge", self.first_merge)), self.merge)
        self._wobble = float(memory.get("wobble", 0.0))
        self._growing = int(memory.get("growing", 0))
        self._strain_change = float(memory.get("strain_change", 0.0))
        self._creeping_for = int(memory.get("creeping", 0))
        for key in ("accepted", "rejected", "factorizations"):
            setattr(self, key, int(memory.get(key, 0)))
        counts = memory.get("remedies")
        self.remedies = np.zeros(len(REMEDY_CAUSES), dtype=np.int64)
        if counts is not None:  # a checkpoint written before they were counted has none
            self.remedies[:] = counts
        self._rate = memory.get("rate")
        self._change = memory.get("change")

    def _watch(self, dq: np.ndarray, h: float, eps: float) -> bool:
        """Whether the step map has a mode past -1 at h: True once the point velocities
        have zigzagged in time, growing, ``wobble_steps`` substeps in a row.  The jump
        between substeps, 0.5 h max |v_n - v_n-1| / eps (h^2 y''/2, the local error of a
        first-order step), must pass ``wobble``, grow, and reverse direction at its node.
        A smooth solution's jump is ~1e-5 (a refresh or a new contact: < 1e-2, gone the
        next substep; a transient grows it without reversing); the mode of eigenvalue -1.16
        that blocks of 32 meet at 2.5e-6 s as Fig. 8's flagella first touch (0.151 s)
        reverses every substep and grows 16 % a substep.  In the tight bundle (Fig. 8 at
        0.545 s) contacts coming and going keep the jump near 1e-3, now and then growing
        and reversing eight substeps in a row: watched from 1e-3, the substep halved there
        for nothing (docs/stability.md, "Step control"), hence ``wobble`` 1e-2.
        """
        rate = dq[:, :3] / h
        if self._rate is not None and self._rate.shape == rate.shape:
            change = rate - self._rate
            size = np.sqrt((change**2).sum(axis=1))
            k = int(size.argmax())
            jump = 0.5 * h * size[k] / eps
            reversed_ = self._change is not None and change[k] @ self._change[k] < 0
            grew = jump > self.wobble and jump > self._wobble and reversed_
            self._growing = self._growing + 1 if grew else 0
            self._wobble, self._change = jump, change
        self._rate = rate
        return self._growing >= self.wobble_steps

    def _remedy(self, h: float, t: float, dt: float, mode: bool) -> None:
        """The step map is past -1 here, or a substep failed: first let clusters hold twice
        as many blocks (up to ``merge``; refactored at once), and only at that cap halve
        the substep.  Bigger clusters cost more a factorization (Fig. 8's bundle: 8 blocks
        1.4-1.7x the wall of 4 a step), so they are taken where needed, not always; once
        grown they stay (a bundle lasts: shrunk back after 1000 substeps, Fig. 12's bundle
        at 0.45 s regrew them through rejected substeps and a substep down to 6e-7 s, 4063
        substeps in 5 ms against 1000 held at 16 blocks, docs/stability.md).  ``mode``: for a
        mode (held ``hold`` substeps), else for a rejected substep (``retry_hold``)."""
        if self.cluster_blocks < self.merge:
            self.cluster_blocks = min(2 * self.cluster_blocks, self.merge)
            self._growing = self._creeping_for = 0
            self._lu = None
        else:
            self._shorten(h, t, dt)
            if mode:
                self._mode_h, self._mode_held_for = self.h, 0

    def _count(self, cause: str) -> None:
        self.remedies[REMEDY_CAUSES.index(cause)] += 1

    def _shorten(self, h: float, t: float, dt: float) -> None:
        self.h, self._held_for, self._growing, self._creeping_for = h / 2, 0, 0, 0
        if self.h < dt / 2**self.max_halvings:
            why = self._jumped_at or (
                "the rods are folding or blowing up there; check the scene, or lower solver.dt"
            )
            raise BlowupError(
                f"the implicit step failed at t = {t:.6g} s even at a substep of "
                f"{h:.3g} s (dt / 2^{self.max_halvings}): {why}"
            )

    def __call__(self, model: Model, state: State, t: float, dt: float) -> State:
        if self._scene is not model.scene:
            self._prepare(model)
        t_end = t + dt
        # Refreshes fall on whole multiples of `refresh` steps (and on events), so a run
        # resumed from a checkpoint on such a multiple factors where the uninterrupted run did.
        step = round(t / dt)
        scheduled = step % self.refresh == 0
        self.h = min(self.h, dt)
        while t < t_end - 1e-9 * dt:
            self._jumped_at = ""
            # the last substep lands on t_end; one that rounding alone makes shorter than
            # h would refactor the matrix for nothing
            h = self.h if t + self.h < t_end + 1e-9 * dt else t_end - t
            dq, U = self._solve(model, state, t, h, scheduled)
            scheduled = False
            new = None if dq is None else _moved(model, state, dq, h, U, t + h)
            jumped, before, after = (False, 0.0, 0.0) if new is None else self._strained(model, new)
            cause = (
                "failed" if new is None
                else "strain_jump" if jumped
                else "overlap" if self._overlapping(model, state, new)
                else ""
            )  # fmt: skip
            if cause:
                self.rejected += 1
                self._count(cause)
                self._lu = None
                self._remedy(h, t, dt, mode=False)
                continue
            wobbling = self._watch(dq, h, model.scene.eps)
            creeping = self._creeping(before, after)
            if wobbling or creeping:
                self._count("wobble" if wobbling else "creep")
                self._remedy(h, t, dt, mode=True)  # the mode is still small: keep this substep
            state = new
            t += h
            self._strain_change = after - before
            self.accepted += 1
            self._lengthen(dt)
        return state

    def _lengthen(self, dt: float) -> None:
        """After an accepted substep: a shortened substep doubles once held long enough,
        ``retry_hold`` substeps below the substep a mode set, ``hold`` at it, counted from
        the mode's shortening through any rejection's since (restarted by each, the hold of
        a mode in a bundle, where rejections come every few hundred substeps, never ended:
        Fig. 12 resumed at 1.06 s sat at 2.5e-6 s, 2200 substeps per 5 ms)."""
        if self.h >= dt:
            return
        self._held_for += 1
        self._mode_held_for += 1
        if self.h < self._mode_h:
            if self._held_for >= self.retry_hold:
                self.h, self._held_for = 2 * self.h, 0
        elif self._mode_held_for >= self.hold:
            self.h = self._mode_h = 2 * self.h
            self._held_for = self._mode_held_for = 0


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


def _where_strained(sc: Scene, state: State, sigma: np.ndarray) -> str:
    """Where ``state``'s largest shear/stretch strain ``sigma`` (S, 3) sits, and why, in
    words.  A jump that no shorter substep removes is a segment whose two triads have
    turned about 180 deg apart, where the discrete strain changes branch: past what one
    segment of the rod represents (a coarse hook bent and wound against its motor by its
    neighbour's flow: two flagella 1.2 um apart at ds = 0.1 um, 0.053 s; at ds = 0.06 um
    with hook_ds = 0.03 um that segment's triads are 97 deg apart at 0.06 s)."""
    k = int(np.abs(sigma).max(axis=1).argmax())
    i = int(sc.seg[k])
    turn = float(segment_turns(state.D, sc.seg[k : k + 1])[0])
    where = (
        f"the last try strained flagellum {int(sc.owner[i])} to {np.abs(sigma[k]).max():.2g} "
        f"at s = {sc.s[i] + 0.5 * sc.ds[k]:.2g} um, where its triads are {turn:.0f} deg apart"
    )
    if turn > 120:
        return (
            f"{where}, past what one segment of the rod represents (a hook bent or wound up "
            "against its motor?): resolve it finer (discretization.hook_ds) or check the scene"
        )
    return f"{where}: the rods are folding or blowing up there; check the scene, or lower solver.dt"


def _moved(model: Model, state: State, dq: np.ndarray, h: float, U, t1: float) -> State:
    """``state`` moved by the increments dq (N, 6) and tracers by h U, motors set for t1."""
    D = np.empty_like(state.D)
    rotate_frames(state.D, dq[:, 3:], 1.0, D)
    new = State(state.X + dq[:, :3], D, state.P + h * U)
    model.constrain(new, t1)
    return new
