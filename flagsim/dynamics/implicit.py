"""Linearly implicit Euler (``solver.integrator=implicit``) and its step control.

One substep is

    y+ = y + h A^-1 f(y),    A = I - h M_c (J + contact),

f(y) the rod-fluid velocities (the full regularized Stokes sums, as Euler's) and A the
operator of :mod:`flagsim.dynamics.operator`, factored every ``refresh`` steps (and when it
is stale) and co-rotated in between.  The step is first order whatever A is (a W-method):
A's clusters decide stability, not accuracy.  The far field and everything slow stay
explicit, in f.

A cell body is lagged: its surface forces and its (U, W) come from the explicit solve of
f(y) at the substep's start (:meth:`flagsim.dynamics.rhs.Model.rates`), its pose advances
by forward Euler with them, and its motor nodes' prescribed increments carry its rigid
motion over h (:meth:`~flagsim.dynamics.rhs.Model.motor_increments`).  The motor nodes'
loads go to the body, not to their blobs, so their rows of J are zero and the operator
holds nothing of the body.  This is stable at the rod's implicit steps because what is
lagged only takes mobility away from what is implicit: the body's mobility (1/(6 pi mu a)
in translation, 1/(8 pi mu a^3) in rotation) is far below that of the hook's first free
node, which takes the stiff load of the segment joining it to the body implicitly, and the
surface's no-slip flow at a node near the body, its image, lowers the node's own mobility,
so that lagged it damps (the amplification factor of a stiff mode k stays
(1 + h k m_image) / (1 + h k m_node) with m_image < m_node).  The lag is first order in h,
as the scheme is.  A constant-torque motor is lagged the same way: it turns over the
substep at its rate at the substep's start (:func:`flagsim.model.motor.drive_acceleration`
says why its rate follows the load through a controller rather than a torque on a free
rotor, whose stiffness only an implicit row of the motor node would hold).

Step control (:class:`LinearlyImplicit`).  Which substeps are stable is found, not
predicted: it depends on how the flagella touch.  A substep whose factorization is singular,
whose solution is not finite, or which moves a point by more than ``max_move`` x eps or turns
a triad by more than ``max_turn`` rad (far past any physical motion in one substep, the
signature of a diverging step), or whose largest strain jumps (:meth:`LinearlyImplicit.
_strained`), or which pushes two flagella deep into contact (:meth:`LinearlyImplicit.
_overlapping`) is rejected: the state is kept and the substep retried.  A step map gone
unstable shows first as a sawtooth in time, the point velocities zigzagging from substep to
substep, growing (:meth:`LinearlyImplicit._watch`), or as the largest strain rising
geometrically without a zigzag (a mode past +1, :meth:`LinearlyImplicit._creeping`).  Each of
these first lets the clusters hold twice as many blocks (up to ``merge``), and only at that
cap halves the substep (:meth:`LinearlyImplicit._remedy`).  A substep shortened for a mode
is held ``hold`` substeps, then doubles, up to dt (grown clusters stay grown); one
shortened for a rejected substep, mostly a transient, only ``retry_hold``.  Below dt /
2^``max_halvings`` the run stops (:class:`BlowupError`).  Steps that saturate instead of
diverging are the blow-up guard's to catch (flagsim.simulation.guard).  Where these causes
come from and what they cost: docs/stability.md, "Step control".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from flagsim.dynamics.operator import ClusterOperator, OperatorSettings
from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.settings import check
from flagsim.dynamics.steppers import BlowupError
from flagsim.kernels.contact import close_pairs
from flagsim.kernels.rod import rotate_frames, strains, turn_segments
from flagsim.model.geometry import segment_turns
from flagsim.model.scene import Scene

# why the step control grew the clusters or halved the substep (ImplicitMemory.remedies):
# a substep that failed (singular, not finite, moved past max_move/max_turn), jumped the
# strain, overlapped two flagella, or an accepted one on which the watch saw a growing
# zigzag or the strain creeping
REMEDY_CAUSES = ("failed", "strain_jump", "overlap", "wobble", "creep")
REJECTIONS = REMEDY_CAUSES[:3]  # the causes that reject the substep


@dataclass(frozen=True)
class ImplicitControl:
    """The step controller's settings (``solver.implicit.*``; units in brackets).

    ``refresh``: steps between scheduled factorizations; ``merge``: the most blocks a
    cluster may grow to, from ``first_merge``; ``max_move`` [eps] and ``max_turn`` [rad]:
    a substep moving a point or turning a triad further is rejected; ``max_strain_jump``:
    a jump of the largest shear/stretch strain past this that is no smooth rise is rejected;
    ``max_overlap`` [D_m]: a substep pushing two flagella deeper into contact is rejected (1:
    never); ``max_halvings``: the substep may fall to dt / 2^this; ``wobble`` [eps] and
    ``wobble_steps``: the velocity zigzag that counts as a mode past -1; ``creep`` and
    ``creep_floor``: the strain growth a substep that counts as a mode past +1; ``hold`` and
    ``retry_hold``: accepted substeps a substep shortened for a mode or for a rejection is
    held before it doubles.
    """

    refresh: int = 50  # steps between scheduled factorizations
    merge: int = 16  # the most blocks a cluster grows to
    first_merge: int = 4  # the blocks a cluster starts with
    max_move: float = 2.0  # eps: a substep moving a point further is rejected
    max_turn: float = 1.0  # rad: a substep turning a triad further is rejected
    max_strain_jump: float = 0.01  # a jump of the largest strain past this, unsmooth: rejected
    max_overlap: float = 0.1  # D_m: a substep pushing flagella deeper together: rejected
    max_halvings: int = 10  # the substep may fall to dt / 2^this
    wobble: float = 1e-2  # eps: the velocity zigzag a substep that counts as a mode past -1
    wobble_steps: int = 8  # ... when it grows this many substeps in a row
    creep: float = 0.02  # the strain growth a substep that counts as a mode past +1 ...
    creep_floor: float = 0.02  # ... above this strain
    hold: int = 1000  # accepted substeps a substep shortened for a mode is held
    retry_hold: int = 30  # accepted substeps a substep shortened for a rejection is held
    # true: each segment turns exactly with its triads (kernels.rod.turn_segments); false:
    # positions advance by their increments, which stretches a spinning rod (omega h)^2 / 2
    turn_segments: bool = False

    def __post_init__(self):
        inf = math.inf
        check(self, refresh=(1, 1e9), merge=(1, 4096), first_merge=(1, 4096))
        check(self, max_move=(0, inf), max_turn=(0, inf), max_strain_jump=(0, inf))
        check(self, max_overlap=(0, 1), max_halvings=(0, 60), wobble=(0, inf))
        check(self, wobble_steps=(1, 1e9), creep=(0, inf), creep_floor=(0, inf))
        check(self, hold=(0, 1e12), retry_hold=(0, 1e12))


@dataclass
class ImplicitMemory:
    """What the controller carries from substep to substep, and what a checkpoint keeps so
    that a resumed run repeats the uninterrupted one (the factorization is not kept:
    checkpoints fall on scheduled refreshes).  Field names are the checkpoint's keys.

    ``h`` [s]: the substep in force (inf: the loop's dt); ``held_for``: accepted substeps at
    a shortened h; ``mode_h`` [s] the substep a mode set (inf: none) and ``mode_held_for``
    the accepted substeps since; ``merge``: the blocks a cluster may hold now; ``wobble``
    [eps], ``growing``, ``rate`` (N, 3) [um/s] and ``change`` (N, 3): the watch's
    (:meth:`LinearlyImplicit._watch`); ``strain_change``: the last substep's change of the
    largest strain, ``creeping``: substeps it grew by more than ``creep`` in a row; the
    run's counts: ``accepted`` and ``rejected`` substeps, ``factorizations``, ``remedies``
    by cause (``REMEDY_CAUSES``).
    """

    h: float = math.inf
    held_for: int = 0
    mode_h: float = math.inf
    mode_held_for: int = 0
    merge: int = 4
    wobble: float = 0.0
    growing: int = 0
    strain_change: float = 0.0
    creeping: int = 0
    accepted: int = 0
    rejected: int = 0
    factorizations: int = 0
    remedies: np.ndarray = field(default_factory=lambda: np.zeros(len(REMEDY_CAUSES), np.int64))
    rate: np.ndarray | None = None
    change: np.ndarray | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The fields as arrays (None ones left out), for a checkpoint."""
        return {k: np.asarray(v) for k, v in asdict(self).items() if v is not None}

    @classmethod
    def from_arrays(
        cls, memory: dict[str, np.ndarray], first_merge: int, merge_cap: int
    ) -> ImplicitMemory:
        """From :meth:`arrays` of a checkpoint (keys it lacks, from checkpoints written
        before they were kept, take their defaults; ``merge`` within this run's cap, which a
        resumed run may have lowered)."""
        m = cls(merge=first_merge)
        for name, value in memory.items():
            if name in cls.__dataclass_fields__:
                default = getattr(m, name)
                if isinstance(default, float):
                    value = float(value)
                elif isinstance(default, int):
                    value = int(value)
                setattr(m, name, value)
        m.merge = min(m.merge, merge_cap)
        return m


class LinearlyImplicit:
    """Linearly implicit Euler with the step control of the module docstring: an operator
    (:class:`ClusterOperator`, what is solved) plus this controller (when and how far)."""

    # its settings are frozen in `control` and `operator.settings`: a setting assigned to
    # the stepper by name would otherwise be silently ignored
    __slots__ = ("_jumped_at", "control", "operator", "step_state")

    def __init__(
        self,
        operator: OperatorSettings = OperatorSettings(),  # noqa: B008 - frozen
        control: ImplicitControl = ImplicitControl(),
    ):
        self.control = control
        first = min(control.first_merge, control.merge)
        self.operator = ClusterOperator(operator, first)
        self.step_state = ImplicitMemory(merge=first)
        self._jumped_at = ""  # where the last rejected try jumped the strain (for errors)

    # the run's counts, as the output writer and the progress log read them
    @property
    def h(self) -> float:
        """The substep in force (s; inf: the loop's dt)."""
        return self.step_state.h

    @property
    def accepted(self) -> int:
        return self.step_state.accepted

    @property
    def rejected(self) -> int:
        return self.step_state.rejected

    @property
    def factorizations(self) -> int:
        return self.step_state.factorizations

    @property
    def cluster_blocks(self) -> int:
        """The blocks a cluster may hold now."""
        return self.step_state.merge

    @property
    def remedies(self) -> np.ndarray:
        return self.step_state.remedies

    def memory(self) -> dict[str, np.ndarray]:
        """The controller's state as arrays, for a checkpoint."""
        return self.step_state.arrays()

    def recall(self, memory: dict[str, np.ndarray]) -> None:
        """Take up :meth:`memory` from a checkpoint."""
        c = self.control
        self.step_state = ImplicitMemory.from_arrays(memory, min(c.first_merge, c.merge), c.merge)

    def __call__(self, model: Model, state: State, t: float, dt: float) -> State:
        m, c = self.step_state, self.control
        t_end = t + dt
        # Refreshes fall on whole multiples of `refresh` steps (and on events), so a run
        # resumed from a checkpoint on such a multiple factors where the uninterrupted run did.
        scheduled = round(t / dt) % c.refresh == 0
        m.h = min(m.h, dt)
        while t < t_end - 1e-9 * dt:
            self._jumped_at = ""
            # the last substep lands on t_end; one that rounding alone makes shorter than
            # h would refactor the matrix for nothing
            h = m.h if t + m.h < t_end + 1e-9 * dt else t_end - t
            dq, U, carried = self._solve(model, state, t, h, scheduled)
            scheduled = False
            new = (
                None
                if dq is None
                else moved(model, state, dq, h, U, t + h, c.turn_segments, carried)
            )
            jumped, before, after = (False, 0.0, 0.0) if new is None else self._strained(model, new)
            cause = (
                "failed" if new is None
                else "strain_jump" if jumped
                else "overlap" if self._overlapping(model, state, new)
                else ""
            )  # fmt: skip
            if cause:
                m.rejected += 1
                self._count(cause)
                self.operator.invalidate()
                self._remedy(h, t, dt, mode=False)
                continue
            wobbling = self._watch(dq, h, model.scene.eps)
            creeping = self._creeping(before, after)
            if wobbling or creeping:
                self._count("wobble" if wobbling else "creep")
                self._remedy(h, t, dt, mode=True)  # the mode is still small: keep this substep
            state = new
            t += h
            m.strain_change = after - before
            m.accepted += 1
            self._lengthen(dt)
        return state

    def _solve(self, model: Model, state: State, t: float, h: float, scheduled: bool):
        """Increments (N, 6) (None if it fails), tracer velocities and what the state
        carries beside its nodes at its end (:meth:`Model.advanced`) of one substep."""
        rhs, U, carried = explicit_part(model, state, t, h)
        op = self.operator
        if scheduled or op.stale(state, h):
            op.cluster_blocks = self.step_state.merge
            op.factor(model, state, h)
            self.step_state.factorizations += 1
        if not op.factored:
            return None, U, carried
        before = op.factorizations
        dq = op.solve(model, state, rhs, model.pairs)
        self.step_state.factorizations += op.factorizations - before  # a full contact basis's
        return (dq if dq is not None and self._acceptable(dq, model) else None), U, carried

    def _acceptable(self, dq: np.ndarray, model: Model) -> bool:
        if not np.isfinite(dq).all():
            return False
        move = np.abs(dq[:, :3]).max(initial=0.0) / model.scene.eps
        turn = np.sqrt((dq[:, 3:] ** 2).sum(axis=1)).max(initial=0.0)
        return move <= self.control.max_move and turn <= self.control.max_turn

    def _strained(self, model: Model, new: State) -> tuple[bool, float, float]:
        """Whether the substep to ``new`` raised the largest shear/stretch strain by more
        than ``max_strain_jump`` where that is no smooth rise (the watch sees the point
        velocities zigzag, growing, two substeps in a row, or the last substep lowered it),
        and that strain before and after.  Two modes of the step map outrun the watch: one
        that doubles a substep (a contact pair whose relative motion is half explicit), and
        one that oscillates over several substeps, so the velocities never zigzag (a hook a
        point motor shears, docs/modelling.md, "A hook sheared by its own motor").
        Physical strains change by ~1e-4 a substep, and by up to 0.03 a substep, rising
        smoothly, as a coarse rod relaxes from far out of equilibrium."""
        sc = model.scene
        omega, sigma = np.empty_like(model.omega), np.empty_like(model.sigma)
        strains(new.X, new.D, sc.seg, sc.ds, omega, sigma)
        before = np.abs(model.sigma).max(initial=0.0)  # of the state the substep left
        change = np.abs(sigma).max(initial=0.0) - before
        unsmooth = self.step_state.growing >= 2 or self.step_state.strain_change < 0
        jumped = bool(unsmooth and not change <= self.control.max_strain_jump)
        self._jumped_at = _where_strained(sc, new, sigma) if jumped else ""
        return jumped, float(before), before + change

    def _creeping(self, before: float, after: float) -> bool:
        """Whether the largest shear/stretch strain has grown by more than ``creep`` a
        substep, past ``creep_floor``, ``wobble_steps`` substeps in a row: a mode of the step
        map beyond +1, which grows without the zigzag :meth:`_watch` looks for.  Physical
        strains stay below 5e-3 in a bundle and grow far slower than 1 % a substep."""
        m, c = self.step_state, self.control
        grew = after > c.creep_floor and after > (1.0 + c.creep) * before
        m.creeping = m.creeping + 1 if grew else 0
        return m.creeping >= c.wobble_steps

    def _overlapping(self, model: Model, state: State, new: State) -> bool:
        """Whether the substep to ``new`` pushed points of two flagella deeper into contact
        than ``max_overlap`` x D_m where they were not that deep before, or brought new
        pairs within D_m whose depths add up to more than that.  Contacts under load sit
        within 0.5 % of D_m; a substep that brings a new stretch of two flagella together is
        explicit in their repulsion, and one that brings many pairs deep inside D_m at once
        strains the rods there far past physics (docs/stability.md, "Step control")."""
        sc = model.scene
        limit = self.control.max_overlap
        if sc.n_flagella < 2 or limit >= 1:
            return False
        dm = sc.contact.distance
        close = close_pairs(new.X, sc.owner, dm)
        if not close.shape[0]:
            return False
        i, j = close.T
        inside = 1.0 - np.linalg.norm(new.X[i] - new.X[j], axis=1) / dm  # depth, in D_m
        was = 1.0 - np.linalg.norm(state.X[i] - state.X[j], axis=1) / dm
        deeper = (inside > limit) & (was < limit)
        return bool(deeper.any() or inside[was <= 0].sum() > limit)

    def _watch(self, dq: np.ndarray, h: float, eps: float) -> bool:
        """Whether the step map has a mode past -1 at h: True once the point velocities
        have zigzagged in time, growing, ``wobble_steps`` substeps in a row.  The jump
        between substeps, 0.5 h max |v_n - v_n-1| / eps (h^2 y''/2, the local error of a
        first-order step), must pass ``wobble``, grow, and reverse direction at its node.
        A smooth solution's jump is ~1e-5, a refresh's or a new contact's < 1e-2 and gone
        the next substep; contacts coming and going in a tight bundle keep it near 1e-3
        (docs/stability.md, "Step control")."""
        m = self.step_state
        rate = dq[:, :3] / h
        if m.rate is not None and m.rate.shape == rate.shape:
            change = rate - m.rate
            size = np.sqrt((change**2).sum(axis=1))
            k = int(size.argmax())
            jump = 0.5 * h * size[k] / eps
            reversed_ = m.change is not None and change[k] @ m.change[k] < 0
            grew = jump > self.control.wobble and jump > m.wobble and reversed_
            m.growing = m.growing + 1 if grew else 0
            m.wobble, m.change = jump, change
        m.rate = rate
        return m.growing >= self.control.wobble_steps

    def _remedy(self, h: float, t: float, dt: float, mode: bool) -> None:
        """The step map is past -1 here, or a substep failed: first let clusters hold twice
        as many blocks (up to ``merge``; refactored at once), and only at that cap halve
        the substep.  Bigger clusters cost more a factorization, so they are taken where
        needed, not always; once grown they stay (a bundle lasts).  ``mode``: for a mode
        (held ``hold`` substeps), else for a rejected substep (``retry_hold``)."""
        m = self.step_state
        if m.merge < self.control.merge:
            m.merge = min(2 * m.merge, self.control.merge)
            m.growing = m.creeping = 0
            self.operator.invalidate()
        else:
            self._shorten(h, t, dt)
            if mode:
                m.mode_h, m.mode_held_for = m.h, 0

    def _count(self, cause: str) -> None:
        self.step_state.remedies[REMEDY_CAUSES.index(cause)] += 1

    def _shorten(self, h: float, t: float, dt: float) -> None:
        m = self.step_state
        m.h, m.held_for, m.growing, m.creeping = h / 2, 0, 0, 0
        halvings = self.control.max_halvings
        if m.h < dt / 2**halvings:
            why = self._jumped_at or (
                "the rods are folding or blowing up there; check the scene, or lower solver.dt"
            )
            raise BlowupError(
                f"the implicit step failed at t = {t:.6g} s even at a substep of "
                f"{h:.3g} s (dt / 2^{halvings}): {why}"
            )

    def _lengthen(self, dt: float) -> None:
        """After an accepted substep: a shortened substep doubles once held long enough,
        ``retry_hold`` substeps below the substep a mode set, ``hold`` at it, counted from
        the mode's shortening through any rejection's since (restarted by each, the hold of
        a mode in a bundle, where rejections come every few hundred substeps, would never
        end)."""
        m, c = self.step_state, self.control
        if m.h >= dt:
            return
        m.held_for += 1
        m.mode_held_for += 1
        if m.h < m.mode_h:
            if m.held_for >= c.retry_hold:
                m.h, m.held_for = 2 * m.h, 0
        elif m.mode_held_for >= c.hold:
            m.h = m.mode_h = 2 * m.h
            m.held_for = m.mode_held_for = 0


def _where_strained(sc: Scene, state: State, sigma: np.ndarray) -> str:
    """Where ``state``'s largest shear/stretch strain ``sigma`` (S, 3) sits, and why, in
    words.  A jump that no shorter substep removes is a segment whose two triads have
    turned about 180 deg apart, where the discrete strain changes branch: past what one
    segment of the rod represents (a coarse hook bent and wound against its motor by its
    neighbour's flow)."""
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


def explicit_part(model: Model, state: State, t: float, h: float) -> tuple[np.ndarray, ...]:
    """What a substep of ``h`` (s) from ``state`` at ``t`` takes from f(y): the right-hand
    side h f (N, 6) with the motor nodes' prescribed increments in their rows, the tracers'
    velocities (T, 3) um/s, and what the state carries beside its nodes at the substep's
    end (:meth:`Model.advanced`: the body's pose, the torque motors' drive)."""
    rates = model.rates(state, t)
    rhs = h * np.hstack([rates.V, rates.W])
    nodes, motor = model.motor_increments(t, t + h, state, rates.carried)
    rhs[nodes] = motor
    return rhs, rates.U, model.advanced(state, rates.carried, h)


def moved(
    model: Model,
    state: State,
    dq: np.ndarray,
    h: float,
    U,
    t1: float,
    turn: bool = False,
    carried: dict | None = None,
) -> State:
    """``state`` moved by the increments dq (N, 6), its segments turned with the triads if
    ``turn`` (turn_segments), tracers by h U, what it carries beside its nodes to
    ``carried`` (:meth:`Model.advanced`; None: as they are), motors set for t1."""
    D = np.empty_like(state.D)
    rotate_frames(state.D, dq[:, 3:], 1.0, D)
    if turn:
        X = np.empty_like(state.X)
        turn_segments(state.X, dq, model.scene.offsets, X)
    else:
        X = state.X + dq[:, :3]
    kept = {"body": state.body, "drive": state.drive} if carried is None else carried
    new = State(X, D, state.P + h * U, **kept)
    model.constrain(new, t1)
    return new


def implicit_stepper(**settings) -> LinearlyImplicit:
    """A :class:`LinearlyImplicit` with the named fields of :class:`OperatorSettings` and
    :class:`ImplicitControl` set (the rest at their defaults)."""
    ours = {
        name: {k: settings.pop(k) for k in list(settings) if k in cls.__dataclass_fields__}
        for name, cls in (("operator", OperatorSettings), ("control", ImplicitControl))
    }
    if settings:
        raise TypeError(f"no such setting of the implicit stepper: {', '.join(settings)}")
    operator, control = OperatorSettings(**ours["operator"]), ImplicitControl(**ours["control"])
    return LinearlyImplicit(operator, control)


def with_settings(stepper: LinearlyImplicit, settings: dict) -> LinearlyImplicit:
    """A new :class:`LinearlyImplicit` with ``stepper``'s settings but those named in
    ``settings`` (values as strings or numbers, fields of :class:`OperatorSettings` or
    :class:`ImplicitControl`); a name neither has is refused."""

    def value(old, new):
        if isinstance(old, bool):
            return str(new).lower() in ("true", "1", "1.0")
        return type(old)(float(new))

    def replaced(s):
        ours = {k: value(getattr(s, k), v) for k, v in settings.items() if hasattr(s, k)}
        return dataclasses.replace(s, **ours)

    unknown = [k for k in settings if k not in OperatorSettings.__dataclass_fields__
               and k not in ImplicitControl.__dataclass_fields__]  # fmt: skip
    if unknown:
        raise ValueError(f"the implicit stepper has no setting {unknown[0]!r}")
    return LinearlyImplicit(replaced(stepper.operator.settings), replaced(stepper.control))


def held_step(
    model: Model, start: State, t: float, dt: float, **settings
) -> Callable[[State], State]:
    """One linearly implicit step of ``dt`` (s) from time ``t`` with the operator factored
    at ``start`` and held there, as between refreshes: State -> State (``settings``: as
    :func:`implicit_stepper`'s; clusters of ``first_merge`` blocks, not grown)."""
    settings.setdefault("first_merge", settings.get("merge", 16))
    operator = implicit_stepper(**settings).operator
    operator.prepare(model)
    model.rates(start, t)
    operator.factor(model, start, dt)

    def step(y: State) -> State:
        rhs, U, carried = explicit_part(model, y, t, dt)
        dq = operator.solve(model, y, rhs, model.pairs)
        return moved(model, y, dq, dt, U, t + dt, carried=carried)

    return step
