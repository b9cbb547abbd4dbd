"""Choosing a motion that is collision-free in every pose (docs/theory.md#collision-free-motion).

Algorithm 1 gives node paths; the motion also turns each gripper in place at its start, between
slides and at its target. :func:`candidate_motions` generates the candidate motions in the order
they are tried: for each alternative, target angles chosen with the other gripper and the objects
present (the best first, then the next clearest angles of the target's arc), each with the other
direction for a blocked rotation at a node free at every angle; then, for the candidates whose
turn was blocked, the same turn done at another node of the path
(:mod:`dmgplan.planning.placement`). Every candidate is checked as a whole with
:func:`dmgplan.planning.sweep.motion_hits`; :func:`choose_motion` keeps the first without a hit.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field

from dmgplan.balance.angles import ranked_angles
from dmgplan.geometry.arcs import arc_contains
from dmgplan.planning.sweep import SweepHit, motion_hits
from dmgplan.planning.trajectory import path_segments

ANGLE_OPTIONS = 3
"""Target angles tried per gripper and alternative."""


@dataclass
class Motion:
    """A candidate motion: node paths, target angles, segments and what they hit.

    Attributes
    ----------
    paths : list of (gripper, nodes)
        In execution order.
    goal_angles : dict {gripper: (angle, rule)}
    segments : list of (gripper, list of Segment)
    hits : list of SweepHit
        Empty when the whole motion is collision-free.
    moves : tuple of Move
    """

    paths: list
    goal_angles: dict
    segments: list
    hits: list[SweepHit] = field(default_factory=list)
    moves: tuple = ()
    """The :class:`~dmgplan.planning.placement.Move` s of turns done at another node (in order)."""

    @property
    def clean(self) -> bool:
        return not self.hits

    @property
    def rotation_blocked(self) -> bool:
        """A hit while turning or at rest (not one of the penalised slides)."""
        return any(h.kind != "slide" for h in self.hits)


def _segments(planner, paths, start_angles, goal_angles, flips, moved=None) -> list:
    edge_angles = planner.obstacles.samples.angles
    moved = moved or {}
    return [(g, path_segments(planner.dmg, g, nodes, start_angles[g], goal_angles[g][0], edge_angles,
                              flips.get(g, frozenset()), moved.get(g)))
            for g, nodes in paths]


def _try(planner, paths, start_angles, goal_angles, start_pose, objects, moves=()) -> Motion:
    """Segments for these goal angles (and turns ``moves``); blocked rotations at free-all-round nodes
    are flipped once."""
    geom = planner.obstacles.geometry
    moved = {mv.gripper: mv.slide_angles for mv in moves}
    flips: dict[int, frozenset] = {}
    segs = _segments(planner, paths, start_angles, goal_angles, flips, moved)
    hits = motion_hits(geom, segs, start_pose, objects)
    for _ in range(4):
        new = dict(flips)
        for h in hits:
            if h.kind != "rotate":
                continue
            g, r = _rotation_index(segs, h.segment)
            if r is not None and r not in new.get(g, frozenset()):
                new[g] = new.get(g, frozenset()) | {r}
        if new == flips:
            break
        segs2 = _segments(planner, paths, start_angles, goal_angles, new, moved)
        hits2 = motion_hits(geom, segs2, start_pose, objects)
        if len(hits2) >= len(hits):
            break
        segs, hits, flips = segs2, hits2, new
    return Motion(list(paths), dict(goal_angles), segs, hits, tuple(moves))


def _rotation_index(segs, k: int):
    """(gripper, index among its rotations) of global segment ``k``."""
    j = 0
    for g, ss in segs:
        r = 0
        for s in ss:
            if j == k:
                return g, (r if s.kind == "rotate" else None)
            r += s.kind == "rotate"
            j += 1
    return None, None


def goal_angle_options(planner, paths, starts: dict[int, int], objects) -> Iterator[dict]:
    """Candidate ``{gripper: (angle, rule)}`` at the grippers' last nodes, best first.

    The first mover's angles are chosen with the other gripper at its start, the second's with
    the first at its (best) target pose; both with the objects present. A generator: the second
    mover's angles for a first-mover angle are ranked only when the options reach it (a batch
    row usually takes the first option).
    """
    (g1, nodes1), (g2, nodes2) = paths[0], paths[1]
    n1, n2 = nodes1[-1], nodes2[-1]
    s2 = starts[g2]
    first = _given_first(planner, n1, _ranked(planner, n1, (s2, planner.angle(s2)[0], f"gripper {g2}"), objects))
    seconds = {}
    for a1 in first:
        key = round(a1[0], 9)
        if key not in seconds:
            seconds[key] = _given_first(planner, n2, _ranked(planner, n2, (n1, a1[0], f"gripper {g1}"), objects))
        for a2 in seconds[key]:
            yield {g1: a1, g2: a2}


def _ranked(planner, node: int, body: tuple, objects) -> list:
    """:func:`~dmgplan.balance.angles.ranked_angles` at a goal node with the objects and the other
    gripper's body standing at ``body = (node, angle, name)``; through the planner's memo when it
    keeps one (:meth:`~dmgplan.planning.planner.Planner.ranked_goal_angles`: ``objects`` are then its
    own objects' obstacles, as every motion of the planner's gets)."""
    memo = getattr(planner, "ranked_goal_angles", None)
    if memo is not None:
        return memo(node, body, objects, ANGLE_OPTIONS)
    other = planner.obstacles.gripper_obstacle(*body)
    return ranked_angles(planner.dmg, node, planner.tray, [*objects, other], planner.options.angle_rule, ANGLE_OPTIONS)


def _given_first(planner, node: int, ranked) -> list[tuple[float, str]]:
    """``(angle, rule)`` options at a goal node: the angle the plan call gives it
    (:meth:`~dmgplan.planning.planner.Planner.given_angle`, e.g. the robot's reachable one) first when it
    lies in the node's arc, then the ranked angles (the motion check decides whether the given one is
    clear of the objects and the other gripper)."""
    options = [(a.angle, a.rule) for a in ranked]
    given = planner.given_angle(node)
    d = planner.dmg
    if given is None or not arc_contains(d.arc_start[node], d.arc_end[node], given[0]):
        return options  # an angle outside the node's arc would put the palm into the tray
    return [given, *[o for o in options if abs(o[0] - given[0]) > 1e-9]]


MOVE_DEPTH = 2
"""Turns of one candidate motion moved to other nodes, at most."""

MOVES_PER_MOTION = 32
"""Moved variants tried per blocked candidate motion, at most."""


def _start_state(planner, starts: dict[int, int]) -> tuple[dict, dict]:
    d = planner.dmg
    start_angles = {g: planner.angle(n)[0] for g, n in starts.items()}
    start_pose = {g: (d.positions[n], d.normals[n], d.widths[n], start_angles[g]) for g, n in starts.items()}
    return start_angles, start_pose


def _blocked_turn(m: Motion, skip: set) -> tuple[int, int] | None:
    """(gripper, node) of the motion's first blocked in-place turn not in ``skip``."""
    for h in m.hits:
        if h.kind == "rotate" and (h.gripper, h.node) not in skip:
            return h.gripper, int(h.node)
    return None


def moved_motions(planner, m: Motion, start_angles: dict, start_pose: dict, objects,
                  depth: int = MOVE_DEPTH) -> Iterator[Motion]:
    """Variants of a blocked motion with its blocked turns done at other nodes of their paths
    (:func:`dmgplan.planning.placement.moves`), nearest node first; a variant that clears the turn
    but hits another turn has that one moved too (up to ``depth`` moves)."""
    from dmgplan.planning.placement import moves

    paths = dict(m.paths)
    stack = [(m, frozenset())]
    budget = MOVES_PER_MOTION
    while stack:
        base, done = stack.pop(0)
        turn = _blocked_turn(base, set(done))
        if turn is None or len(base.moves) >= depth:
            continue
        g, node = turn
        prior = next((mv.slide_angles for mv in base.moves if mv.gripper == g), None)
        for mv in moves(planner, g, list(paths[g]), start_angles[g], base.goal_angles[g][0], node, prior):
            if budget <= 0:
                return
            budget -= 1
            kept = tuple(x for x in base.moves if x.gripper != g) + (mv,)
            variant = _try(planner, m.paths, start_angles, base.goal_angles, start_pose, objects, kept)
            yield variant
            if not variant.clean and not any(h.kind == "rotate" and (h.gripper, h.node) == turn for h in variant.hits):
                stack.append((variant, done | {turn}))


def candidate_motions(planner, candidates, starts: dict[int, int], objects) -> Iterator[Motion]:
    """Every candidate motion over ``candidates`` (each a list of (gripper, nodes) in execution
    order), in the order they are tried, generated lazily.

    First each candidate's goal-angle options (:func:`goal_angle_options`, with the other direction
    of a blocked turn at a free-all-round node); then, for those whose turn was blocked, the turn
    done at another node of the path (:func:`moved_motions`). A caller takes the first clean one
    (:func:`choose_motion`) or ranks several.
    """
    start_angles, start_pose = _start_state(planner, starts)
    blocked = []
    for paths in candidates:
        for goal_angles in itertools.islice(goal_angle_options(planner, paths, starts, objects), ANGLE_OPTIONS**2):
            m = _try(planner, paths, start_angles, goal_angles, start_pose, objects)
            yield m
            if m.rotation_blocked:
                blocked.append(m)
    for m in blocked:
        yield from moved_motions(planner, m, start_angles, start_pose, objects)


def choose_motion(planner, candidates, starts: dict[int, int], objects) -> tuple[Motion | None, Motion | None]:
    """The first collision-free motion of :func:`candidate_motions`; and the first motion tried (for
    messages), or the first whose only hits are slides (the penalised edges).

    Returns
    -------
    (clean, first)
        ``clean`` is None when every candidate hits something.
    """
    first_tried = None
    fallback = None
    for m in candidate_motions(planner, candidates, starts, objects):
        if first_tried is None:
            first_tried = m
        if m.clean:
            return m, first_tried
        if fallback is None and not m.rotation_blocked and not m.moves:
            fallback = m
    return None, fallback or first_tried


def gait_motion(planner, runs, starts: dict[int, int], objects) -> Motion:
    """Segments of a gait's runs (in execution order) whose whole motion is collision-free, if any.

    A run that is not its gripper's last ends at the angle of its last slide (no turn that the next
    run would undo); each gripper's last run ends at an angle of its final node's arc chosen with
    the other gripper (at its final node) and the objects present, the clearest first; every
    combination of these is swept (:func:`dmgplan.planning.sweep.motion_hits`) until one is clean.

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
    runs : list of (gripper, nodes)
    starts : dict {gripper: node}

    Returns
    -------
    Motion
        The first clean one, else the first tried (its ``hits`` say what collides).
    """
    d = planner.dmg
    geom = planner.obstacles.geometry
    edge_angles = planner.obstacles.samples.angles
    start_angles = {g: planner.angle(n)[0] for g, n in starts.items()}
    start_pose = {g: (d.positions[n], d.normals[n], d.widths[n], start_angles[g]) for g, n in starts.items()}
    final = dict(starts)
    last_run = {}
    for i, (g, nodes) in enumerate(runs):
        final[g] = nodes[-1]
        last_run[g] = i
    options = {}
    for g in (1, 2):
        if g not in last_run:
            options[g] = [planner.angle(starts[g])]
            continue
        o = final[3 - g]
        body = planner.obstacles.gripper_obstacle(o, planner.angle(o)[0], f"gripper {3 - g}")
        options[g] = [(a.angle, a.rule) for a in ranked_angles(d, final[g], planner.tray, [*objects, body],
                                                               planner.options.angle_rule, ANGLE_OPTIONS)]
    first = None
    for a1, a2 in itertools.product(options[1], options[2]):
        goal = {1: a1, 2: a2}
        theta = dict(start_angles)
        segs = []
        for i, (g, nodes) in enumerate(runs):
            end = goal[g][0] if i == last_run[g] else float(edge_angles[d.edge_index(nodes[-2], nodes[-1])])
            segs.append((g, path_segments(d, g, nodes, theta[g], end, edge_angles)))
            theta[g] = end
        m = Motion(list(runs), goal, segs, motion_hits(geom, segs, start_pose, objects))
        if m.clean:
            return m
        first = first or m
    return first
