"""Controllers, the subject-to operator (MG eq. 3, chained) and descent."""

import numpy as np
import pytest

from dmgplan.control.composite import (
    Controller,
    Resources,
    concurrent,
    descend,
    descent_step,
    potential_below,
    subject_to,
)
from dmgplan.control.potentials import (
    ContactPotential,
    GraspPotential,
    KinematicPotential,
    MotionPotential,
    SphereContacts,
    nullspace_projector,
)
from dmgplan.errors import InputError

# two hands as points in the plane around a disc of radius 1 at the origin: q = (l_x, l_y, r_x, r_y)
RES = Resources.of(l=[0, 1], r=[2, 3])
GRASP = GraspPotential([SphereContacts([0.0, 0.0], [[0, 1], [2, 3]])])
CONTACT = ContactPotential.on_sphere([0.0, 0.0], 1.0, [[0, 1], [2, 3]])
REACH_L = MotionPotential([0.4, 1.5], index=[0, 1])


def random_configurations(n=5, seed=3):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        t = rng.uniform(0, 2 * np.pi, size=2)
        r = rng.uniform(0.8, 1.3, size=2)
        out.append(np.array([r[0] * np.cos(t[0]), r[0] * np.sin(t[0]), r[1] * np.cos(t[1]), r[1] * np.sin(t[1])]))
    return out


def first_order_change(pot, q, dq, h=1e-6):
    """(eps(q - h u) - eps(q)) / h along u = dq / |dq|, by finite differences: -g . u + O(h)."""
    u = dq / np.linalg.norm(dq)
    return (pot.value(q - h * u) - pot.value(q)) / h


# -- notation ---------------------------------------------------------------------------------------
def test_notation_of_table1():
    g_lr = Controller("g", "l,r", "l,r")
    assert (g_lr << Controller("c", "l,r", "l,r")).notation() == "Φg|l,r(l,r) < Φc|l,r"
    assert (Controller("g", "r", "r,g") << g_lr).notation() == "Φg|r(r,g) < Φg|l,r(l,r)"
    assert (Controller("c", "l", "l") << Controller("g", "r", "r,g")).notation() == "Φc|l < Φg|r(r,g)"
    assert (Controller("m", "r", "ref") << Controller("g", "r", "r,g")).notation(ascii=True) == \
        "Phi_m|r(ref) < Phi_g|r(r,g)"
    assert (Controller("k", "l") & Controller("m", "r", "ref")).notation() == "Φk|l & Φm|r(ref)"


def test_less_than_is_refused():
    a, b = Controller("k", "l"), Controller("m", "r", "ref")
    with pytest.raises(InputError, match="<<"):
        _ = a < b
    with pytest.raises(InputError):
        Controller("g", "l", "l")  # a grasp needs a non-unitary sigma


def test_chains_are_associative():
    a, b, c = Controller("k", "l"), Controller("m", "r", "ref"), Controller("g", "l,r", "l,r")
    assert (a << b) << c == a << (b << c)
    assert [x.symbol for x in ((a << b) << c).controllers] == ["g", "m", "k"]


# -- MG eq. 3 ---------------------------------------------------------------------------------------
def test_two_levels_match_mg_eq3():
    sup, sub = RES.bind(GRASP, "l,r", "l,r"), RES.bind(REACH_L, "l", "ref")
    comp = sub << sup
    for q in random_configurations():
        g_p = GRASP.value_gradient(q)
        d_s = np.zeros(4)
        d_s[:2] = REACH_L.gradient(q)[:2]
        n_p = np.eye(4) - np.outer(g_p, g_p) / (g_p @ g_p)
        assert np.allclose(comp.direction(q), GRASP.gradient(q) + n_p @ d_s, atol=1e-9)


def test_subordinate_never_increases_superior_to_first_order():
    sup, sub = RES.bind(GRASP, "l,r", "l,r"), RES.bind(REACH_L, "l", "ref")
    for mode in ("gradient", "residual"):
        comp = subject_to(sub, sup, nullspace=mode)
        for q in random_configurations():
            c_sub = comp.contributions(q)[1]
            assert np.linalg.norm(c_sub) > 1e-3  # the subordinate does move something
            assert abs(GRASP.value_gradient(q) @ c_sub) < 1e-9
            # finite differences: the change of eps_P is O(h^2), so the quotient shrinks with h
            assert abs(first_order_change(GRASP, q, c_sub)) < 1e-4
            # without the projection the same motion does change eps_P to first order
            raw = sub.direction(q)
            assert abs(GRASP.value_gradient(q) @ raw) > 1e-3
    # residual mode keeps the net wrench itself, to first order
    comp = subject_to(sub, sup, nullspace="residual")
    q = random_configurations()[0]
    assert np.allclose(GRASP.residual_jacobian(q) @ comp.contributions(q)[1], 0.0, atol=1e-8)


def linear_reach(seed, rows=2):
    """|M q - y|^2 for a random M and y: a potential whose gradient has no special structure."""
    rng = np.random.default_rng(seed)
    m, y = rng.normal(size=(rows, 4)), rng.normal(size=rows)
    return MotionPotential(y, forward=lambda q: m @ q)


def check_strict_priority(comp, pots, qs):
    """Every level leaves every higher level's potential unchanged to first order."""
    for q in qs:
        contrib = comp.contributions(q)
        assert np.allclose(comp.direction(q), contrib.sum(axis=0))
        for i in range(1, len(pots)):
            assert np.linalg.norm(contrib[i]) > 1e-4  # the lower level does move something
            for j in range(i):
                assert abs(pots[j].value_gradient(q) @ contrib[i]) < 1e-8
                assert abs(first_order_change(pots[j], q, contrib[i])) < 1e-4


def test_chain_of_three_keeps_strict_priority():
    # C (contact, highest) > B (grasp) > A (reach with the left hand)
    c, b, a = RES.bind(CONTACT, "l,r", "l,r"), RES.bind(GRASP, "l,r", "l,r"), RES.bind(REACH_L, "l", "ref")
    comp = a << b << c
    assert comp.notation() == "Φm|l(ref) < Φg|l,r(l,r) < Φc|l,r"
    check_strict_priority(comp, [CONTACT, GRASP, REACH_L], random_configurations(8))
    # three generic potentials sharing both hands
    pots = [linear_reach(s, rows=1) for s in (10, 11, 12)]
    ctls = [RES.bind(p, "l,r", "ref") for p in pots]
    comp = ctls[2] << ctls[1] << ctls[0]
    qs = random_configurations(8, seed=5)
    check_strict_priority(comp, pots, qs)
    # the naive recursion N(J_C) (d_B + N(J_B) d_A) would let A disturb B: the check can fail
    violations = 0
    for q in qs:
        j_c, j_b = pots[0].value_gradient(q), pots[1].value_gradient(q)
        naive_a = nullspace_projector(j_c) @ nullspace_projector(j_b) @ ctls[2].direction(q)
        violations += abs(j_b @ naive_a) > 1e-3
    assert violations == len(qs)


def test_disjoint_effectors_give_plain_concurrency():
    # the left hand reaches while the right arm centres its "joints": nothing shared
    centre_r = KinematicPotential([0.5, -0.5], [2, 3])
    sup, sub = RES.bind(centre_r, "r"), RES.bind(REACH_L, "l", "ref")
    comp = sub << sup
    assert comp.is_concurrent
    both = concurrent(sub, sup)
    for q in random_configurations():
        assert np.allclose(comp.direction(q), sub.direction(q) + sup.direction(q), atol=1e-12)
        assert np.allclose(both.direction(q), comp.direction(q), atol=1e-12)
    # a grasp that reads both hands is not independent of a reach with the left hand
    assert not (sub << RES.bind(GRASP, "r", "l,r")).is_concurrent
    with pytest.raises(InputError):
        concurrent(sub, RES.bind(GRASP, "l,r", "l,r"))


def test_controller_moves_only_its_effectors():
    ctl = RES.bind(GRASP, "r", "l,r")
    q = random_configurations()[0]
    d = ctl.direction(q)
    assert np.all(d[:2] == 0.0) and np.allclose(d[2:], GRASP.gradient(q)[2:])


# -- descent ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["gradient", "residual"])
def test_grasp_subject_to_contact_converges_to_antipodal_contacts(mode):
    comp = subject_to(RES.bind(GRASP, "l,r", "l,r"), RES.bind(CONTACT, "l,r", "l,r"), nullspace=mode)
    q0 = np.array([1.1 * np.cos(0.4), 1.1 * np.sin(0.4), 0.95 * np.cos(2.0), 0.95 * np.sin(2.0)])
    res = descend(comp, q0, gain=0.1, max_iter=3000, tol=1e-9)
    assert res.converged
    q = res.q
    assert GRASP.value(q) < 1e-10  # wrench closure: the normals cancel
    assert CONTACT.value(q) < 1e-10  # both contacts back on the surface
    assert np.isclose(q[:2] @ q[2:], -1.0, atol=1e-5)  # antipodal points on the unit circle
    assert res.values.shape == (res.iterations + 1, 2)
    # the superior (contact) values never increase noticeably along the way
    assert np.all(np.diff(res.values[:, 0]) < 1e-6)


def test_descend_with_a_predicate_and_a_budget():
    ctl = RES.bind(REACH_L, "l", "ref")
    res = descend(ctl, np.zeros(4), gain=0.25, converged=potential_below(ctl, 1e-6))
    assert res.converged and REACH_L.value(res.q) <= 1e-6
    # gain 0.25 halves the error each step: |e_k|^2 = 0.5^(2k) |e_0|^2
    assert res.iterations == int(np.ceil(np.log(1e-6 / REACH_L.value(np.zeros(4))) / np.log(0.25)))
    # one step of length clipped to 0.1, towards the goal (0.4, 1.5)
    q1 = descent_step(ctl, np.zeros(4), gain=1.0, max_step=0.1)
    assert np.allclose(q1, np.r_[0.1 * np.array([0.4, 1.5]) / np.hypot(0.4, 1.5), 0.0, 0.0])
    short = descend(ctl, np.zeros(4), gain=0.01, max_iter=5)
    assert not short.converged and short.iterations == 5 and short.trajectory.shape == (6, 4)


def test_symbolic_and_badly_bound_controllers_raise():
    with pytest.raises(InputError):
        Controller("g", "l,r", "l,r").value(np.zeros(4))
    with pytest.raises(InputError):
        RES.bind(GRASP, "x", "l,r")
    with pytest.raises(InputError):
        Resources.of(l=[0, 1], r=[1, 2])
    other = Resources.of(l=[0, 1], r=[2, 3], g=[])
    with pytest.raises(InputError):
        RES.bind(GRASP, "l,r", "l,r") << other.bind(CONTACT, "l,r", "l,r")
