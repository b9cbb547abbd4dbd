"""Learning and solving finite MDPs: SARSA(lambda), Dyna-style planning, exact solvers (MG 5, 6).

- :func:`sarsa_lambda`: on-line SARSA(lambda) (Sutton and Barto 1998, 7.5), epsilon-greedy with
  random tie-breaking, replacing or accumulating eligibility traces, a seeded
  ``numpy.random.Generator``; optionally, after every real step, ``planning_steps`` one-step
  Q-learning backups drawn from a model of the MDP learned on line (Dyna-Q, S&B 9.2), as in the
  paper's rotation experiment.
- :func:`value_iteration`: exact values and a greedy policy when the model is known.
- :func:`shortest_path`: Dijkstra / A* over a deterministic MDP, expanded lazily (for large product
  graphs), with the number of nodes expanded.

States and actions are any hashable objects of a :class:`~dmgplan.control.mdp.FiniteMDP`.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field

import numpy as np

from dmgplan.control.mdp import FiniteMDP, Outcome, reachable_states
from dmgplan.errors import InfeasibleError, InputError

State = Hashable
Action = Hashable
TRACE_KINDS = ("replacing", "accumulating")


def make_rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    """A ``numpy.random.Generator`` from a seed (or the generator itself)."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


class QTable:
    """Action values ``Q(s, a)``, ``initial`` for pairs not yet updated.

    Parameters
    ----------
    initial : float
        Value of unseen pairs (an optimistic value drives exploration).
    """

    def __init__(self, initial: float = 0.0):
        self.initial = float(initial)
        self.table: dict[tuple[State, Action], float] = {}

    def __getitem__(self, key: tuple[State, Action]) -> float:
        return self.table.get(key, self.initial)

    def __setitem__(self, key: tuple[State, Action], value: float) -> None:
        self.table[key] = float(value)

    def __len__(self) -> int:
        return len(self.table)

    def values(self, state: State, actions) -> np.ndarray:
        """``Q(state, a)`` for each action, shape ``(len(actions),)``."""
        return np.array([self[state, a] for a in actions], dtype=float)

    def best(self, state: State, actions, rng: np.random.Generator | None = None) -> Action:
        """Greedy action; ties go to a random one with ``rng``, else to the first."""
        if not actions:
            raise InputError(f"no action available in state {state!r}")
        v = self.values(state, actions)
        ties = np.flatnonzero(v >= v.max() - 1e-12)
        return actions[int(ties[0] if rng is None else rng.choice(ties))]

    def max(self, state: State, actions) -> float:
        """``max_a Q(state, a)`` (0 when there is no action)."""
        return float(self.values(state, actions).max()) if actions else 0.0


class EligibilityTraces:
    """Eligibility traces ``e(s, a)`` for SARSA(lambda) (S&B 7.5, 7.8).

    Parameters
    ----------
    kind : {"replacing", "accumulating"}
        Accumulating: ``e(s, a) += 1`` on a visit. Replacing: ``e(s, a) = 1`` and the traces of the
        other actions of ``s`` are cleared (S&B 7.8).
    decay : float
        ``gamma * lambda``, applied after each update.
    cutoff : float
        Traces below this are dropped.
    """

    def __init__(self, kind: str = "replacing", decay: float = 0.9, cutoff: float = 1e-10):
        if kind not in TRACE_KINDS:
            raise InputError(f"trace kind must be one of {TRACE_KINDS}, got {kind!r}")
        self.kind = kind
        self.decay_factor = float(decay)
        self.cutoff = float(cutoff)
        self.traces: dict[tuple[State, Action], float] = {}

    def visit(self, state: State, action: Action, actions_in_state=()) -> None:
        """Mark ``(state, action)`` visited."""
        if self.kind == "accumulating":
            self.traces[state, action] = self.traces.get((state, action), 0.0) + 1.0
            return
        for b in actions_in_state:
            if b != action:
                self.traces.pop((state, b), None)
        self.traces[state, action] = 1.0

    def decay(self) -> None:
        """``e <- gamma lambda e``."""
        if self.decay_factor == 0.0:
            self.traces.clear()
            return
        self.traces = {k: v * self.decay_factor for k, v in self.traces.items() if v * self.decay_factor >= self.cutoff}

    def __getitem__(self, key: tuple[State, Action]) -> float:
        return self.traces.get(key, 0.0)

    def clear(self) -> None:
        """Drop all traces (start of an episode)."""
        self.traces.clear()


class DynaModel:
    """Model of an MDP learned on line: outcome counts per state-action pair (Dyna, S&B 9.2)."""

    def __init__(self):
        self.counts: dict[tuple[State, Action], dict[tuple[State, float], int]] = {}
        self._keys: list[tuple[State, Action]] = []

    def update(self, state: State, action: Action, outcome: Outcome) -> None:
        """Record one observed transition."""
        key = (state, action)
        row = self.counts.get(key)
        if row is None:
            row = self.counts[key] = {}
            self._keys.append(key)
        o = (outcome.state, float(outcome.reward))
        row[o] = row.get(o, 0) + 1

    def __len__(self) -> int:
        return len(self._keys)

    def sample_pair(self, rng: np.random.Generator) -> tuple[State, Action]:
        """A previously seen ``(state, action)``, uniformly."""
        return self._keys[int(rng.integers(len(self._keys)))]

    def sample_outcome(self, state: State, action: Action, rng: np.random.Generator) -> Outcome:
        """An outcome drawn from the empirical distribution of ``(state, action)``."""
        row = self.counts[state, action]
        outs = list(row)
        if len(outs) == 1:
            s2, r = outs[0]
            return Outcome(s2, r)
        n = np.array([row[o] for o in outs], dtype=float)
        s2, r = outs[int(rng.choice(len(outs), p=n / n.sum()))]
        return Outcome(s2, r, float(row[(s2, r)] / n.sum()))

    def outcomes(self, state: State, action: Action) -> tuple[Outcome, ...]:
        """Empirical outcome distribution of ``(state, action)``."""
        row = self.counts[state, action]
        total = sum(row.values())
        return tuple(Outcome(s2, r, c / total) for (s2, r), c in row.items())


@dataclass(frozen=True)
class Step:
    """One executed transition: ``(state, action) -> next_state`` with ``reward``."""

    state: State
    action: Action
    reward: float
    next_state: State


@dataclass
class LearningResult:
    """Outcome of :func:`sarsa_lambda`.

    Attributes
    ----------
    q : QTable
        Learned action values.
    steps : ndarray of int, shape (episodes,)
        Actions executed in each episode.
    returns : ndarray, shape (episodes,)
        Undiscounted reward of each episode.
    reached_goal : ndarray of bool, shape (episodes,)
        Whether each episode ended in a goal state.
    episodes : list of list of Step
        Executed transitions per episode (empty lists when not recorded).
    model : DynaModel or None
        The learned model when planning was on.
    """

    q: QTable
    steps: np.ndarray
    returns: np.ndarray
    reached_goal: np.ndarray
    episodes: list[list[Step]] = field(default_factory=list)
    model: DynaModel | None = None

    def count(self, predicate: Callable[[State, Action], bool]) -> int:
        """How many executed steps satisfy ``predicate(state, action)`` (needs recorded episodes)."""
        return sum(1 for ep in self.episodes for st in ep if predicate(st.state, st.action))


def epsilon_greedy(q: QTable, state: State, actions, epsilon: float, rng: np.random.Generator) -> Action:
    """With probability ``epsilon`` a uniformly random action, else a greedy one (random ties)."""
    if not actions:
        raise InputError(f"no action available in state {state!r}")
    if epsilon > 0.0 and rng.random() < epsilon:
        return actions[int(rng.integers(len(actions)))]
    return q.best(state, actions, rng)


@dataclass(frozen=True)
class SarsaSettings:
    """Settings of :func:`sarsa_lambda` (S&B 1998, 7.5 and 9.2).

    Attributes
    ----------
    alpha : float
        Step size, in (0, 1].
    gamma : float
        Discount, in [0, 1].
    lam : float
        Trace decay lambda, in [0, 1].
    epsilon : float
        Exploration rate of the epsilon-greedy policy, in [0, 1].
    traces : {"replacing", "accumulating"}
        Kind of eligibility trace.
    max_steps : int
        Steps per episode at most (>= 1); an episode cut there bootstraps on its last action.
    q_init : float
        Initial action value (ignored when a warm-start table is given).
    planning_steps : int
        Dyna-Q backups from the learned model after each real step (0: none).
    """

    alpha: float = 0.1
    gamma: float = 0.9
    lam: float = 0.9
    epsilon: float = 0.1
    traces: str = "replacing"
    max_steps: int = 100
    q_init: float = 0.0
    planning_steps: int = 0

    def check(self) -> None:
        """Raise :class:`InputError` naming the first setting out of its range."""
        if not 0.0 < self.alpha <= 1.0:
            raise InputError(f"alpha must be in (0, 1], got {self.alpha}")
        for name, v in (("gamma", self.gamma), ("lambda", self.lam), ("epsilon", self.epsilon)):
            if not 0.0 <= v <= 1.0:
                raise InputError(f"{name} must be in [0, 1], got {v}")
        if self.traces not in TRACE_KINDS:
            raise InputError(f"trace kind must be one of {TRACE_KINDS}, got {self.traces!r}")
        if self.max_steps < 1 or self.planning_steps < 0:
            raise InputError("max_steps must be >= 1 and planning_steps >= 0")


def _planning(q: QTable, model: DynaModel, mdp: FiniteMDP, cfg: SarsaSettings, rng: np.random.Generator) -> None:
    """``cfg.planning_steps`` Dyna-Q backups ``Q(s, a) += alpha (r + gamma max_b Q(s', b) - Q(s, a))``
    from the model."""
    for _ in range(cfg.planning_steps):
        s, a = model.sample_pair(rng)
        o = model.sample_outcome(s, a, rng)
        nxt = 0.0 if mdp.is_terminal(o.state) else q.max(o.state, mdp.actions(o.state))
        q[s, a] = q[s, a] + cfg.alpha * (o.reward + cfg.gamma * nxt - q[s, a])


@dataclass
class _Learner:
    """The state one run of :func:`sarsa_lambda` carries from episode to episode."""

    mdp: FiniteMDP
    cfg: SarsaSettings
    q: QTable
    rng: np.random.Generator
    model: DynaModel | None
    record: bool

    def episode(self) -> tuple[int, float, bool, list[Step]]:
        """Run one episode (S&B Fig. 7.12); returns its steps, return, whether it ended in a goal
        and its transitions (when recorded)."""
        mdp, cfg, q, rng = self.mdp, self.cfg, self.q, self.rng
        e = EligibilityTraces(cfg.traces, cfg.gamma * cfg.lam)
        s = mdp.initial_state()
        acts = mdp.actions(s)
        trail: list[Step] = []
        if mdp.is_terminal(s) or not acts:
            return 0, 0.0, bool(mdp.is_goal(s)), trail
        a = epsilon_greedy(q, s, acts, cfg.epsilon, rng)
        ret, steps, reached = 0.0, 0, False
        for t in range(1, cfg.max_steps + 1):
            o = mdp.sample(s, a, rng)
            s2, r = o.state, float(o.reward)
            ret += r
            if self.record:
                trail.append(Step(s, a, r, s2))
            if self.model is not None:
                self.model.update(s, a, o)
            acts2 = () if mdp.is_terminal(s2) else mdp.actions(s2)
            a2 = epsilon_greedy(q, s2, acts2, cfg.epsilon, rng) if acts2 else None
            delta = r + (cfg.gamma * q[s2, a2] if a2 is not None else 0.0) - q[s, a]
            e.visit(s, a, acts)
            for key, val in e.traces.items():
                q[key] = q[key] + cfg.alpha * delta * val
            e.decay()
            if self.model is not None:
                _planning(q, self.model, mdp, cfg, rng)
            steps = t
            if a2 is None:
                reached = bool(mdp.is_goal(s2))
                break
            s, a, acts = s2, a2, acts2
        return steps, ret, reached, trail


def sarsa_lambda(mdp: FiniteMDP, episodes: int, settings: SarsaSettings | None = None, *,
                 seed: int | np.random.Generator | None = 0, q: QTable | None = None,
                 record: bool = True) -> LearningResult:
    """Learn action values on line with SARSA(lambda) (S&B 1998, Fig. 7.12; MG 6).

    Parameters
    ----------
    mdp : FiniteMDP
        Uses ``initial_state``, ``actions``, ``sample`` and ``is_terminal``/``is_goal``.
    episodes : int
        Number of episodes (>= 0).
    settings : SarsaSettings, optional
        Step size, discount, trace decay, exploration, trace kind, episode length, initial value and
        Dyna-Q planning steps (the defaults of :class:`SarsaSettings` when None).
    seed : int or Generator or None
        Random source (fixed seed by default).
    q : QTable, optional
        Warm start: learning starts from a copy of it (the table given is left as it is).
    record : bool
        Keep every executed transition in :attr:`LearningResult.episodes`.

    Returns
    -------
    LearningResult

    Raises
    ------
    InputError
        A setting out of its range or a negative number of episodes.
    """
    cfg = settings if settings is not None else SarsaSettings()
    cfg.check()
    if episodes < 0:
        raise InputError(f"episodes must be >= 0, got {episodes}")
    if q is None:
        table = QTable(cfg.q_init)
    else:
        table = QTable(q.initial)
        table.table = dict(q.table)
    run = _Learner(mdp, cfg, table, make_rng(seed), DynaModel() if cfg.planning_steps > 0 else None, record)
    steps = np.zeros(episodes, dtype=int)
    returns = np.zeros(episodes)
    reached = np.zeros(episodes, dtype=bool)
    log: list[list[Step]] = []
    for ep in range(episodes):
        steps[ep], returns[ep], reached[ep], trail = run.episode()
        log.append(trail)
    return LearningResult(table, steps, returns, reached, log if record else [], run.model)


# --------------------------------------------------------------------------------------------------
# policies and roll-outs
# --------------------------------------------------------------------------------------------------
def greedy_policy(q: QTable, mdp: FiniteMDP) -> Callable[[State], Action]:
    """Deterministic greedy policy of ``q`` (ties to the first action in the MDP's order)."""
    return lambda s: q.best(s, mdp.actions(s))


@dataclass(frozen=True)
class Rollout:
    """States and actions of one run of a policy.

    Attributes
    ----------
    states : tuple
        Visited states, the start first (``len(actions) + 1`` of them).
    actions : tuple
        Actions taken.
    rewards : tuple of float
        Reward of each step.
    reached_goal : bool
    """

    states: tuple
    actions: tuple
    rewards: tuple
    reached_goal: bool


def rollout(mdp: FiniteMDP, policy: Callable[[State], Action], start: State | None = None,
            max_steps: int = 100, seed: int | np.random.Generator | None = 0) -> Rollout:
    """Run ``policy`` from ``start`` (the initial state) until a terminal state or ``max_steps``."""
    rng = make_rng(seed)
    s = mdp.initial_state() if start is None else start
    states, actions, rewards = [s], [], []
    for _ in range(max_steps):
        if mdp.is_terminal(s) or not mdp.actions(s):
            break
        a = policy(s)
        o = mdp.sample(s, a, rng)
        actions.append(a)
        rewards.append(float(o.reward))
        s = o.state
        states.append(s)
    return Rollout(tuple(states), tuple(actions), tuple(rewards), mdp.is_goal(s))


# --------------------------------------------------------------------------------------------------
# exact solvers
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ValueIterationResult:
    """Outcome of :func:`value_iteration`.

    Attributes
    ----------
    values : dict
        ``V(s)`` for each reachable state (0 for terminal states).
    policy : dict
        A greedy action per non-terminal state with actions.
    q : QTable
        ``Q(s, a)`` at convergence.
    iterations : int
        Sweeps performed.
    """

    values: dict
    policy: dict
    q: QTable
    iterations: int


def value_iteration(mdp: FiniteMDP, gamma: float = 0.9, tol: float = 1e-10, max_iter: int = 10_000,
                    max_states: int = 100_000) -> ValueIterationResult:
    """Bellman optimality sweeps over the states reachable from the initial state.

    ``V(s) = max_a sum_o p_o (r_o + gamma V(s'_o))``, ``V = 0`` at terminal states.

    Raises
    ------
    InputError
        When ``gamma >= 1`` (no convergence guarantee) or too many states.
    """
    if not 0.0 <= gamma < 1.0:
        raise InputError(f"value iteration needs 0 <= gamma < 1, got {gamma}")
    states = reachable_states(mdp, max_states=max_states)
    model = {s: {a: mdp.outcomes(s, a) for a in mdp.actions(s)} for s in states if not mdp.is_terminal(s)}
    v = dict.fromkeys(states, 0.0)
    sweeps = 0
    while sweeps < max_iter:
        sweeps += 1
        diff = 0.0
        for s, acts in model.items():
            if not acts:
                continue
            best = max(sum(o.probability * (o.reward + gamma * v[o.state]) for o in outs) for outs in acts.values())
            diff = max(diff, abs(best - v[s]))
            v[s] = best
        if diff <= tol:
            break
    q = QTable(0.0)
    policy = {}
    for s, acts in model.items():
        for a, outs in acts.items():
            q[s, a] = sum(o.probability * (o.reward + gamma * v[o.state]) for o in outs)
        if acts:
            policy[s] = q.best(s, tuple(acts))
    return ValueIterationResult(v, policy, q, sweeps)


@dataclass(frozen=True)
class PathResult:
    """Outcome of :func:`shortest_path`.

    Attributes
    ----------
    states : tuple
        States from the start to the goal.
    actions : tuple
        Actions between them.
    cost : float
        Total cost.
    expanded : int
        States expanded (popped and their actions enumerated).
    """

    states: tuple
    actions: tuple
    cost: float
    expanded: int


def shortest_path(mdp: FiniteMDP, start: State | None = None, *, goal: Callable[[State], bool] | None = None,
                  cost: Callable[[State, Action, State], float] | None = None,
                  heuristic: Callable[[State], float] | None = None,
                  max_expansions: int | None = None) -> PathResult:
    """Cheapest action sequence to a goal in a deterministic MDP (Dijkstra; A* with a heuristic).

    States are generated lazily through ``mdp.actions`` and ``mdp.outcomes``; terminal states that
    are not goals are not expanded.

    Parameters
    ----------
    mdp : FiniteMDP
        Every action must have a single outcome.
    start : hashable, optional
        Start state (the initial state by default).
    goal : callable, optional
        ``state -> bool``; ``mdp.is_goal`` by default.
    cost : callable, optional
        ``(state, action, next_state) -> float >= 0``; 1 per action by default.
    heuristic : callable, optional
        Consistent (monotone) lower bound of the cost to a goal, ``state -> float``.
    max_expansions : int, optional
        Give up after this many expansions.

    Raises
    ------
    InputError
        A stochastic action, a negative cost, or the expansion budget exhausted.
    InfeasibleError
        No goal is reachable.
    """
    start = mdp.initial_state() if start is None else start
    goal = goal or mdp.is_goal
    cost = cost or (lambda s, a, s2: 1.0)
    h = heuristic or (lambda s: 0.0)
    tie = itertools.count()
    best = {start: 0.0}
    parent: dict[State, tuple[State, Action]] = {}
    heap = [(h(start), next(tie), 0.0, start)]
    closed = set()
    expanded = 0
    while heap:
        _, _, g, s = heapq.heappop(heap)
        if s in closed:
            continue
        if goal(s):
            states, actions = [s], []
            while s in parent:
                s, a = parent[s]
                states.append(s)
                actions.append(a)
            return PathResult(tuple(reversed(states)), tuple(reversed(actions)), g, expanded)
        closed.add(s)
        if mdp.is_terminal(s):
            continue
        expanded += 1
        if max_expansions is not None and expanded > max_expansions:
            raise InputError(f"shortest path: no goal within {max_expansions} expansions; raise max_expansions")
        for a in mdp.actions(s):
            outs = mdp.outcomes(s, a)
            if len(outs) != 1:
                raise InputError(f"shortest path needs a deterministic MDP; action {a!r} in {s!r} has {len(outs)} outcomes")
            s2 = outs[0].state
            c = float(cost(s, a, s2))
            if c < 0:
                raise InputError(f"shortest path needs non-negative costs, got {c} for action {a!r}")
            g2 = g + c
            if s2 not in closed and g2 < best.get(s2, np.inf):
                best[s2] = g2
                parent[s2] = (s, a)
                heapq.heappush(heap, (g2 + h(s2), next(tie), g2, s2))
    raise InfeasibleError(f"no goal state is reachable from {start!r} ({expanded} states expanded)")
