"""SARSA(lambda), traces, Dyna planning and the exact solvers against hand-derived numbers."""

import networkx as nx
import numpy as np
import pytest

from dmgplan.control.learning import (
    DynaModel,
    EligibilityTraces,
    QTable,
    SarsaSettings,
    greedy_policy,
    rollout,
    sarsa_lambda,
    shortest_path,
    value_iteration,
)
from dmgplan.control.mdp import Outcome, TabularMDP
from dmgplan.errors import InfeasibleError, InputError


def chain(n, reward=1.0):
    """s0 -> s1 -> ... -> s_n (goal), one action "go" per state, reward on the last step."""
    table = {i: {"go": Outcome(i + 1, reward if i == n - 1 else 0.0)} for i in range(n)}
    return TabularMDP(table, 0, goals=[n])


def test_sarsa_lambda_two_step_chain_by_hand():
    # alpha 0.5, gamma 0.9, lambda 0.8 (gamma lambda = 0.72)
    # episode 1: delta_1 = 0; delta_2 = 1 with e(s0) = 0.72, e(s1) = 1 -> Q(s1) = 0.5, Q(s0) = 0.36
    res = sarsa_lambda(chain(2), 1, SarsaSettings(alpha=0.5, gamma=0.9, lam=0.8, epsilon=0.0))
    assert np.isclose(res.q[1, "go"], 0.5) and np.isclose(res.q[0, "go"], 0.36)
    # episode 2: delta_1 = 0.9 * 0.5 - 0.36 = 0.09 -> Q(s0) = 0.405; delta_2 = 0.5 -> Q(s1) = 0.75,
    # Q(s0) = 0.405 + 0.5 * 0.5 * 0.72 = 0.585
    res = sarsa_lambda(chain(2), 2, SarsaSettings(alpha=0.5, gamma=0.9, lam=0.8, epsilon=0.0))
    assert np.isclose(res.q[1, "go"], 0.75) and np.isclose(res.q[0, "go"], 0.585)
    assert list(res.steps) == [2, 2] and res.reached_goal.all() and list(res.returns) == [1.0, 1.0]
    assert [(st.state, st.next_state) for st in res.episodes[0]] == [(0, 1), (1, 2)]


@pytest.mark.parametrize("kind,expected", [("accumulating", 0.40625), ("replacing", 0.375)])
def test_traces_on_a_revisit_by_hand(kind, expected):
    # s0 -a-> s1 (r 0), s1 -b-> s0 (r 1); 3 steps, alpha 0.5, gamma 1, lambda 0.5
    # step 1: delta 0, e(s0,a) -> 0.5 after decay
    # step 2: delta 1, e = {s0a: 0.5, s1b: 1} -> Q(s0,a) = 0.25, Q(s1,b) = 0.5; decay -> {0.25, 0.5}
    # step 3: delta = 0.5 - 0.25 = 0.25; e(s0,a) = 1.25 (accumulating) or 1 (replacing)
    #         Q(s0,a) = 0.25 + 0.125 e(s0,a); Q(s1,b) = 0.5 + 0.125 * 0.5 = 0.5625
    mdp = TabularMDP({"s0": {"a": Outcome("s1", 0.0)}, "s1": {"b": Outcome("s0", 1.0)}}, "s0")
    res = sarsa_lambda(mdp, 1, SarsaSettings(alpha=0.5, gamma=1.0, lam=0.5, epsilon=0.0, traces=kind, max_steps=3))
    assert np.isclose(res.q["s0", "a"], expected)
    assert np.isclose(res.q["s1", "b"], 0.5625)
    assert res.steps[0] == 3 and not res.reached_goal[0]


def test_eligibility_traces_visit_and_decay():
    acc = EligibilityTraces("accumulating", decay=0.5)
    acc.visit("s", "a")
    acc.decay()
    acc.visit("s", "a")
    assert acc["s", "a"] == 1.5
    rep = EligibilityTraces("replacing", decay=0.5)
    rep.visit("s", "b", ("a", "b"))
    rep.visit("s", "a", ("a", "b"))
    assert rep["s", "a"] == 1.0 and rep["s", "b"] == 0.0  # other actions of s cleared
    with pytest.raises(InputError):
        EligibilityTraces("dutch")


def test_seeded_learning_is_reproducible():
    mdp = TabularMDP({0: {"l": Outcome(0), "r": Outcome(1)}, 1: {"l": Outcome(0), "r": Outcome(2, 1.0)}}, 0,
                     goals=[2])
    a = sarsa_lambda(mdp, 30, SarsaSettings(epsilon=0.3), seed=7)
    b = sarsa_lambda(mdp, 30, SarsaSettings(epsilon=0.3), seed=7)
    assert a.q.table == b.q.table and list(a.steps) == list(b.steps)
    assert rollout(mdp, greedy_policy(a.q, mdp)).actions == ("r", "r")


def test_dyna_planning_propagates_the_reward_backwards():
    # lambda 0, no planning: after one episode only the last pair has learned anything
    plain = sarsa_lambda(chain(5), 1, SarsaSettings(alpha=1.0, gamma=0.9, lam=0.0, epsilon=0.0))
    assert plain.q[0, "go"] == 0.0 and plain.q[4, "go"] == 1.0
    # with Dyna-Q backups (alpha 1, deterministic model) Q(s_i) = gamma^(4 - i) exactly
    dyna = sarsa_lambda(chain(5), 1, SarsaSettings(alpha=1.0, gamma=0.9, lam=0.0, epsilon=0.0, planning_steps=400))
    assert np.allclose([dyna.q[i, "go"] for i in range(5)], 0.9 ** np.arange(4, -1, -1), atol=1e-12)
    assert len(dyna.model) == 5


def test_dyna_model_counts_outcomes():
    model = DynaModel()
    for s2 in ["x", "x", "y", "x"]:
        model.update("s", "a", Outcome(s2, 0.0))
    probs = {o.state: o.probability for o in model.outcomes("s", "a")}
    assert probs == {"x": 0.75, "y": 0.25}


def test_learning_parameters_are_checked():
    with pytest.raises(InputError):
        sarsa_lambda(chain(2), 1, SarsaSettings(alpha=0.0))
    with pytest.raises(InputError):
        sarsa_lambda(chain(2), 1, SarsaSettings(epsilon=1.5))


def test_qtable_ties_and_defaults():
    q = QTable(initial=2.0)
    assert q["s", "a"] == 2.0
    q["s", "b"] = 3.0
    assert q.best("s", ("a", "b")) == "b"
    q["s", "b"] = 2.0
    rng = np.random.default_rng(0)
    picks = {q.best("s", ("a", "b"), rng) for _ in range(50)}
    assert picks == {"a", "b"}


# -- exact solvers ----------------------------------------------------------------------------------
def test_value_iteration_prefers_the_safe_detour_by_hand():
    # risky: goal w.p. 0.5 (reward 1) else failure (0) -> Q = 0.5
    # safe: to s1 (0) then goal (1) -> Q = 0.9
    mdp = TabularMDP({
        "s0": {"risky": [Outcome("goal", 1.0, 0.5), Outcome("fail", 0.0, 0.5)], "safe": Outcome("s1")},
        "s1": {"go": Outcome("goal", 1.0)},
    }, "s0", goals=["goal"], terminals=["fail"])
    res = value_iteration(mdp, gamma=0.9)
    assert np.isclose(res.values["s0"], 0.9) and np.isclose(res.values["s1"], 1.0)
    assert np.isclose(res.q["s0", "risky"], 0.5)
    assert res.policy == {"s0": "safe", "s1": "go"}
    with pytest.raises(InputError):
        value_iteration(mdp, gamma=1.0)


def grid(n, blocked=()):
    """A lazily defined n x n 4-connected grid; moves into blocked cells are absent."""

    class Grid(TabularMDP):
        def __init__(self):
            super().__init__({}, (0, 0), goals=[(n - 1, n - 1)])

        def actions(self, s):
            if self.is_terminal(s):
                return ()
            out = []
            for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                t = (s[0] + d[0], s[1] + d[1])
                if 0 <= t[0] < n and 0 <= t[1] < n and t not in blocked:
                    out.append(d)
            return tuple(out)

        def outcomes(self, s, a):
            return (Outcome((s[0] + a[0], s[1] + a[1])),)

    return Grid()


def test_shortest_path_matches_networkx_dijkstra():
    rng = np.random.default_rng(4)
    n = 12
    blocked = {tuple(c) for c in rng.integers(0, n, size=(30, 2)) if tuple(c) not in ((0, 0), (n - 1, n - 1))}
    mdp = grid(n, blocked)
    weights = rng.uniform(0.5, 2.0, size=(n, n))

    def cost(s, a, s2):
        return float(weights[s2])

    res = shortest_path(mdp, cost=cost)
    g = nx.DiGraph()
    for i in range(n):
        for j in range(n):
            for a in mdp.actions((i, j)):
                s2 = (i + a[0], j + a[1])
                g.add_edge((i, j), s2, weight=weights[s2])
    expected = nx.dijkstra_path_length(g, (0, 0), (n - 1, n - 1))
    assert np.isclose(res.cost, expected)
    assert res.states[0] == (0, 0) and res.states[-1] == (n - 1, n - 1)
    assert np.isclose(sum(weights[s] for s in res.states[1:]), res.cost)
    # A* with the admissible Manhattan bound (0.5 per cell) finds the same cost with fewer expansions
    astar = shortest_path(mdp, cost=cost, heuristic=lambda s: 0.5 * ((n - 1 - s[0]) + (n - 1 - s[1])))
    assert np.isclose(astar.cost, expected) and astar.expanded <= res.expanded


def test_shortest_path_errors():
    walled = grid(4, blocked={(0, 1), (1, 0)})
    with pytest.raises(InfeasibleError):
        shortest_path(walled)
    with pytest.raises(InputError):
        shortest_path(grid(30), max_expansions=10)
    coin = TabularMDP({"s": {"a": [Outcome("g", 1.0, 0.5), Outcome("s", 0.0, 0.5)]}}, "s", goals=["g"])
    with pytest.raises(InputError):
        shortest_path(coin)


def test_a_warm_start_table_is_left_as_it_is():
    # one episode on the 2-step chain from a table holding Q(0, go) = 0.25: the result learns from it
    # (by hand: delta at step 1 = 0.9 * 0 - 0.25, so Q(0, go) becomes 0.25 - 0.5 * 0.25 = 0.125 at
    # alpha 0.5, lambda 0, before the reward at step 2 reaches it), the table given keeps 0.25
    warm = QTable(0.0)
    warm[0, "go"] = 0.25
    res = sarsa_lambda(chain(2), 1, SarsaSettings(alpha=0.5, gamma=0.9, lam=0.0, epsilon=0.0), q=warm)
    assert warm.table == {(0, "go"): 0.25}
    assert res.q[0, "go"] == pytest.approx(0.125) and res.q[1, "go"] == pytest.approx(0.5)
    assert res.q is not warm
