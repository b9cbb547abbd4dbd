"""Finite MDPs, grasp states, the structural maintenance rule and the MG 5 pruning rule."""

import numpy as np
import pytest

from dmgplan.control.composite import Controller, Resources
from dmgplan.control.mdp import (
    GraspMDP,
    GraspState,
    Outcome,
    TabularMDP,
    closure_pruning_rule,
    condition,
    condition_label,
    convergence_state,
    driven_effectors,
    keeps_closure,
    maintained_conditions,
    prune,
    prune_closure,
    reachable_states,
)
from dmgplan.control.potentials import GraspPotential, GravityContact, SphereContacts
from dmgplan.errors import InputError

LR, LG, RG = condition("l", "r"), condition("l,g"), condition("r", "g")


def g(tau, sigma):
    return Controller("g", tau, sigma)


def c(tau):
    return Controller("c", tau, tau)


def m(tau):
    return Controller("m", tau, "ref")


C1 = g("l,r", "l,r") << c("l,r")
C2 = g("r", "r,g") << g("l,r", "l,r")
C4 = g("l,r", "l,r") << g("r", "r,g")
C7 = c("l") << g("r", "r,g")
MR = m("r") << g("r", "r,g")


def test_conditions_and_states_print_in_resource_order():
    assert condition_label(condition("g", "r")) == "(r,g)"
    assert condition_label(condition("2", "1")) == "(1,2)"
    s = GraspState.of(["l,r", ("g", "r")], ["goal"])
    assert str(s) == "{(l,r),(r,g)} +goal"
    assert s.holds(("r", "l")) and not s.holds(LG)
    with pytest.raises(InputError):
        condition("l")


def test_maintained_conditions_by_hand():
    # C2 in {(l,r)}: (l,r) is the top grasp, settled -> maintained; r is driven towards (r,g)
    assert driven_effectors(C2, {LR}) == {"r"}
    assert maintained_conditions(C2, {LR}) == {LR}
    # C4 in {(l,r)}: its top grasp (r,g) does not hold, it drives r and (l,r) is not protected
    assert maintained_conditions(C4, {LR}) == frozenset()
    # C4 in {(r,g)}: (r,g) on top; C7 in {(l,r),(r,g)}: (r,g) kept, (l,r) released
    assert maintained_conditions(C4, {RG}) == {RG}
    assert maintained_conditions(C7, {LR, RG}) == {RG}
    # a bare contact controller on l touches nothing of (r,g): kept by independence (plain concurrency)
    assert maintained_conditions(c("l").as_composite(), {RG}) == {RG}
    # a bare motion of r breaks the support it moves
    assert maintained_conditions(m("r").as_composite(), {RG}) == frozenset()
    # C1 in {(l,r)}: the contact superior only keeps contact; the converged grasp stays converged
    assert maintained_conditions(C1, {LR}) == {LR}


def test_keeps_closure_is_the_mg5_rule():
    assert keeps_closure(GraspState.of(["l,r"]), C2)
    assert not keeps_closure(GraspState.of(["l,r"]), C4)
    assert not keeps_closure(GraspState.of(["l,r"]), MR)
    assert keeps_closure(GraspState.of(["r,g"]), MR)
    # nothing holds, nothing to maintain: everything kept
    assert keeps_closure(GraspState(), MR)


def test_generic_pruning_rule_on_a_tray_like_product_state():
    # states (node of gripper 1, node of gripper 2); one condition (1,2) that holds while both arms
    # are within limits; an action slides one gripper to a neighbour node
    limit_ok = {(0, 0), (0, 1), (1, 1), (2, 1), (2, 2)}

    class Slides(TabularMDP):
        pass

    nodes = range(3)
    table = {}
    for a in nodes:
        for b in nodes:
            acts = {}
            for na in (a - 1, a + 1):
                if 0 <= na < 3:
                    acts[("1", na)] = Outcome((na, b))
            for nb in (b - 1, b + 1):
                if 0 <= nb < 3:
                    acts[("2", nb)] = Outcome((a, nb))
            table[(a, b)] = acts
    base = Slides(table, (0, 0), goals=[(2, 2)])

    def held(s):
        return {"12"} if s in limit_ok else set()

    def maintained(s, a):
        nxt = base.outcomes(s, a)[0].state
        return {"12"} if nxt in limit_ok else set()

    pruned = prune(base, closure_pruning_rule(held, maintained))
    assert set(pruned.actions((0, 0))) == {("2", 1)}  # (1, 0) exceeds a limit
    assert set(pruned.actions((1, 1))) == {("1", 0), ("1", 2)}
    assert set(pruned.removed((1, 1))) == {("2", 0), ("2", 2)}
    assert set(reachable_states(pruned)) == limit_ok
    # the opposite choice where nothing holds
    strict = prune(base, closure_pruning_rule(held, maintained, keep_when_none_hold=False))
    assert strict.actions((1, 0)) == () and pruned.actions((1, 0)) != ()


def test_grasp_mdp_bits_and_pruning():
    acts = {"C1": C1, "C2": C2, "C4": C4, "C7": C7, "Mr": MR}

    def step(s, a):
        if not keeps_closure(s, a):
            return GraspState(flags=frozenset({"failure"}))
        if a == C1 and not s.closures:
            return GraspState.of(["l,r"])
        if a == C2 and s.closures == {LR}:
            return GraspState.of(["l,r", "r,g"])
        if a == C7 and s.closures == {LR, RG}:
            return GraspState.of(["r,g"])
        if a == MR and s.closures == {RG}:
            return GraspState.of(["r,g"], ["goal"])
        return s

    mdp = GraspMDP(acts, step, GraspState(), flags=("goal", "failure"))
    assert mdp.bit_names == ("(l,r)", "(r,g)", "goal", "failure")  # conditions of the vocabulary
    full = GraspMDP(acts, step, GraspState(), conditions=(LR, LG, RG), flags=("goal", "failure"))
    assert full.bits(GraspState.of(["r,g"], ["goal"])) == (0, 0, 1, 1, 0)
    s_lr = GraspState.of(["l,r"])
    # self-loops are not offered; unsafe actions are, until pruned
    assert [full.label(a) for a in full.actions(s_lr)] == ["C2", "C4", "C7", "Mr"]
    pruned = prune_closure(full)
    assert [pruned.label(a) for a in pruned.actions(s_lr)] == ["C2"]
    assert full.outcomes(s_lr, C4)[0].state.flags == {"failure"}
    assert full.is_terminal(GraspState(flags=frozenset({"failure"})))
    assert full.outcomes(GraspState.of(["r,g"]), MR)[0].reward == 1.0
    loops = GraspMDP(acts, step, GraspState(), self_loops=True)
    assert len(loops.actions(s_lr)) == 5


def test_convergence_state_from_continuous_potentials():
    # the ball (disc) centred at the origin, the left hand at q[0:2], the right at q[2:4]
    lr = GraspPotential([SphereContacts([0, 0], [[0, 1], [2, 3]])])
    rg = GraspPotential([SphereContacts([0, 0], [[2, 3]])], gravity=GravityContact([0.0, 0.0]))
    lg = GraspPotential([SphereContacts([0, 0], [[0, 1]])], gravity=GravityContact([0.0, 0.0]))
    res = Resources.of(l=[0, 1], r=[2, 3], g=[])
    conds = {LR: res.bind(lr, "l,r", "l,r"), RG: res.bind(rg, "r", "r,g"), LG: lg}
    side_grasp = np.array([-1.0, 0.0, 1.0, 0.0])
    assert convergence_state(side_grasp, conds) == GraspState.of(["l,r"])
    on_right_palm = np.array([-1.0, 0.5, 0.0, -1.0])
    assert convergence_state(on_right_palm, conds) == GraspState.of(["r,g"])


def test_tabular_mdp_validation_and_sampling():
    with pytest.raises(InputError):
        TabularMDP({"s": {"a": [Outcome("t", 0, 0.5), Outcome("u", 0, 0.4)]}}, "s")
    mdp = TabularMDP({"s": {"a": [Outcome("t", 1.0, 0.25), Outcome("u", 0.0, 0.75)]}}, "s", goals=["t"],
                     terminals=["u"])
    rng = np.random.default_rng(0)
    hits = sum(mdp.sample("s", "a", rng).state == "t" for _ in range(4000))
    assert abs(hits / 4000 - 0.25) < 0.03
    assert mdp.actions("t") == () and mdp.is_goal("t") and mdp.is_terminal("u")
    with pytest.raises(InputError):
        mdp.outcomes("s", "b")
    with pytest.raises(InputError):
        reachable_states(TabularMDP({i: {"n": Outcome(i + 1)} for i in range(50)}, 0), max_states=10)
