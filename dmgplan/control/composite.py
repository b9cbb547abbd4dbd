"""Controllers bound to resources and their "subject to" composition (MG 2, 4; docs/theory.md#control-basis).

A :class:`Controller` ``Phi|_tau^sigma`` binds a potential to input resources sigma (the contacts or
references its potential reads, for the notation and the grasp MDP) and output resources tau (the
effectors it moves). :class:`Resources` maps each resource name to coordinates of the configuration
vector ``q`` (shape ``(n,)``); a controller's descent direction is the potential's gradient with
every coordinate outside tau zeroed.

``S << P`` is "S subject to P" (the paper's triangle): S runs only in the nullspace of P,
MG eq. 3, ``d eps/dq = d eps_P/dq + N(d eps_P/dq) d eps_S/dq``. Python's ``<`` cannot be used for
it, since ``A < B < C`` means ``(A < B) and (B < C)``; ``A << B << C`` groups as ``(A << B) << C``,
which here is the same composite as ``A << (B << C)``: a chain of priority levels, C highest.
Chains keep strict priority: level i runs in the nullspace of the stacked constraint Jacobians of
all higher levels (not of the composite below it), so no lower level moves a higher one's potential
to first order. ``A & B`` runs controllers with disjoint effectors side by side at one level
(plain concurrency). Printed notation puts the lowest priority first, as the paper does:
``Phi_g|l,r(l,r) < Phi_c|l,r``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from dmgplan.control.potentials import NULLSPACE_MODES, Potential, nullspace_projector
from dmgplan.errors import InputError

_SUBSCRIPT_NOTE = "use `S << P` for 'S subject to P' (Python chains `<` as a comparison)"


def resource_names(spec) -> tuple[str, ...]:
    """Normalise a resource list: ``"l,r"``, ``"l"``, ``("l", "r")`` -> ``("l", "r")``."""
    if spec is None:
        return ()
    if isinstance(spec, str):
        names = tuple(s.strip() for s in spec.split(",") if s.strip())
    else:
        names = tuple(str(s).strip() for s in spec)
    if len(set(names)) != len(names):
        raise InputError(f"resource list {spec!r} names a resource twice")
    return names


class _Operators:
    """``S << P`` (S subject to P, MG eq. 3) and ``A & B`` (concurrency) for controllers and composites."""

    def __lshift__(self, superior) -> Composite:
        return subject_to(self, superior)

    def __and__(self, other) -> Composite:
        return concurrent(self, other)

    def __lt__(self, other):
        raise InputError(_SUBSCRIPT_NOTE)

    __gt__ = __lt__


@dataclass(frozen=True)
class Resources:
    """Names of resources and the coordinates of ``q`` that each one owns.

    Parameters
    ----------
    items : tuple of (str, tuple of int)
        ``(name, coordinates)`` pairs; build with :meth:`of`. Resources that own no coordinates
        (gravity, a reference) may be listed with an empty tuple or left out.
    """

    items: tuple[tuple[str, tuple[int, ...]], ...]

    @classmethod
    def of(cls, mapping: Mapping[str, Iterable[int]] | None = None, **named: Iterable[int]) -> Resources:
        """``Resources.of(l=[0, 1], r=[2, 3])`` or ``Resources.of({"1": [0, 1], "2": [2, 3]})``."""
        merged = dict(mapping or {})
        merged.update(named)
        items = tuple((str(k), tuple(int(i) for i in v)) for k, v in merged.items())
        return cls(items)

    def __post_init__(self):
        seen: dict[int, str] = {}
        for name, cols in self.items:
            for c in cols:
                if c < 0:
                    raise InputError(f"resource {name!r}: coordinate indices must be >= 0")
                if c in seen:
                    raise InputError(f"coordinate {c} belongs to both resources {seen[c]!r} and {name!r}")
                seen[c] = name

    @property
    def names(self) -> tuple[str, ...]:
        """Resource names, in declaration order."""
        return tuple(name for name, _ in self.items)

    def columns(self, names) -> np.ndarray:
        """Sorted coordinates owned by the named resources, shape ``(c,)``; unknown names are an error."""
        own = dict(self.items)
        names = resource_names(names)
        missing = [n for n in names if n not in own]
        if missing:
            raise InputError(f"unknown resource(s) {missing}; known: {list(own)}")
        return np.array(sorted({c for n in names for c in own[n]}), dtype=int)

    def bind(self, potential: Potential | str, tau, sigma=None) -> Controller:
        """Controller ``potential|_tau^sigma`` moving the coordinates of ``tau``."""
        return Controller(potential, tau, sigma, self)


@dataclass(frozen=True)
class Controller(_Operators):
    """A potential bound to resources, ``Phi|_tau^sigma`` (MG 2).

    Parameters
    ----------
    potential : Potential or str
        A numeric potential, or its one-letter symbol (``"g"``, ``"c"``, ``"m"``, ``"k"``) for a
        symbolic controller that only takes part in notation and grasp MDPs.
    tau : str or sequence of str
        Output resources (effectors), e.g. ``"l,r"``.
    sigma : str or sequence of str, optional
        Input resources, e.g. ``"r,g"`` or ``"ref"``; for a grasp controller they name the
        wrench-closure condition it establishes.
    resources : Resources, optional
        Coordinates of each resource; required to evaluate a numeric controller.
    """

    potential: Potential | str
    tau: tuple[str, ...]
    sigma: tuple[str, ...] = ()
    resources: Resources | None = None

    def __post_init__(self):
        object.__setattr__(self, "tau", resource_names(self.tau))
        object.__setattr__(self, "sigma", resource_names(self.sigma))
        if not self.tau:
            raise InputError("a controller needs at least one output resource (tau)")
        if isinstance(self.potential, str):
            if not self.potential:
                raise InputError("a symbolic controller needs a potential symbol such as 'g'")
        elif not isinstance(self.potential, Potential):
            raise InputError(f"potential must be a Potential or a symbol, got {type(self.potential).__name__}")
        if self.symbol == "g" and len(self.sigma) < 2:
            raise InputError("a grasp controller needs at least two input resources (a non-unitary sigma, MG 3.1)")
        if self.resources is not None:
            self.resources.columns(self.tau)

    # -- structure ----------------------------------------------------------------------------
    @property
    def symbol(self) -> str:
        """Potential symbol: ``"g"``, ``"c"``, ``"m"``, ``"k"``."""
        return self.potential if isinstance(self.potential, str) else self.potential.symbol

    @property
    def is_symbolic(self) -> bool:
        """True when the controller has no numeric potential or no resource coordinates."""
        return isinstance(self.potential, str) or self.resources is None

    @property
    def effectors(self) -> frozenset[str]:
        """Output resources tau."""
        return frozenset(self.tau)

    @property
    def condition(self) -> frozenset[str] | None:
        """For a grasp controller, the wrench-closure condition it establishes (its sigma)."""
        return frozenset(self.sigma) if self.symbol == "g" else None

    def notation(self, ascii: bool = False) -> str:
        """``Φg|l,r(l,r)``; sigma is shown for grasp controllers and when it differs from tau."""
        head = f"Phi_{self.symbol}" if ascii else f"Φ{self.symbol}"
        text = f"{head}|{','.join(self.tau)}"
        if self.sigma and (self.symbol == "g" or self.sigma != self.tau):
            text += f"({','.join(self.sigma)})"
        return text

    def __str__(self) -> str:
        return self.notation()

    def as_composite(self) -> Composite:
        """This controller as a one-level composite."""
        return Composite(((self,),))

    # -- numbers ------------------------------------------------------------------------------
    def _numeric(self) -> tuple[Potential, Resources]:
        if self.is_symbolic:
            raise InputError(f"{self.notation()} is symbolic: bind a Potential with Resources to evaluate it")
        return self.potential, self.resources  # type: ignore[return-value]

    def columns(self) -> np.ndarray:
        """Coordinates of ``q`` this controller moves, shape ``(c,)``."""
        return self._numeric()[1].columns(self.tau)

    def value(self, q) -> float:
        """Potential value at ``q``."""
        return self._numeric()[0].value(q)

    def holds(self, q, tol: float = 1e-6) -> bool:
        """Convergence bit of the potential at ``q``."""
        return self._numeric()[0].holds(q, tol)

    def direction(self, q) -> np.ndarray:
        """Potential gradient with the coordinates outside tau zeroed, shape ``(n,)``."""
        pot, _ = self._numeric()
        g = np.asarray(pot.gradient(q), dtype=float)
        out = np.zeros_like(g)
        cols = self.columns()
        out[cols] = g[cols]
        return out

    def constraint_jacobian(self, q, mode: str = "gradient") -> np.ndarray:
        """Jacobian this controller protects as a superior, over all of ``q``, shape ``(m, n)``."""
        return self._numeric()[0].constraint_jacobian(q, mode)


@dataclass(frozen=True)
class Composite(_Operators):
    """Controllers in priority levels: ``levels[0]`` is the highest priority (MG eq. 3, chained).

    Parameters
    ----------
    levels : tuple of tuple of Controller
        Each level runs its controllers concurrently (their effectors must be disjoint).
    nullspace : {"gradient", "residual"}
        What a superior protects. ``"gradient"`` (MG eq. 3 as written): its potential gradient, one
        row per superior. ``"residual"``: the Jacobian of its residual (for a grasp, the net wrench;
        the paper's "constant relative pose" of the hands), which also protects a superior that has
        already converged, where its gradient vanishes.
    atol : float
        Singular values below this are zero in the nullspace projectors.
    """

    levels: tuple[tuple[Controller, ...], ...]
    nullspace: str = "gradient"
    atol: float = field(default=1e-12, compare=False)

    def __post_init__(self):
        levels = tuple(tuple(level) for level in self.levels)
        object.__setattr__(self, "levels", levels)
        if not levels or any(not level for level in levels):
            raise InputError("a composite controller needs at least one controller in every level")
        if self.nullspace not in NULLSPACE_MODES:
            raise InputError(f"nullspace mode must be one of {NULLSPACE_MODES}, got {self.nullspace!r}")
        for level in levels:
            _check_disjoint(level)
        bound = {c.resources for c in self.controllers if c.resources is not None}
        if len(bound) > 1:
            raise InputError("all controllers of a composite must share one Resources layout")

    # -- structure ----------------------------------------------------------------------------
    @property
    def controllers(self) -> tuple[Controller, ...]:
        """All controllers, highest priority first."""
        return tuple(c for level in self.levels for c in level)

    @property
    def objective(self) -> tuple[Controller, ...]:
        """The lowest-priority level (the controllers the composite is run for)."""
        return self.levels[-1]


    @property
    def effectors(self) -> frozenset[str]:
        """Union of the output resources of all levels."""
        return frozenset().union(*(c.effectors for c in self.controllers))

    @property
    def is_concurrent(self) -> bool:
        """True when no level moves a resource that a higher level reads or moves.

        Then every nullspace projection is the identity and the composite is plain concurrency (MG 4.1:
        "trivial if the output resources of Phi_S are independent").
        """
        for i, low in enumerate(self.levels):
            moved = frozenset().union(*(c.effectors for c in low))
            for high in self.levels[:i]:
                used = frozenset().union(*(c.effectors | frozenset(c.sigma) for c in high))
                if moved & used:
                    return False
        return True

    def notation(self, ascii: bool = False) -> str:
        """Lowest priority first: ``Φc|l < Φg|r(r,g)``; concurrent controllers joined by ``&``."""
        parts = [" & ".join(c.notation(ascii) for c in level) for level in reversed(self.levels)]
        return " < ".join(parts)

    def __str__(self) -> str:
        return self.notation()

    def as_composite(self) -> Composite:
        return self

    # -- numbers ------------------------------------------------------------------------------
    @property
    def resources(self) -> Resources:
        """The shared resource layout (error for a symbolic composite)."""
        for c in self.controllers:
            if c.resources is not None:
                return c.resources
        raise InputError(f"{self.notation()} is symbolic: bind potentials with Resources to evaluate it")

    def columns(self) -> np.ndarray:
        """Coordinates moved by any level, shape ``(c,)``."""
        return self.resources.columns(sorted(self.effectors))

    def values(self, q) -> np.ndarray:
        """Potential of each controller (highest priority first), shape ``(k,)``."""
        return np.array([c.value(q) for c in self.controllers])

    def contributions(self, q) -> np.ndarray:
        """Direction contributed by each level after its nullspace projection, shape ``(L, n)``.

        Level i contributes ``N([J_0; ...; J_{i-1}]) d_i``, with ``d_i`` the summed directions of its
        controllers and ``J_j`` the constraint Jacobians of level j, all restricted to the
        coordinates the composite moves (MG eq. 3; strict priority for chains). So
        ``J_j @ contributions[i] = 0`` for every ``j < i``.
        """
        q = np.asarray(q, dtype=float)
        cols = self.columns()
        out = np.zeros((len(self.levels), q.size))
        stack = np.zeros((0, cols.size))
        for i, level in enumerate(self.levels):
            d = np.sum([c.direction(q) for c in level], axis=0)[cols]
            out[i, cols] = nullspace_projector(stack, self.atol) @ d if stack.shape[0] else d
            jac = np.vstack([np.atleast_2d(c.constraint_jacobian(q, self.nullspace))[:, cols] for c in level])
            stack = np.vstack([stack, jac])
        return out

    def direction(self, q) -> np.ndarray:
        """Composite descent direction ``d eps/dq`` (MG eq. 3, chained), shape ``(n,)``."""
        return self.contributions(q).sum(axis=0)


def _check_disjoint(controllers: Iterable[Controller]) -> None:
    seen: set[str] = set()
    for c in controllers:
        clash = seen & c.effectors
        if clash:
            raise InputError(f"concurrent controllers share effector(s) {sorted(clash)}: compose them with <<")
        seen |= c.effectors


def subject_to(subordinate: Controller | Composite, superior: Controller | Composite,
               nullspace: str | None = None) -> Composite:
    """``subordinate < superior`` (the paper's triangle): the subordinate runs in the superior's nullspace.

    Parameters
    ----------
    subordinate, superior : Controller or Composite
    nullspace : {"gradient", "residual"}, optional
        Default: the superior's mode if it is a composite, else ``"gradient"``.

    Returns
    -------
    Composite
        Levels of the superior first, then those of the subordinate.
    """
    sub, sup = subordinate.as_composite(), superior.as_composite()
    if nullspace is None:
        given = [c.nullspace for c in (superior, subordinate) if isinstance(c, Composite)]
        nullspace = given[0] if given else "gradient"
    return Composite(sup.levels + sub.levels, nullspace=nullspace)


def concurrent(*parts: Controller | Composite) -> Composite:
    """Controllers with disjoint effectors at one priority level (plain concurrency, MG 4.1)."""
    members: list[Controller] = []
    for p in parts:
        comp = p.as_composite()
        if len(comp.levels) != 1:
            raise InputError("only single-level controllers can run concurrently with &")
        members.extend(comp.levels[0])
    return Composite((tuple(members),))


@dataclass(frozen=True)
class DescentResult:
    """Outcome of :func:`descend`.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Final configuration.
    trajectory : ndarray, shape (k + 1, n)
        Configurations visited, the start first.
    values : ndarray, shape (k + 1, c)
        Potential of each controller (highest priority first) along the trajectory.
    iterations : int
        Steps taken (k).
    converged : bool
        Whether the convergence predicate held at the end.
    """

    q: np.ndarray
    trajectory: np.ndarray
    values: np.ndarray
    iterations: int
    converged: bool


#: Convergence predicate: ``(q (n,), direction (n,)) -> bool``.
ConvergencePredicate = Callable[[np.ndarray, np.ndarray], bool]


def stationary(tol: float = 1e-8) -> ConvergencePredicate:
    """Predicate: the composite direction is (nearly) zero, ``|d| <= tol``."""
    return lambda q, d: bool(np.linalg.norm(d) <= tol)


def potential_below(controller: Controller, tol: float = 1e-8) -> ConvergencePredicate:
    """Predicate: one controller's potential has dropped to ``tol`` (its convergence bit is set)."""
    return lambda q, d: controller.value(q) <= tol


def _step(q: np.ndarray, direction: np.ndarray, gain: float, max_step: float | None) -> np.ndarray:
    step = gain * direction
    norm = np.linalg.norm(step)
    if max_step is not None and norm > max_step:
        step = step * (max_step / norm)
    return q - step


def descent_step(controller: Controller | Composite, q, gain: float = 0.1, max_step: float | None = None) -> np.ndarray:
    """One descent step ``q - gain * d eps/dq``, the step length clipped to ``max_step``; shape ``(n,)``."""
    q = np.asarray(q, dtype=float)
    return _step(q, controller.as_composite().direction(q), gain, max_step)


def descend(controller: Controller | Composite, q0, *, gain: float = 0.1, max_iter: int = 1000,
            tol: float = 1e-8, converged: ConvergencePredicate | None = None,
            max_step: float | None = None) -> DescentResult:
    """Run a (composite) controller from ``q0`` until the convergence predicate holds.

    Parameters
    ----------
    controller : Controller or Composite
    q0 : array_like, shape (n,)
        Start configuration.
    gain : float
        Step gain (units of q per unit of gradient).
    max_iter : int
        Step budget.
    tol : float
        Tolerance of the default predicate :func:`stationary`.
    converged : callable, optional
        ``(q, direction) -> bool``, e.g. :func:`potential_below`.
    max_step : float, optional
        Clip each step to this length (units of q).

    Returns
    -------
    DescentResult
    """
    comp = controller.as_composite()
    pred = converged or stationary(tol)
    q = np.asarray(q0, dtype=float).copy()
    traj, vals = [q.copy()], [comp.values(q)]
    for k in range(max_iter + 1):
        d = comp.direction(q)
        if pred(q, d):
            return DescentResult(q, np.array(traj), np.array(vals), k, True)
        if k == max_iter:
            break
        q = _step(q, d, gain, max_step)
        traj.append(q.copy())
        vals.append(comp.values(q))
    return DescentResult(q, np.array(traj), np.array(vals), max_iter, False)
