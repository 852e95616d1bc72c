"""Joint-space motion planning over OMPL's geometric planners, in time slices for behaviour-tree leaves.

A ``PlanningJob`` plans a collision-free path for an arm from one start configuration to one goal
configuration, or to whichever of several it reaches first (``ob.GoalStates``: e.g. all IK
solutions of a pre-grasp pose). It never blocks a tick for long: ``step(budget_s)`` runs the planner for at most
``budget_s`` seconds on the same ``SimpleSetup`` (repeated ``ss.solve`` calls keep growing the same
trees, TECH_NOTES section 1) and returns ``JobState.RUNNING`` until a path is found, the query is
known to fail, or the total ``time_limit`` has been spent. ``plan()`` is the one-shot form.

What the module takes care of, so callers cannot get it wrong (each item is a measured pitfall of
OMPL 2.0.1's nanobind bindings, TECH_NOTES section 1):

* **Seed.** OMPL rejects seed 0 and then plans non-deterministically, so our ``seed`` (>= 0) is
  passed as ``seed + 1``. The job seeds OMPL's global generator, builds its problem and solves its
  first slice in one call, so other jobs cannot come between the seed and the generators it
  fixes. Same inputs and seed give the same path; for ``SLICE_INVARIANT_PLANNERS`` (RRTConnect
  among them) also however the time is sliced. Not deterministic: ``PRM`` and ``PRMstar``, whose
  roadmap grows in a second thread (``NONDETERMINISTIC_PLANNERS``).
* **Pre-checks.** Out-of-bounds goals make RRTConnect and others wait for the whole time limit,
  and some planners return paths ending out of bounds. So goal joint values outside the bounds
  are first moved by whole turns (2*pi) into them where that is possible (``wrap_into_bounds``),
  then the start and every goal are checked against the bounds and ``valid`` before any OMPL
  object exists; a failing query fails at once with a distinct ``FailureReason``.
* **Optimising planners** (RRTstar, BITstar, ...) use their whole budget unless the objective has
  an infinite cost threshold; the job sets one, so they stop at the first solution, unless
  ``optimize=True`` (then the job runs to its time limit and returns the best path found).
* **Resolution.** ``resolution`` is in radians: the largest joint-space (Euclidean) distance
  between two checked states of a motion. It is converted to OMPL's fraction of the space's
  maximum extent, so the same number means the same check density for any bounds.
* **Ownership.** Results are plain Python lists. The job drops every OMPL object as soon as it
  finishes (or on ``cancel()``) and never holds a path object (a ``SimpleSetup`` alone alive at
  exit is silent, paths are not: notes section 1), so a process exits without nanobind "leaked"
  messages even with a job still running; no state is ever freed by hand (``freeState``
  double-frees).
* **Logging.** OMPL's log is silenced at import (its default level is DEBUG).

Waypoints are returned untimed: the arm driver (``sim/drivers/trajectory.py``) time-parameterises
them within the arm's velocity limits.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

ou.setLogLevel(ou.LOG_NONE)

TWO_PI = 2.0 * math.pi
BOUNDS_EPS = 1e-9
"""Tolerance of the bounds pre-check (OMPL's own ``satisfiesBounds`` allows machine epsilon)."""
MIN_SLICE_S = 1e-4
"""A ``solve`` slice shorter than this is not started: the call overhead would exceed it."""

Validity = Callable[[Sequence[float]], bool]
Bounds = tuple[Sequence[float], Sequence[float]]


class FailureReason(StrEnum):
    """Why a plan failed: one value per cause, shared by the planner, the leaf and the benchmark."""

    IK_UNREACHABLE = "IK unreachable"  # decided by the caller (no IK solution), kept here with the rest
    START_OUT_OF_BOUNDS = "start out of bounds"
    START_IN_COLLISION = "start in collision"
    GOAL_OUT_OF_BOUNDS = "goal out of bounds"  # every goal, even after whole-turn wrapping
    GOAL_IN_COLLISION = "goal in collision"  # every goal inside the bounds is invalid
    NO_PATH = "no path within the time limit"
    CANCELLED = "cancelled"  # the caller stopped the job (a halted leaf)


class JobState(StrEnum):
    """Where a ``PlanningJob`` is: a leaf maps these onto RUNNING / SUCCESS / FAILURE."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class UnknownPlannerError(ValueError):
    """A planner name that ``ompl.geometric`` does not provide; the message lists the ones it does."""


def _planner_names() -> tuple[str, ...]:
    """Every ``ompl.geometric`` class that is an ``ompl.base.Planner``, sorted by name."""
    names = []
    for name in dir(og):
        attr = getattr(og, name)
        if isinstance(attr, type) and issubclass(attr, ob.Planner):
            names.append(name)
    return tuple(sorted(names))


PLANNERS: tuple[str, ...] = _planner_names()
"""The geometric planners selectable by name (OMPL 2.0.1: AORRTC ... SORRTstar, 14 in all)."""
OPTIMISING_PLANNERS = frozenset({"AORRTC", "BFMT", "BITstar", "FMT", "InformedRRTstar", "PRMstar", "RRTstar",
                                 "SORRTstar"})
"""Asymptotically optimal planners: they would use the whole budget without the infinite cost threshold."""
NONDETERMINISTIC_PLANNERS = frozenset({"PRM", "PRMstar"})
"""Planners whose roadmap grows in a second thread, so equal seeds do not give equal paths."""
SLICE_INVARIANT_PLANNERS = frozenset({"BITstar", "InformedRRTstar", "KPIECE1", "RRT", "RRTConnect", "RRTstar",
                                      "SORRTstar"})
"""Planners whose repeated ``solve`` calls continue the same search: any slicing gives the one-shot path."""
ONE_CALL_PLANNERS = frozenset({"AORRTC", "BFMT", "FMT"})
"""Planners that cannot be resumed: AORRTC segfaults when ``solve`` is called again after a timeout;
FMT and BFMT sample one batch per call and fail a second call (BFMT: "Invalid start"). A job gives
them one ``solve`` of its whole time limit, ended early once a path exists (see ``solve``)."""

_TERMINAL_STATUSES = frozenset({
    ob.PlannerStatus.INVALID_START, ob.PlannerStatus.INVALID_GOAL, ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE,
    ob.PlannerStatus.CRASH, ob.PlannerStatus.ABORT, ob.PlannerStatus.INFEASIBLE,
})
"""Solve outcomes that more time will not change: the job stops instead of solving again."""


def planner_class(name: str) -> type:
    """The ``ompl.geometric`` planner class called ``name``; ``UnknownPlannerError`` lists the valid names."""
    if name not in PLANNERS:
        raise UnknownPlannerError(f"unknown OMPL planner {name!r}; available: {', '.join(PLANNERS)}")
    return getattr(og, name)


@dataclass(frozen=True)
class PlannerSettings:
    """How to plan: the parameters a ``plan_approach`` leaf exposes.

    Attributes:
        planner: an ``ompl.geometric`` planner name (``PLANNERS``).
        time_limit: total planning seconds over all slices (simplification not included).
        resolution: radians; the largest joint-space distance between two checked states of a
            motion, and the spacing of the returned waypoints.
        simplify: shorten the found path (OMPL's vertex reduction and partial shortcuts:
            deterministic, not time-bounded; it runs in the ``step`` that finds the path).
        interpolate: return waypoints every ``resolution`` radians (True) or only the path's
            vertices (False).
        optimize: keep improving the path until the time limit (False: stop at the first
            solution); only for ``OPTIMISING_PLANNERS``.
        seed: 0 or more; OMPL receives ``seed + 1``.
    """

    planner: str = "RRTConnect"
    time_limit: float = 1.0
    resolution: float = 0.02
    simplify: bool = True
    interpolate: bool = True
    optimize: bool = False
    seed: int = 0

    def __post_init__(self) -> None:
        planner_class(self.planner)
        if not self.time_limit > 0.0:
            raise ValueError(f"time_limit must be > 0 s, got {self.time_limit}")
        if not self.resolution > 0.0:
            raise ValueError(f"resolution must be > 0 rad, got {self.resolution}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed}")
        if self.optimize and self.planner not in OPTIMISING_PLANNERS:
            raise ValueError(f"optimize=True needs an optimising planner ({', '.join(sorted(OPTIMISING_PLANNERS))}); "
                             f"{self.planner} would spend the whole time limit on its first path")


@dataclass(frozen=True)
class PlanResult:
    """The outcome of a finished (or still running) job, in plain Python values.

    ``path`` runs from the start to the reached goal (``goal_index`` into the goals as given,
    ``goal`` its wrapped value), empty unless ``state`` is SUCCEEDED. ``reason`` is None unless
    FAILED. ``planning_time_s`` sums the solve slices, ``simplify_time_s`` the simplification and
    interpolation; ``slices`` counts ``solve`` calls and ``checks`` calls of ``valid``.
    """

    state: JobState
    planner: str
    seed: int
    reason: FailureReason | None = None
    path: list[list[float]] = field(default_factory=list)
    goal_index: int | None = None
    goal: list[float] | None = None
    path_length: float = 0.0
    planning_time_s: float = 0.0
    simplify_time_s: float = 0.0
    slices: int = 0
    checks: int = 0
    status: str = ""
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.state is JobState.SUCCEEDED


# --------------------------------------------------------------------------------------------------
# Query pre-checks (pure Python: no OMPL object exists for a query that fails them)


def wrap_into_bounds(q: Sequence[float], lower: Sequence[float], upper: Sequence[float],
                     near: Sequence[float] | None = None) -> list[float]:
    """``q`` with each out-of-bounds value moved by whole turns into ``[lower, upper]`` where possible.

    The generalisation of ``math.remainder(v, 2*pi)`` to any bounds: of the in-bounds values
    ``v + 2*pi*k``, the one nearest ``near[i]`` (the start: least joint travel) is taken, or
    nearest ``v`` without ``near``. Values already in bounds, and values no shift brings in, are
    returned unchanged (the bounds pre-check then reports the latter).
    """
    out = []
    for i, v in enumerate(q):
        lo, hi = lower[i], upper[i]
        v = float(v)
        if lo - BOUNDS_EPS <= v <= hi + BOUNDS_EPS:
            out.append(v)
            continue
        ks = range(math.ceil((lo - v) / TWO_PI), math.floor((hi - v) / TWO_PI) + 1)
        target = v if near is None else float(near[i])
        candidates = [v + TWO_PI * k for k in ks]
        out.append(min(candidates, key=lambda c: abs(c - target)) if candidates else v)
    return out


def within_bounds(q: Sequence[float], lower: Sequence[float], upper: Sequence[float]) -> bool:
    """True if every joint value lies in its bounds (to ``BOUNDS_EPS``)."""
    return all(lo - BOUNDS_EPS <= v <= hi + BOUNDS_EPS for v, lo, hi in zip(q, lower, upper))


def goal_list(goals: Sequence[float] | Sequence[Sequence[float]], dim: int) -> list[list[float]]:
    """One configuration or several as a list of float lists, each checked to have ``dim`` values."""
    items = list(goals)
    if not items:
        raise ValueError("no goal configuration given")
    several = [list(g) for g in items] if hasattr(items[0], "__len__") else [items]
    for g in several:
        if len(g) != dim:
            raise ValueError(f"a goal has {len(g)} joint values, the start has {dim}")
    return [[float(v) for v in g] for g in several]


@dataclass(frozen=True)
class Query:
    """A checked planning query: the start, the usable goals (wrapped) and their indices as given."""

    start: list[float]
    goals: list[list[float]]
    goal_indices: list[int]
    lower: list[float]
    upper: list[float]


def check_query(start: Sequence[float], goals: Sequence[float] | Sequence[Sequence[float]], bounds: Bounds,
                valid: Validity) -> tuple[Query | None, FailureReason | None, str]:
    """Pre-check a query: ``(query, None, "")`` if plannable, else ``(None, reason, detail)``.

    Goals are wrapped into bounds (nearest the start); goals still out of bounds or invalid are
    dropped. The query fails only if the start fails or no goal is left: "goal in collision" if some
    goal was in bounds, "goal out of bounds" if none was.
    """
    lower, upper = [float(v) for v in bounds[0]], [float(v) for v in bounds[1]]
    start = [float(v) for v in start]
    dim = len(start)
    if len(lower) != dim or len(upper) != dim:
        raise ValueError(f"bounds have {len(lower)}/{len(upper)} values, the start has {dim}")
    if any(lo >= hi for lo, hi in zip(lower, upper)):
        raise ValueError(f"every lower bound must be below its upper bound: {lower} / {upper}")
    if not within_bounds(start, lower, upper):
        return None, FailureReason.START_OUT_OF_BOUNDS, f"start {_fmt(start)} outside the bounds"
    if not valid(start):
        return None, FailureReason.START_IN_COLLISION, f"start {_fmt(start)} is invalid"
    kept, indices, in_bounds = [], [], 0
    for index, goal in enumerate(goal_list(goals, dim)):
        wrapped = wrap_into_bounds(goal, lower, upper, near=start)
        if not within_bounds(wrapped, lower, upper):
            continue
        in_bounds += 1
        if valid(wrapped):
            kept.append(wrapped)
            indices.append(index)
    if kept:
        return Query(start, kept, indices, lower, upper), None, ""
    if in_bounds:
        return None, FailureReason.GOAL_IN_COLLISION, f"all {in_bounds} goal(s) inside the bounds are invalid"
    return None, FailureReason.GOAL_OUT_OF_BOUNDS, "no goal can be wrapped into the bounds"


def _fmt(q: Sequence[float]) -> str:
    return "[" + ", ".join(f"{v:.3f}" for v in q) + "]"


# --------------------------------------------------------------------------------------------------
# OMPL problem construction (shared with the bare benchmark loop in ``bare.py``)


def build_setup(query: Query, check: Callable[[object], bool], settings: PlannerSettings) -> og.SimpleSetup:
    """A ready ``SimpleSetup`` for a checked query: space, checker, resolution, goals, planner, objective.

    ``check`` receives OMPL states. One goal is set with ``setStartAndGoalStates`` (OMPL's plain
    form, so the job and the bare loop search identically), several go into an ``ob.GoalStates``.
    The caller seeds OMPL first and owns the result: drop it when done.
    """
    dim = len(query.start)
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, query.lower[i])
        bounds.setHigh(i, query.upper[i])
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(check)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(settings.resolution / space.getMaximumExtent())
    start = si.allocState()  # si.allocState is freed by Python when dropped; space.allocState leaks
    start[0:dim] = query.start
    if len(query.goals) > 1:
        ss.setStartState(start)
        goal = ob.GoalStates(si)
        for q in query.goals:
            state = si.allocState()
            state[0:dim] = q
            goal.addState(state)  # copies the state
        ss.setGoal(goal)
    else:
        state = si.allocState()
        state[0:dim] = query.goals[0]
        ss.setStartAndGoalStates(start, state)
    objective = ob.PathLengthOptimizationObjective(si)
    if not settings.optimize:
        objective.setCostThreshold(ob.Cost(float("inf")))  # any solution satisfies it: stop at the first
    ss.setOptimizationObjective(objective)
    ss.setPlanner(planner_class(settings.planner)(si))
    ss.setup()
    return ss


def solve(ss: og.SimpleSetup, seconds: float, settings: PlannerSettings) -> ob.PlannerStatus:
    """``ss.solve`` for ``seconds``; for a one-call planner, stopping as soon as a path exists.

    AORRTC ignores the infinite cost threshold and would run its whole time limit, so one-call
    planners get a Python termination condition that also ends the solve once the problem has an
    exact solution (unless optimising). The other planners get the plain timed solve.
    """
    if settings.planner not in ONE_CALL_PLANNERS or settings.optimize:
        return ss.solve(seconds)
    pdef = ss.getProblemDefinition()
    deadline = time.perf_counter() + seconds
    ptc = ob.PlannerTerminationCondition(lambda: time.perf_counter() > deadline or pdef.hasExactSolution())
    return ss.solve(ptc)


def seed_ompl(seed: int) -> None:
    """Seed OMPL's global generator with ``seed + 1`` (OMPL rejects 0; re-seeding is fine, notes sec. 1)."""
    ou.RNG.setSeed(int(seed) + 1)


DETOUR_RATIO = 1.5
"""A simplified path longer than this many times the straight joint distance from its start to its end is
simplified again with OMPL's simplifyMax. In 20 strawberry missions a quarter of the deposits still went
6-15 rad round against 4 after the cheap passes; with this, 8 of 81 went over 6 rad, none over 7.7."""


def extract_path(ss: og.SimpleSetup, settings: PlannerSettings) -> tuple[list[list[float]], float]:
    """Simplify (optional) and interpolate the solution; return its waypoints as lists and its length."""
    path = ss.getSolutionPath()
    if settings.simplify:
        # Vertex reduction and partial shortcuts: as short as OMPL's simplifyMax on the arm's
        # typical query (measured: a median of 3.93 rad both) at a twentieth of its cost (1 ms
        # against 24 ms), since simplifyMax's B-spline smoothing passes check the path over and
        # over. The detours they leave (``DETOUR_RATIO``) get simplifyMax too. All draw from
        # OMPL's seeded generator: deterministic.
        simplifier = ss.getPathSimplifier()
        simplifier.reduceVertices(path)
        simplifier.partialShortcutPath(path)
        states = path.getStates()
        dim = ss.getStateSpace().getDimension()
        if path.length() > DETOUR_RATIO * math.dist(states[0][0:dim], states[-1][0:dim]):
            simplifier.simplifyMax(path)
        del simplifier
    if settings.interpolate:
        path.interpolate()  # waypoints at most the longest valid segment (``resolution`` rad) apart
    dim = ss.getStateSpace().getDimension()
    waypoints = [state[0:dim] for state in path.getStates()]
    return waypoints, path.length()


# --------------------------------------------------------------------------------------------------
# The time-sliced job


class PlanningJob:
    """One joint-space planning query, solved in time slices across behaviour-tree ticks.

    Args:
        start: the arm's current joint values (inside ``bounds``; never wrapped, it is where the
            arm is).
        goals: one configuration, or several (the path ends at whichever the planner reaches).
        bounds: ``(lower, upper)`` joint limits of the planning space.
        valid: ``valid(q) -> bool`` for a list of joint values; True if collision-free. Exceptions
            it raises propagate out of ``step`` (and end the job).
        settings: planner, time limit, resolution, simplification, seed (``PlannerSettings``).

    The query is pre-checked in the constructor (pure Python, a few ``valid`` calls): a start or
    goal failure leaves the job FAILED before any ``step``. Otherwise ``step(budget_s)`` plans for
    up to ``budget_s`` seconds and returns the ``JobState``; ``result()`` gives the outcome. The
    first ``step`` seeds OMPL, builds the problem and solves in one go, so no other job's OMPL use
    can come between the seed and the random generators it fixes.

    Slicing: ``SLICE_INVARIANT_PLANNERS`` resume exactly where the previous slice stopped, so
    any slicing gives the one-shot path. BKPIECE1 and LBKPIECE1 resume with a reset tree
    alternation: the path depends on where the slices ended (valid, but not reproducible when
    sliced). ``ONE_CALL_PLANNERS`` cannot resume and get a single solve of the whole time limit
    in the first step, which blocks that tick.
    """

    def __init__(self, start: Sequence[float], goals: Sequence[float] | Sequence[Sequence[float]],
                 bounds: Bounds, valid: Validity, settings: PlannerSettings = PlannerSettings()) -> None:
        self.settings = settings
        self._state = JobState.RUNNING
        self._reason: FailureReason | None = None
        self._detail = ""
        self._status = ""
        self._path: list[list[float]] = []
        self._length = 0.0
        self._goal_index: int | None = None
        self._goal: list[float] | None = None
        self._planning_time = 0.0
        self._simplify_time = 0.0
        self._slices = 0
        self._checks = [0]
        self._ss: og.SimpleSetup | None = None
        self._valid = _counting(valid, self._checks)
        query, reason, detail = check_query(start, goals, bounds, self._valid)
        self.query = query
        if query is None:
            self._fail(reason, detail)

    # -- public --------------------------------------------------------------------------------------

    @property
    def state(self) -> JobState:
        return self._state

    @property
    def done(self) -> bool:
        return self._state is not JobState.RUNNING

    @property
    def remaining_s(self) -> float:
        """Planning time left of the time limit."""
        return max(0.0, self.settings.time_limit - self._planning_time)

    def step(self, budget_s: float) -> JobState:
        """Plan for up to ``budget_s`` more seconds (never past the time limit); return the new state.

        Finishing includes simplification and interpolation, which run in the step that finds the
        path (outside the budget). A finished job returns its state and does nothing.
        """
        if self.done:
            return self._state
        spent = 0.0
        try:
            while True:
                slice_s = self._next_slice(budget_s - spent)
                if slice_s < MIN_SLICE_S:
                    break
                status, took = self._solve(slice_s)
                spent += took
                if self._ss.haveExactSolutionPath() and not self.settings.optimize:
                    self._succeed()
                elif status.getStatus() in _TERMINAL_STATUSES:
                    self._fail(FailureReason.NO_PATH, f"planner returned {status.asString()}")
                elif self.settings.planner in ONE_CALL_PLANNERS:
                    self._finish_at_time_limit()
                if self.done:
                    return self._state
            if self.remaining_s < MIN_SLICE_S:
                self._finish_at_time_limit()
        except BaseException:
            self._release()
            raise
        return self._state

    def step_checks(self, checks: int) -> JobState:
        """Plan until ``checks`` more validity checks have been made; return the new state.

        A budget in checks instead of seconds makes the number of steps a query takes the same on
        every machine and every run, so a behaviour tree that plans across ticks gives the same
        trace for the same seed (the caller then bounds the total on its own clock). Planners that
        cannot resume (``ONE_CALL_PLANNERS``) get the whole time limit in their first step.
        """
        if self.done:
            return self._state
        if self.settings.planner in ONE_CALL_PLANNERS:
            return self.step(self.remaining_s)
        target = self._checks[0] + max(1, int(checks))
        try:
            status, _ = self._solve(self.remaining_s, until=lambda: self._checks[0] >= target)
            if self._ss.haveExactSolutionPath() and not self.settings.optimize:
                self._succeed()
            elif status.getStatus() in _TERMINAL_STATUSES:
                self._fail(FailureReason.NO_PATH, f"planner returned {status.asString()}")
            elif self.remaining_s < MIN_SLICE_S:
                self._finish_at_time_limit()
        except BaseException:
            self._release()
            raise
        return self._state

    def cancel(self) -> None:
        """Stop a running job (a halted leaf): it becomes FAILED with reason CANCELLED."""
        if not self.done:
            self._fail(FailureReason.CANCELLED, "cancelled by the caller")

    def result(self) -> PlanResult:
        """The outcome so far, as plain Python values (safe to keep: no OMPL objects inside)."""
        return PlanResult(state=self._state, planner=self.settings.planner, seed=self.settings.seed,
                          reason=self._reason, path=[list(q) for q in self._path],
                          goal_index=self._goal_index, goal=None if self._goal is None else list(self._goal),
                          path_length=self._length, planning_time_s=self._planning_time,
                          simplify_time_s=self._simplify_time, slices=self._slices, checks=self._checks[0],
                          status=self._status, detail=self._detail)

    def __enter__(self) -> PlanningJob:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()

    # -- internals -----------------------------------------------------------------------------------

    def _next_slice(self, budget_left: float) -> float:
        """Seconds for the next solve: the budget left, capped by the time limit left (all of it for
        a one-call planner)."""
        if self.settings.planner in ONE_CALL_PLANNERS:
            return self.remaining_s
        return min(budget_left, self.remaining_s)

    def _solve(self, slice_s: float, until: Callable[[], bool] | None = None) -> tuple[ob.PlannerStatus, float]:
        """One ``ss.solve`` of at most ``slice_s`` seconds, ending early once ``until()`` is true; the
        first seeds OMPL and builds the problem (timed)."""
        t0 = time.perf_counter()
        if self._ss is None:
            seed_ompl(self.settings.seed)
            self._ss = build_setup(self.query, _state_checker(self._valid, len(self.query.start)), self.settings)
        if until is None:
            status = solve(self._ss, slice_s, self.settings)
        else:
            deadline = t0 + slice_s
            pdef = self._ss.getProblemDefinition()
            status = self._ss.solve(ob.PlannerTerminationCondition(
                lambda: until() or time.perf_counter() > deadline or pdef.hasExactSolution()))
        took = time.perf_counter() - t0
        self._planning_time += took
        self._slices += 1
        self._status = status.asString()
        return status, took

    def _finish_at_time_limit(self) -> None:
        """The time limit is spent: succeed with the best path (optimising) or fail with NO_PATH."""
        if self._ss.haveExactSolutionPath():
            self._succeed()
        else:
            self._fail(FailureReason.NO_PATH, f"no exact solution in {self.settings.time_limit:g} s "
                                              f"({self._slices} slices, {self._status})")

    def _succeed(self) -> None:
        t0 = time.perf_counter()
        self._path, self._length = extract_path(self._ss, self.settings)
        self._simplify_time = time.perf_counter() - t0
        self._goal_index, self._goal = self._reached_goal(self._path[-1])
        self._state = JobState.SUCCEEDED
        self._release()

    def _reached_goal(self, end: list[float]) -> tuple[int, list[float]]:
        """The given goal index and wrapped value of the goal the path ends at (the nearest one)."""
        k = min(range(len(self.query.goals)), key=lambda i: math.dist(self.query.goals[i], end))
        return self.query.goal_indices[k], list(self.query.goals[k])

    def _fail(self, reason: FailureReason, detail: str) -> None:
        self._state = JobState.FAILED
        self._reason = reason
        self._detail = detail
        self._release()

    def _release(self) -> None:
        """Drop every OMPL object the job holds (its SimpleSetup owns the rest)."""
        self._ss = None


def _counting(valid: Validity, counter: list[int]) -> Validity:
    """``valid`` as a callable that also counts its calls in ``counter[0]`` (no reference to the job)."""

    def counted(q: Sequence[float]) -> bool:
        counter[0] += 1
        return bool(valid(q))

    return counted


def _state_checker(valid: Validity, dim: int) -> Callable[[object], bool]:
    """An OMPL state-validity callback calling ``valid`` with the state's joint values as a list."""
    return lambda state: valid(state[0:dim])


def plan(start: Sequence[float], goals: Sequence[float] | Sequence[Sequence[float]], bounds: Bounds,
         valid: Validity, settings: PlannerSettings = PlannerSettings()) -> PlanResult:
    """Plan in one call (a ``PlanningJob`` stepped with its whole time limit)."""
    job = PlanningJob(start, goals, bounds, valid, settings)
    while not job.done:
        job.step(settings.time_limit)
    return job.result()
