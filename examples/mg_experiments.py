"""The Manipulation Gaits paper's two experiments as grasp MDPs (MG 6, Fig. 4, Table 1, Fig. 5).

Resources ``{l, r, g}``: the left and right hands as virtual contacts and gravity. A state holds
the wrench-closure conditions among ``(l,r)``, ``(l,g)``, ``(r,g)`` (two hands squeezing the ball;
the ball resting on one hand against gravity), plus task flags. The actions are the arrows of
Figure 4 as we reconstruct them (the figure is not in the text; docs/gaits.md explains the choice):

======  ==============================  =============================================
label   composite controller            arrow
======  ==============================  =============================================
C1      Φg|l,r(l,r) < Φc|l,r            {} -> {(l,r)}: grasp with both hands
C2      Φg|r(r,g) < Φg|l,r(l,r)         {(l,r)} -> {(l,r),(r,g)}: right hand under it;
                                        {(l,r),(l,g)} -> {(l,r),(r,g)}: support handed over
C3      Φg|l(l,g) < Φg|l,r(l,r)         {(l,r)} -> {(l,r),(l,g)}; {(l,r),(r,g)} -> {(l,r),(l,g)}
C4      Φg|l,r(l,r) < Φg|r(r,g)         {(r,g)} -> {(l,r),(r,g)}: left hand regrasps
C5      Φg|l,r(l,r) < Φg|l(l,g)         {(l,g)} -> {(l,r),(l,g)}
C6      Φc|r < Φg|l(l,g)                {(l,r),(l,g)} -> {(l,g)}: right lets go
C7      Φc|l < Φg|r(r,g)                {(l,r),(r,g)} -> {(r,g)}: left lets go
======  ==============================  =============================================

Transitions: an action that the pruning rule removes (:func:`~dmgplan.control.mdp.keeps_closure`)
drops the ball (terminal failure); an arrow above moves between its states; every other action
changes nothing (its controllers are converged already, or they reach as far as they can and stop).

- Translation (Table 1): the ball starts resting between the hands, nothing in closure; the goal is
  80 cm to the right, which only the right arm reaches, carrying the ball alone:
  ``Mr = Φm|r(ref) < Φg|r(r,g)`` in ``{(r,g)}`` reaches it; with both hands (``Mlr``) the arms run
  out of reach, with the left (``Ml``) it is out of reach, and while the other hand still grasps
  the motion is blocked. Motion and grasp controllers without a constraint (``Φm|r(ref)``, ...)
  are also in the vocabulary, for the unpruned MDP. Optimum: C1, C2, C7, Mr (4 steps).
- Rotation by 180 degrees (Fig. 5): the ball starts held by both hands. A rotation controller
  turns it 90 degrees before the joints that turned it reach their limits: on one palm
  (``Rr = Φm|r(ref) < Φg|r(r,g)`` in ``{(r,g)}``, winding the right arm) or with both hands
  (``Rlr`` in ``{(l,r)}``, winding both); a wound arm turns no further until its kinematic
  controller re-centres it, which needs a free hand (``Kl = Φk|l < Φg|r(r,g)`` in ``{(r,g)}``).
  Optimum: 7 steps, e.g. C2, C7, Rr, C4, C3, C6, Rl.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dmgplan.control.composite import Composite, Controller
from dmgplan.control.learning import (
    LearningResult,
    SarsaSettings,
    greedy_policy,
    rollout,
    sarsa_lambda,
    shortest_path,
)
from dmgplan.control.mdp import (
    EndFlags,
    GraspMDP,
    GraspState,
    PrunedMDP,
    condition,
    keeps_closure,
    prune_closure,
)
from dmgplan.core.jsonio import atomic_write
from dmgplan.errors import InputError

RESOURCES = ("l", "r", "g")
LR, LG, RG = condition("l", "r"), condition("l", "g"), condition("r", "g")
TABLE1 = ("C1", "C2", "C7", "Mr")
FAILURE = "failure"
GOAL = "goal"


def grasp(tau: str, sigma: str) -> Controller:
    """Symbolic ``Φg|tau(sigma)``."""
    return Controller("g", tau, sigma)


def contact(tau: str) -> Controller:
    """Symbolic ``Φc|tau`` (its inputs are its own contacts)."""
    return Controller("c", tau, tau)


def motion(tau: str) -> Controller:
    """Symbolic ``Φm|tau(ref)``."""
    return Controller("m", tau, "ref")


def kinematic(tau: str) -> Controller:
    """Symbolic ``Φk|tau``."""
    return Controller("k", tau)


def regrasp_actions() -> dict[str, Composite]:
    """The Figure 4 arrows C1 to C7 (see the module docstring)."""
    return {
        "C1": grasp("l,r", "l,r") << contact("l,r"),
        "C2": grasp("r", "r,g") << grasp("l,r", "l,r"),
        "C3": grasp("l", "l,g") << grasp("l,r", "l,r"),
        "C4": grasp("l,r", "l,r") << grasp("r", "r,g"),
        "C5": grasp("l,r", "l,r") << grasp("l", "l,g"),
        "C6": contact("r") << grasp("l", "l,g"),
        "C7": contact("l") << grasp("r", "r,g"),
    }


#: closure arrows of Figure 4: (conditions before, label) -> conditions after
_ARROWS = {
    (frozenset(), "C1"): frozenset({LR}),
    (frozenset({LR}), "C2"): frozenset({LR, RG}),
    (frozenset({LR}), "C3"): frozenset({LR, LG}),
    (frozenset({LR, LG}), "C2"): frozenset({LR, RG}),
    (frozenset({LR, RG}), "C3"): frozenset({LR, LG}),
    (frozenset({RG}), "C4"): frozenset({LR, RG}),
    (frozenset({LG}), "C5"): frozenset({LR, LG}),
    (frozenset({LR, LG}), "C6"): frozenset({LG}),
    (frozenset({LR, RG}), "C7"): frozenset({RG}),
}


def translation_actions() -> dict[str, Composite]:
    """Vocabulary of the translation task: C1-C7, constrained and bare motions, bare grasps."""
    acts = regrasp_actions()
    acts.update({
        "Mlr": motion("l,r") << grasp("l,r", "l,r"),
        "Mr": motion("r") << grasp("r", "r,g"),
        "Ml": motion("l") << grasp("l", "l,g"),
    })
    for a in (motion("r"), motion("l"), motion("l,r"), grasp("r", "r,g"), grasp("l", "l,g")):
        acts[a.notation()] = a.as_composite()
    return acts


def rotation_actions() -> dict[str, Composite]:
    """Vocabulary of the rotation task: C1-C7, rotations and kinematic re-centring."""
    acts = regrasp_actions()
    acts.update({
        "Rlr": motion("l,r") << grasp("l,r", "l,r"),
        "Rr": motion("r") << grasp("r", "r,g"),
        "Rl": motion("l") << grasp("l", "l,g"),
        "Kl": kinematic("l") << grasp("r", "r,g"),
        "Kr": kinematic("r") << grasp("l", "l,g"),
    })
    return acts


def _dropped() -> GraspState:
    return GraspState(frozenset(), frozenset({FAILURE}))


def _translation_transition(labels: dict[Composite, str]):
    def step(state: GraspState, action: Composite) -> GraspState:
        if not keeps_closure(state, action):
            return _dropped()
        label = labels[action]
        after = _ARROWS.get((state.closures, label))
        if after is not None:
            return GraspState(after, state.flags)
        if label == "Mr" and state.closures == {RG}:
            return GraspState(state.closures, state.flags | {GOAL})
        return state

    return step


def _rotation_transition(labels: dict[Composite, str]):
    def turned(flags: frozenset, wound: set) -> frozenset:
        done = "turn" in flags
        return (flags - {"turn"}) | ({GOAL} if done else {"turn"}) | wound

    def step(state: GraspState, action: Composite) -> GraspState:
        if not keeps_closure(state, action):
            return _dropped()
        label, held, flags = labels[action], state.closures, state.flags
        after = _ARROWS.get((held, label))
        if after is not None:
            return GraspState(after, flags)
        if label == "Rlr" and held == {LR} and not flags & {"wound_l", "wound_r"}:
            return GraspState(held, turned(flags, {"wound_l", "wound_r"}))
        if label == "Rr" and held == {RG} and "wound_r" not in flags:
            return GraspState(held, turned(flags, {"wound_r"}))
        if label == "Rl" and held == {LG} and "wound_l" not in flags:
            return GraspState(held, turned(flags, {"wound_l"}))
        if label == "Kl" and held == {RG}:
            return GraspState(held, flags - {"wound_l"})
        if label == "Kr" and held == {LG}:
            return GraspState(held, flags - {"wound_r"})
        return state

    return step


def ball_translation_mdp(pruned: bool = True) -> GraspMDP | PrunedMDP:
    """Grasp MDP of the ball translation (MG 6, Table 1), with or without the pruning rule."""
    acts = translation_actions()
    labels = {a: k for k, a in acts.items()}
    mdp = GraspMDP(acts, _translation_transition(labels), GraspState(), ends=EndFlags(GOAL, FAILURE),
                   conditions=(LR, LG, RG), flags=(GOAL, FAILURE))
    return prune_closure(mdp) if pruned else mdp


def ball_rotation_mdp(pruned: bool = True) -> GraspMDP | PrunedMDP:
    """Grasp MDP of the 180-degree ball rotation (MG 6, Fig. 5), with or without the pruning rule."""
    acts = rotation_actions()
    labels = {a: k for k, a in acts.items()}
    mdp = GraspMDP(acts, _rotation_transition(labels), GraspState(frozenset({LR})),
                   ends=EndFlags(GOAL, FAILURE), conditions=(LR, LG, RG),
                   flags=("turn", GOAL, "wound_l", "wound_r", FAILURE))
    return prune_closure(mdp) if pruned else mdp


def format_sequence(mdp: GraspMDP | PrunedMDP, actions, ascii: bool = False) -> list[str]:
    """Lines ``"1  C1  Φg|l,r(l,r) < Φc|l,r"``, one per action, as in Table 1."""
    return [f"{i}  {mdp.label(a):<4} {a.notation(ascii)}" for i, a in enumerate(actions, start=1)]


# --------------------------------------------------------------------------------------------------
# experiment 1: translation, with and without pruning
# --------------------------------------------------------------------------------------------------
@dataclass
class TranslationResult:
    """Outcome of :func:`translation_experiment`.

    Attributes
    ----------
    sequence : tuple of Composite
        Greedy roll-out of the learned policy from the start state.
    labels : tuple of str
        Their labels (``("C1", "C2", "C7", "Mr")`` for Table 1).
    reached_goal : bool
        Whether the greedy roll-out reaches the goal.
    optimal : tuple of str
        Labels of a shortest sequence in the pruned MDP (exact solver).
    unsafe_actions : int
        Executed actions, during learning, that the pruning rule removes (each one drops the ball).
    drops : int
        Episodes that ended with the ball dropped.
    learning : LearningResult
    """

    sequence: tuple
    labels: tuple
    reached_goal: bool
    optimal: tuple
    unsafe_actions: int
    drops: int
    learning: LearningResult = field(repr=False)


def translation_experiment(*, pruned: bool = True, episodes: int = 60, max_steps: int = 15, alpha: float = 0.2,
                           gamma: float = 0.9, lam: float = 0.9, epsilon: float = 0.1, traces: str = "replacing",
                           q_init: float = 1.0, seed: int | np.random.Generator | None = 0) -> TranslationResult:
    """Learn the ball translation with SARSA(lambda) (MG 6, experiment 1).

    Parameters
    ----------
    pruned : bool
        Apply the MG 5 pruning rule (the paper's setting) or learn over the full vocabulary.
    episodes, max_steps : int
        Learning episodes and the step limit of each.
    alpha, gamma, lam, epsilon : float
        SARSA(lambda) parameters (reward 1 on reaching the goal, else 0).
    traces : {"replacing", "accumulating"}
    q_init : float
        Initial action value; a value above any return (e.g. 1) makes early exploration systematic.
    seed : int or Generator or None

    Returns
    -------
    TranslationResult
    """
    mdp = ball_translation_mdp(pruned)
    res = sarsa_lambda(mdp, episodes, SarsaSettings(alpha, gamma, lam, epsilon, traces, max_steps, q_init), seed=seed)
    run = rollout(mdp, greedy_policy(res.q, mdp), max_steps=max_steps)
    best = shortest_path(ball_translation_mdp(True))
    unsafe = res.count(lambda s, a: not keeps_closure(s, a))
    drops = sum(1 for ep in res.episodes if ep and FAILURE in ep[-1].next_state.flags)
    return TranslationResult(run.actions, tuple(mdp.label(a) for a in run.actions), run.reached_goal,
                             tuple(mdp.label(a) for a in best.actions), unsafe, drops, res)


# --------------------------------------------------------------------------------------------------
# experiment 2: rotation learning curve
# --------------------------------------------------------------------------------------------------
@dataclass
class LearningCurve:
    """Steps per episode over several learning runs (Fig. 5).

    Attributes
    ----------
    episode : ndarray of int, shape (E,)
        Episode numbers, from 1.
    steps : ndarray of int, shape (R, E)
        Actions executed in each episode of each run.
    optimal : int
        Length of the shortest action sequence (exact solver).
    max_steps : int
        Step limit of an episode.
    unsafe_actions : int
        Executed actions, over all runs, that the pruning rule removes.
    greedy_steps : ndarray of int, shape (R,)
        Length of the greedy policy's roll-out after learning, per run (``max_steps`` when it does
        not reach the goal).
    """

    episode: np.ndarray
    steps: np.ndarray
    optimal: int
    max_steps: int
    unsafe_actions: int = 0
    greedy_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def mean(self) -> np.ndarray:
        """Mean steps per episode over the runs, shape ``(E,)``."""
        return self.steps.mean(axis=0)

    @property
    def std(self) -> np.ndarray:
        """Standard deviation over the runs, shape ``(E,)``."""
        return self.steps.std(axis=0)


def rotation_learning_curve(*, episodes: int = 40, max_steps: int = 15, runs: int = 18, seed: int = 0,
                            alpha: float = 0.5, gamma: float = 0.9, lam: float = 0.9, epsilon: float = 0.05,
                            planning_steps: int = 10, traces: str = "replacing", pruned: bool = True) -> LearningCurve:
    """The rotation experiment: SARSA(lambda) with Dyna-style planning, ``runs`` independent runs.

    Parameters
    ----------
    episodes, max_steps, runs : int
        The paper's 40 episodes of at most 15 steps, averaged over 18 runs.
    seed : int
        Base seed; run i uses the i-th child of ``numpy.random.SeedSequence(seed)``.
    alpha, gamma, lam, epsilon : float
        SARSA(lambda) parameters (reward 1 on reaching 180 degrees, else 0).
    planning_steps : int
        Model-based backups per real step (the paper's on-line model; 0 turns them off).
    traces : {"replacing", "accumulating"}
    pruned : bool
        Apply the MG 5 pruning rule.

    Returns
    -------
    LearningCurve
    """
    if runs < 1 or episodes < 1:
        raise InputError("runs and episodes must be >= 1")
    mdp = ball_rotation_mdp(pruned)
    children = np.random.SeedSequence(seed).spawn(runs)
    steps = np.zeros((runs, episodes), dtype=int)
    greedy = np.zeros(runs, dtype=int)
    unsafe = 0
    for i, child in enumerate(children):
        res = sarsa_lambda(mdp, episodes, SarsaSettings(alpha, gamma, lam, epsilon, traces, max_steps,
                                                 planning_steps=planning_steps), seed=np.random.default_rng(child))
        steps[i] = res.steps
        unsafe += res.count(lambda s, a: not keeps_closure(s, a))
        run = rollout(mdp, greedy_policy(res.q, mdp), max_steps=max_steps)
        greedy[i] = len(run.actions) if run.reached_goal else max_steps
    optimal = len(shortest_path(ball_rotation_mdp(True)).actions)
    return LearningCurve(np.arange(1, episodes + 1), steps, optimal, max_steps, unsafe, greedy)


def write_learning_curve_csv(curve: LearningCurve, path) -> Path:
    """Write a learning curve as CSV: one row per episode, mean/std/min/max and every run.

    Columns: ``episode, mean_steps, std_steps, min_steps, max_steps, optimal_steps, run_01, ...``.

    Raises
    ------
    InputError
        When the file cannot be written.
    """
    path = Path(path)
    runs = curve.steps.shape[0]
    header = ["episode", "mean_steps", "std_steps", "min_steps", "max_steps", "optimal_steps"] + \
        [f"run_{i + 1:02d}" for i in range(runs)]
    fh = io.StringIO(newline="")
    w = csv.writer(fh)
    w.writerow(header)
    for j, ep in enumerate(curve.episode):
        col = curve.steps[:, j]
        w.writerow([int(ep), f"{col.mean():.4f}", f"{col.std():.4f}", int(col.min()), int(col.max()),
                    curve.optimal] + [int(v) for v in col])
    try:
        atomic_write(path, fh.getvalue())  # temp file + rename: never half a file
    except OSError as exc:
        raise InputError(f"cannot write learning curve CSV {path}: {exc.strerror or exc}") from exc
    return path


def plot_learning_curve(curve: LearningCurve, path) -> Path:
    """Save the learning curve as a PNG (needs matplotlib: ``pip install dmgplan[viz]``).

    Raises
    ------
    InputError
        When matplotlib is missing or the file cannot be written.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise InputError("plotting the learning curve needs matplotlib: pip install dmgplan[viz]") from None
    path = Path(path)
    fig = Figure(figsize=(5.0, 3.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    mean, std = curve.mean, curve.std
    ax.fill_between(curve.episode, mean - std, mean + std, alpha=0.25, linewidth=0)
    ax.plot(curve.episode, mean, marker="o", markersize=3, label=f"mean of {curve.steps.shape[0]} runs")
    ax.axhline(curve.optimal, linestyle="--", color="k", linewidth=1, label=f"optimal ({curve.optimal})")
    ax.set_xlabel("episode")
    ax.set_ylabel("control actions to goal")
    ax.set_ylim(0, curve.max_steps + 1)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    try:
        atomic_write(path, buf.getvalue())
    except OSError as exc:
        raise InputError(f"cannot write learning curve PNG {path}: {exc.strerror or exc}") from exc
    return path
