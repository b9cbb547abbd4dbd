"""The control basis, grasp MDPs and learning of the Manipulation Gaits paper (MG; docs/theory.md#control-basis).

- :mod:`~dmgplan.control.potentials`: artificial potentials (grasp MG eq. 1-2, contact, motion,
  kinematic) and the nullspace projector ``N(J) = I - J^+ J``.
- :mod:`~dmgplan.control.composite`: controllers bound to resources, the "subject to" operator
  ``S << P`` (MG eq. 3, chainable with strict priority), concurrency ``A & B``, descent.
- :mod:`~dmgplan.control.mdp`: finite MDPs (lazy), grasp MDPs over convergence bits, the pruning
  rule of MG 5.
- :mod:`~dmgplan.control.learning`: SARSA(lambda) with Dyna-style planning, value iteration,
  shortest paths.
"""

from dmgplan.control.composite import (
    Composite,
    Controller,
    DescentResult,
    Resources,
    concurrent,
    descend,
    descent_step,
    potential_below,
    stationary,
    subject_to,
)
from dmgplan.control.learning import (
    DynaModel,
    EligibilityTraces,
    LearningResult,
    PathResult,
    QTable,
    Rollout,
    Step,
    ValueIterationResult,
    epsilon_greedy,
    greedy_policy,
    rollout,
    sarsa_lambda,
    shortest_path,
    value_iteration,
)
from dmgplan.control.mdp import (
    FiniteMDP,
    GraspMDP,
    GraspState,
    Outcome,
    PrunedMDP,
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
from dmgplan.control.potentials import (
    ContactPotential,
    GraspPotential,
    GravityContact,
    KinematicPotential,
    MotionPotential,
    Potential,
    QuadraticPotential,
    SphereContacts,
    nullspace_projector,
    numerical_jacobian,
    wrench,
)

__all__ = [
    "Composite", "Controller", "DescentResult", "Resources", "concurrent", "descend", "descent_step",
    "potential_below", "stationary", "subject_to",
    "DynaModel", "EligibilityTraces", "LearningResult", "PathResult", "QTable", "Rollout", "Step",
    "ValueIterationResult", "epsilon_greedy", "greedy_policy", "rollout", "sarsa_lambda", "shortest_path",
    "value_iteration",
    "FiniteMDP", "GraspMDP", "GraspState", "Outcome", "PrunedMDP", "TabularMDP", "closure_pruning_rule",
    "condition", "condition_label", "convergence_state", "driven_effectors", "keeps_closure",
    "maintained_conditions", "prune", "prune_closure", "reachable_states",
    "ContactPotential", "GraspPotential", "GravityContact", "KinematicPotential", "MotionPotential",
    "Potential", "QuadraticPotential", "SphereContacts", "nullspace_projector", "numerical_jacobian", "wrench",
]
