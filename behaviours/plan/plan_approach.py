"""``plan_approach``: a collision-free joint path to the pre-grasp pose of a target fruit.

Reference: the sweet-pepper paper's approach to a picking point (seeds/002, III.C: the end-effector
approaches along the grasp pose's axis); its failure (b), "the arm hit the plant", is what the
validity check against the collision copy of the world prevents.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.common.poses import backed_off, facing, horizontal_from
from harvest_bt.behaviours.plan.joint_planner import FailureReason, JobState
from harvest_bt.behaviours.plan.planning import PlanningLeaf, PlanningParams
from harvest_bt.leaf import Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class PlanApproachParams(PlanningParams):
    standoff_m: float = 0.08
    """Distance of the pre-grasp pose from the fruit's centre, back along the approach axis."""
    approach: Literal["horizontal", "from_below"] = "horizontal"
    """Approach direction: horizontally from the robot's side, or straight up from below."""
    segment_steps: int = 6
    """Configurations checked along the final straight approach (pre-grasp to grasp)."""
    target_margin_m: float = 0.01
    """Obstacles this close to the fruit's surface (its own peduncle, the fruit) may be touched on the
    final approach, and only there."""
    yaw_options_deg: tuple[float, ...] = (0.0,)
    """Turns of a horizontal approach about the vertical, tried in this order until one has a free
    pre-grasp configuration and straight approach (``[0, 20, -20]``: past a neighbouring fruit)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.standoff_m <= 0 or self.segment_steps < 1 or self.target_margin_m < 0:
            raise ValueError("standoff_m and segment_steps must be positive, target_margin_m not negative")
        if not self.yaw_options_deg:
            raise ValueError("yaw_options_deg needs at least one direction")


@register_leaf("plan_approach")
class PlanApproach(PlanningLeaf):
    """Computes the pre-grasp pose for the target, solves IK, checks the goal and plans with OMPL.

    The grasp pose faces the fruit along the approach direction (tool z) with the tool's x axis up;
    the pre-grasp pose stands ``standoff_m`` back. Every IK solution of the pre-grasp pose from which
    the straight final approach is reachable and free (the target fruit and its peduncle excluded,
    on that segment only) is a goal; the joint path to one of them is planned in time slices
    (``checks_per_tick``) against the collision copy of the world: plant stems, leaves, other
    fruit, the crate, the floor and the arm itself.

    Ports:
        target (in): the fruit to approach (``position`` in metres, world frame; from ``detect``).
        trajectory (out): joint waypoints from the present joints to the pre-grasp configuration.

    Returns:
        RUNNING while planning (the tree keeps ticking).
        SUCCESS when a path is ready in ``trajectory``.
        FAILURE with one of these reasons (also in the ``plan`` event): "IK unreachable" (no joint
        solution of the pre-grasp pose, or the approach line leaves the workspace), "start in
        collision", "goal in collision" (every pre-grasp configuration or approach line collides),
        "goal out of bounds", "no path within the time limit".
    """

    Params = PlanApproachParams
    ports = (
        Port("target", "in", dict, "the fruit to approach: {position: [x, y, z], ...}"),
        Port("trajectory", "out", list, "joint waypoints to the pre-grasp configuration"),
    )

    def initialise(self) -> None:
        self._failure: str | None = None
        target = self.read("target")
        if not target or "position" not in target:
            self._failure = "no target to approach"
            return
        checker = self.arm.collision_world()       # a start in collision: start_plan fixes it or fails
        position = np.asarray(target["position"], dtype=float)
        radius = float(target.get("radius", 0.015))
        target_bodies = tuple(checker.bodies_near(position, radius + self.params.target_margin_m))
        self._line_failure = FailureReason.GOAL_IN_COLLISION.value
        self._line_detail = "every pre-grasp configuration collides"
        reached = False
        for yaw in self._directions():
            grasp = facing(position, self._direction(position, yaw))
            goals = self.arm.ik(backed_off(grasp, self.params.standoff_m))
            reached = reached or bool(goals)
            free = [q for q in goals if checker.is_valid(q) and self._line_free(q, grasp, checker, target_bodies)]
            if free:
                self.start_plan(free, self.params)
                return
        self._failure = self._line_failure if reached else FailureReason.IK_UNREACHABLE.value
        detail = self._line_detail if reached else "no IK solution of the pre-grasp pose"
        self.emit("plan", purpose="approach", reason=self._failure, detail=detail)

    def _directions(self) -> tuple[float, ...]:
        return self.params.yaw_options_deg if self.params.approach == "horizontal" else (0.0,)

    def _direction(self, position: np.ndarray, yaw_deg: float = 0.0) -> np.ndarray:
        if self.params.approach == "from_below":
            return np.array([0.0, 0.0, 1.0])
        x, y, z = horizontal_from(self.arm.base[:3, 3], position)
        c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
        return np.array([c * x - s * y, s * x + c * y, z])

    def _line_free(self, q_pre: np.ndarray, grasp: np.ndarray, checker: Any, target_bodies: tuple) -> bool:
        """Can the tool go straight from this pre-grasp configuration to the grasp pose?

        The grasp configuration is the IK solution of the grasp pose nearest this one (the same arm
        branch), and the joint-space line between the two is checked at ``segment_steps`` points:
        over a few centimetres it stays within millimetres of the tool's straight line, which the
        arm then follows exactly. The checks use the arm model's final-approach shape of the tool
        (``approach=True``: the pads pre-closed), where it has one.
        """
        # seeded with q_pre, so that joints with a whole turn of range come out on q_pre's side of it
        near = min(self.arm.ik(grasp, seed=q_pre), key=lambda q: float(np.max(np.abs(q - q_pre))), default=None)
        if near is None or np.max(np.abs(near - q_pre)) > 1.0:  # no solution, or the arm would flip
            self._line_failure = FailureReason.IK_UNREACHABLE.value
            self._line_detail = "the straight approach leaves the workspace"
            return False
        steps = self.params.segment_steps
        line = (q_pre + (near - q_pre) * k / steps for k in range(1, steps + 1))
        if not checker.path_is_valid(line, target_bodies, approach=True):
            self._line_failure = FailureReason.GOAL_IN_COLLISION.value
            self._line_detail = "the straight approach to the fruit collides"
            return False
        return True

    def update(self) -> Status:
        if self._failure is not None:
            return self.failed(self._failure)
        state = self.poll_plan()
        if state is JobState.RUNNING:
            return Status.RUNNING
        self.emit_plan("approach")
        if state is JobState.SUCCEEDED:
            self.write("trajectory", self.planned_path())
            return Status.SUCCESS
        return self.failed(self.plan_failure_reason())
