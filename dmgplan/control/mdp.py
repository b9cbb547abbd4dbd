"""Finite MDPs, grasp MDPs over convergence bits, and the pruning rule (MG 2, 5; docs/theory.md#tray-gaits).

A :class:`FiniteMDP` has hashable states and actions that are enumerated lazily from the initial
state: nothing needs the whole state set, so a large product graph (two grippers' DMG nodes) can
implement it. Learning (:mod:`dmgplan.control.learning`) needs :meth:`~FiniteMDP.initial_state`,
:meth:`~FiniteMDP.actions`, :meth:`~FiniteMDP.sample` and :meth:`~FiniteMDP.is_terminal`; the exact
solvers also read :meth:`~FiniteMDP.outcomes`.

A :class:`GraspMDP` is the paper's: a state is the vector of convergence bits of the grasp
potentials, i.e. which wrench-closure conditions hold (:class:`GraspState`), plus any task bits;
actions are composite controllers. :func:`prune` removes actions by a predicate; the paper's rule
(MG 5, "remove every action that does not maintain at least one wrench-closure condition that
holds") is :func:`closure_pruning_rule`, generic over what "holds" and "maintains" mean, and
:func:`keeps_closure` for composite controllers.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from dmgplan.control.composite import Composite, Controller
from dmgplan.errors import InputError

State = Hashable
Action = Hashable
Condition = frozenset  # a wrench-closure condition: the set of resources in closure, e.g. {"l", "r"}


@dataclass(frozen=True)
class Outcome:
    """One possible result of an action.

    Attributes
    ----------
    state : hashable
        Next state.
    reward : float
        Reward of the transition.
    probability : float
        Probability of this outcome, in (0, 1].
    """

    state: State
    reward: float = 0.0
    probability: float = 1.0


class FiniteMDP(ABC):
    """A finite MDP with hashable states, explored lazily from :meth:`initial_state`."""

    @abstractmethod
    def initial_state(self) -> State:
        """The state every episode starts in."""

    @abstractmethod
    def actions(self, state: State) -> tuple[Action, ...]:
        """Actions available in ``state``, in a fixed order (empty in a terminal state)."""

    @abstractmethod
    def outcomes(self, state: State, action: Action) -> tuple[Outcome, ...]:
        """Transition model: the outcomes of ``action`` in ``state``; probabilities sum to 1."""

    def is_terminal(self, state: State) -> bool:
        """Whether an episode ends on reaching ``state``."""
        return False

    def is_goal(self, state: State) -> bool:
        """Whether ``state`` is a goal (a terminal state the task wants)."""
        return False

    def sample(self, state: State, action: Action, rng: np.random.Generator) -> Outcome:
        """Draw one outcome of ``action`` in ``state`` with the generator ``rng``."""
        outs = self.outcomes(state, action)
        if len(outs) == 1:
            return outs[0]
        p = np.array([o.probability for o in outs], dtype=float)
        return outs[int(rng.choice(len(outs), p=p / p.sum()))]


def _check_outcomes(outs: Sequence[Outcome], where: str) -> tuple[Outcome, ...]:
    outs = tuple(outs)
    if not outs:
        raise InputError(f"{where}: an action needs at least one outcome")
    p = np.array([o.probability for o in outs], dtype=float)
    if np.any(p <= 0.0) or abs(p.sum() - 1.0) > 1e-9:
        raise InputError(f"{where}: outcome probabilities must be > 0 and sum to 1, got {p.tolist()}")
    return outs


class TabularMDP(FiniteMDP):
    """An MDP given as a table.

    Parameters
    ----------
    transitions : mapping
        ``{state: {action: Outcome or [Outcome, ...]}}``. A state without an entry has no actions.
    initial : hashable
        Initial state.
    goals, terminals : iterable of hashable
        Goal states (terminal) and other terminal states.
    """

    def __init__(self, transitions: Mapping[State, Mapping[Action, Outcome | Sequence[Outcome]]], initial: State,
                 goals: Iterable[State] = (), terminals: Iterable[State] = ()):
        self._table: dict[State, dict[Action, tuple[Outcome, ...]]] = {}
        for s, acts in transitions.items():
            row = {}
            for a, outs in acts.items():
                outs = (outs,) if isinstance(outs, Outcome) else outs
                row[a] = _check_outcomes(outs, f"state {s!r}, action {a!r}")
            self._table[s] = row
        self._initial = initial
        self._goals = frozenset(goals)
        self._terminals = frozenset(terminals) | self._goals

    def initial_state(self) -> State:
        return self._initial

    def actions(self, state: State) -> tuple[Action, ...]:
        if state in self._terminals:
            return ()
        return tuple(self._table.get(state, {}))

    def outcomes(self, state: State, action: Action) -> tuple[Outcome, ...]:
        try:
            return self._table[state][action]
        except KeyError:
            raise InputError(f"action {action!r} is not available in state {state!r}") from None

    def is_terminal(self, state: State) -> bool:
        return state in self._terminals

    def is_goal(self, state: State) -> bool:
        return state in self._goals


class PrunedMDP(FiniteMDP):
    """``base`` with the actions for which ``keep(state, action)`` is false removed (cached per state).

    Other attributes are read from ``base``.
    """

    def __init__(self, base: FiniteMDP, keep: Callable[[State, Action], bool]):
        self.base = base
        self.keep = keep
        self._cache: dict[State, tuple[Action, ...]] = {}

    def __getattr__(self, name):
        if name == "base":
            raise AttributeError(name)
        return getattr(self.base, name)

    def initial_state(self) -> State:
        return self.base.initial_state()

    def actions(self, state: State) -> tuple[Action, ...]:
        got = self._cache.get(state)
        if got is None:
            got = tuple(a for a in self.base.actions(state) if self.keep(state, a))
            self._cache[state] = got
        return got

    def removed(self, state: State) -> tuple[Action, ...]:
        """Actions of ``base`` the predicate removes in ``state``."""
        kept = set(self.actions(state))
        return tuple(a for a in self.base.actions(state) if a not in kept)

    def outcomes(self, state: State, action: Action) -> tuple[Outcome, ...]:
        return self.base.outcomes(state, action)

    def is_terminal(self, state: State) -> bool:
        return self.base.is_terminal(state)

    def is_goal(self, state: State) -> bool:
        return self.base.is_goal(state)


def prune(mdp: FiniteMDP, keep: Callable[[State, Action], bool]) -> PrunedMDP:
    """Remove, in every state, the actions for which ``keep(state, action)`` is false."""
    return PrunedMDP(mdp, keep)


def closure_pruning_rule(held: Callable[[State], Iterable[Hashable]],
                         maintained: Callable[[State, Action], Iterable[Hashable]],
                         keep_when_none_hold: bool = True) -> Callable[[State, Action], bool]:
    """The pruning rule of MG 5 as a predicate for :func:`prune`.

    "For every state, actions that do not maintain at least one wrench closure condition asserted
    in that state are pruned": keep ``a`` in ``s`` iff ``held(s)`` and ``maintained(s, a)`` share a
    condition.

    Parameters
    ----------
    held : callable
        ``state -> conditions that hold`` (e.g. ``{(1, 2)}`` when both arms are within limits).
    maintained : callable
        ``(state, action) -> conditions the action keeps`` (e.g. ``{(1, 2)}`` when a slide keeps both
        arms within limits along its whole path).
    keep_when_none_hold : bool
        In a state where no condition holds there is nothing to maintain; True (default) keeps every
        action there, False removes them all.

    Returns
    -------
    callable
        ``keep(state, action) -> bool``.
    """

    def keep(state, action) -> bool:
        h = set(held(state))
        if not h:
            return keep_when_none_hold
        return not h.isdisjoint(maintained(state, action))

    return keep


# --------------------------------------------------------------------------------------------------
# grasp states and the structural maintenance rule
# --------------------------------------------------------------------------------------------------
def condition(*resources: str) -> Condition:
    """A wrench-closure condition over resources: ``condition("l", "r")`` or ``condition("l,r")``."""
    names = [n.strip() for r in resources for n in str(r).split(",") if n.strip()]
    if len(names) < 2:
        raise InputError(f"a wrench-closure condition needs two or more resources, got {names}")
    return frozenset(names)


def _resource_key(name: str):
    return (name == "g", name)  # gravity last: (l,r,g), (1,2,g)


def condition_label(cond: Iterable[str]) -> str:
    """``"(l,r)"``, ``"(r,g)"``: resources sorted, gravity last."""
    return "(" + ",".join(sorted(cond, key=_resource_key)) + ")"


@dataclass(frozen=True)
class GraspState:
    """State of a grasp MDP: which wrench-closure conditions hold, plus other convergence bits.

    Attributes
    ----------
    closures : frozenset of frozenset of str
        Conditions that hold, e.g. ``{{"l", "r"}, {"r", "g"}}``.
    flags : frozenset of str
        Other converged potentials or task bits (e.g. ``"goal"``, ``"failure"``).
    """

    closures: frozenset = frozenset()
    flags: frozenset = frozenset()

    @classmethod
    def of(cls, closures: Iterable = (), flags: Iterable[str] = ()) -> GraspState:
        """``GraspState.of(["l,r", ("r", "g")], ["goal"])``."""
        return cls(frozenset(condition(*([c] if isinstance(c, str) else c)) for c in closures), frozenset(flags))

    def holds(self, cond) -> bool:
        """Whether a condition holds in this state."""
        return frozenset(cond) in self.closures

    def __str__(self) -> str:
        conds = ",".join(sorted(condition_label(c) for c in self.closures))
        flags = "".join(f" +{f}" for f in sorted(self.flags))
        return "{" + conds + "}" + flags


def settled(controller: Controller, in_objective: bool, closures: frozenset) -> bool:
    """Whether a controller of an action is already at its equilibrium, so it moves nothing.

    A grasp controller is settled when its condition holds; a contact controller above the objective
    level only keeps contacts on the surface; motion and kinematic controllers, and a contact
    controller as the objective (it lets the grasp go to mere contact), drive their effectors.
    """
    if controller.symbol == "g":
        return controller.condition in closures
    if controller.symbol == "c":
        return not in_objective
    return False


def driven_effectors(action: Controller | Composite, closures: frozenset, settled=settled) -> frozenset[str]:
    """Effectors that ``action`` moves in a state where ``closures`` hold."""
    comp = action.as_composite()
    last = len(comp.levels) - 1
    return frozenset().union(*(c.effectors for i, level in enumerate(comp.levels) for c in level
                               if not settled(c, i == last, closures)))


def maintained_conditions(action: Controller | Composite, closures: Iterable, settled=settled) -> frozenset:
    """Conditions among ``closures`` that ``action`` maintains (MG 4.1), structurally.

    A condition is maintained when either no driven effector of the action touches its resources
    (plain concurrency), or a grasp controller of the action binds it and every level above that
    controller is settled, so the action's other motions run in its nullspace (MG eq. 3).

    Parameters
    ----------
    action : Controller or Composite
    closures : iterable of frozenset of str
        Conditions that hold.
    settled : callable, optional
        ``(controller, in_objective, closures) -> bool``; default :func:`settled`.

    Returns
    -------
    frozenset of frozenset of str
    """
    closures = frozenset(frozenset(c) for c in closures)
    comp = action.as_composite()
    driven = driven_effectors(comp, closures, settled)
    kept = {c for c in closures if not (c & driven)}
    last = len(comp.levels) - 1
    for i, level in enumerate(comp.levels):
        above_settled = all(settled(c, j == last, closures) for j in range(i) for c in comp.levels[j])
        if not above_settled:
            break
        kept.update(c.condition for c in level if c.symbol == "g" and c.condition in closures)
    return frozenset(kept)


def keeps_closure(state: GraspState, action: Controller | Composite) -> bool:
    """The MG 5 pruning rule for grasp MDPs: keep ``action`` iff it maintains a condition that holds.

    In a state where no condition holds every action is kept (nothing to maintain).
    """
    if not state.closures:
        return True
    return bool(maintained_conditions(action, state.closures))


@dataclass(frozen=True)
class EndFlags:
    """The flags that end an episode of a :class:`GraspMDP`, and the reward of reaching each.

    Attributes
    ----------
    goal, failure : str
        Flags that make a state a goal, or a failure (e.g. the object dropped); both are terminal.
    goal_reward, failure_reward : float
        Reward on entering a goal or failure state from a deterministic transition (else 0).
    """

    goal: str = "goal"
    failure: str = "failure"
    goal_reward: float = 1.0
    failure_reward: float = 0.0


class GraspMDP(FiniteMDP):
    """Grasp MDP (MG 5, Fig. 4): states are :class:`GraspState`, actions composite controllers.

    Parameters
    ----------
    actions : mapping of str to Composite, or sequence of Composite
        The action vocabulary (labels such as ``"C1"`` are kept for printing). Every action is
        available in every non-terminal state; :func:`prune_closure` applies the pruning rule.
    transition : callable
        ``(state, action) -> GraspState`` (deterministic) or a sequence of :class:`Outcome`.
    initial : GraspState
    ends : EndFlags
        The goal and failure flags (both terminal) and their rewards (default: ``"goal"`` rewarded
        1, ``"failure"`` 0).
    conditions : iterable, optional
        Order of the condition bits in :meth:`bits`.
    flags : iterable of str, optional
        Order of the flag bits in :meth:`bits`.
    self_loops : bool
        False (default): an action whose only outcome is the state it starts from (its controllers
        are converged already, or blocked) is not offered; Figure 4's arrows are the actions that
        "move the system through the space of grasp states". True offers every action.
    """

    def __init__(self, actions: Mapping[str, Composite] | Sequence[Composite],
                 transition: Callable[[GraspState, Composite], GraspState | Sequence[Outcome]],
                 initial: GraspState, *, ends: EndFlags = EndFlags(), conditions: Iterable | None = None,
                 flags: Iterable[str] | None = None, self_loops: bool = False):
        if isinstance(actions, Mapping):
            self.labels = {a.as_composite(): str(k) for k, a in actions.items()}
        else:
            self.labels = {a.as_composite(): a.as_composite().notation() for a in actions}
        if len(self.labels) == 0:
            raise InputError("a grasp MDP needs at least one action")
        self.vocabulary = tuple(self.labels)
        self.transition = transition
        self._initial = initial
        self.goal_flag, self.failure_flag = ends.goal, ends.failure
        self.goal_reward, self.failure_reward = float(ends.goal_reward), float(ends.failure_reward)
        if conditions is None:
            conds = {c.condition for a in self.vocabulary for c in a.controllers if c.symbol == "g"}
            conditions = sorted(conds, key=lambda c: sorted(map(_resource_key, c)))
        self.conditions = tuple(frozenset(c) for c in conditions)
        self.flag_names = tuple(flags or (ends.goal,))
        self.self_loops = bool(self_loops)
        self._available: dict[GraspState, tuple[Composite, ...]] = {}

    def initial_state(self) -> GraspState:
        return self._initial

    def label(self, action: Composite) -> str:
        """Label of an action (``"C1"``), or its notation."""
        return self.labels.get(action, action.notation())

    def actions(self, state: GraspState) -> tuple[Composite, ...]:
        if self.is_terminal(state):
            return ()
        if self.self_loops:
            return self.vocabulary
        got = self._available.get(state)
        if got is None:
            got = tuple(a for a in self.vocabulary if not self._is_self_loop(state, a))
            self._available[state] = got
        return got

    def _is_self_loop(self, state: GraspState, action: Composite) -> bool:
        outs = self.outcomes(state, action)
        return len(outs) == 1 and outs[0].state == state

    def outcomes(self, state: GraspState, action: Composite) -> tuple[Outcome, ...]:
        got = self.transition(state, action)
        if isinstance(got, GraspState):
            reward = self.goal_reward if self.is_goal(got) else \
                self.failure_reward if self.failure_flag in got.flags else 0.0
            return (Outcome(got, reward),)
        return _check_outcomes(got, f"grasp MDP, state {state}, action {self.label(action)}")

    def is_terminal(self, state: GraspState) -> bool:
        return self.goal_flag in state.flags or self.failure_flag in state.flags

    def is_goal(self, state: GraspState) -> bool:
        return self.goal_flag in state.flags

    @property
    def bit_names(self) -> tuple[str, ...]:
        """Names of the bits of :meth:`bits`: conditions (``"(l,r)"``) then flags."""
        return tuple(condition_label(c) for c in self.conditions) + self.flag_names

    def bits(self, state: GraspState) -> tuple[int, ...]:
        """The state as a convergence-bit vector, in the order of :attr:`bit_names`."""
        return tuple(int(c in state.closures) for c in self.conditions) + \
            tuple(int(f in state.flags) for f in self.flag_names)


def prune_closure(mdp: FiniteMDP) -> PrunedMDP:
    """A grasp MDP with the MG 5 rule applied (:func:`keeps_closure`)."""
    return PrunedMDP(mdp, keeps_closure)


def convergence_state(q, conditions: Mapping, flags: Mapping[str, Controller] | None = None,
                      tol: float = 1e-6) -> GraspState:
    """Convergence bits of controllers at a configuration, as a grasp state.

    Parameters
    ----------
    q : array_like, shape (n,)
        Configuration.
    conditions : mapping
        ``{condition: controller or potential}``: the grasp potential that tests each condition.
    flags : mapping of str to controller or potential, optional
        Further potentials whose convergence bit is a flag.
    tol : float
        A potential is converged when its value is at most ``tol``.
    """
    closures = frozenset(frozenset(c) for c, ctl in conditions.items() if ctl.holds(q, tol))
    names = frozenset(f for f, ctl in (flags or {}).items() if ctl.holds(q, tol))
    return GraspState(closures, names)


def reachable_states(mdp: FiniteMDP, start: State | None = None, max_states: int = 100_000) -> list[State]:
    """States reachable from ``start`` (the initial state by default), breadth first.

    Raises
    ------
    InputError
        When more than ``max_states`` states are found (use a lazy solver instead).
    """
    start = mdp.initial_state() if start is None else start
    seen = {start}
    order = [start]
    queue = deque([start])
    while queue:
        s = queue.popleft()
        for a in mdp.actions(s):
            for o in mdp.outcomes(s, a):
                if o.state not in seen:
                    seen.add(o.state)
                    order.append(o.state)
                    if len(order) > max_states:
                        raise InputError(f"more than {max_states} reachable states; raise max_states or search lazily")
                    queue.append(o.state)
    return order
