"""Sim driver ``sim.parallel_jaw``: the sweet-pepper gripper (ParallelGripper) on pybullet.

Builds a :class:`~harvest_bt.sim.grippers.parallel_jaw.ParallelJawModel` welded to ``mount`` (the arm's
tool flange) or fixed in the world, and exposes it through the capability interface. The thin-film
sensors on its jaw and the swing cutter beside it are separate drivers (``sim.jaw_sensors``,
``sim.swing_cutter``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harvest_bt.robots.interfaces.parallel_gripper import ParallelGripper
from harvest_bt.sim.drivers.mounting import attach, model_fields, mounting_arm
from harvest_bt.sim.grippers.parallel_jaw import ParallelJawModel, ParallelJawParams
from harvest_bt.sim.world import SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]
MOVING_SPEED_MPS = 0.001
"""Jaw speed above which the jaws count as moving."""
ARRIVED_M = 0.0005
"""Distance from the target width within which the jaws count as arrived."""


class SimParallelJaw(ParallelGripper):
    """The pybullet parallel gripper behind the ``ParallelGripper`` interface.

    Args:
        world: the episode.
        mount: ``(body, link)`` of the tool flange, or None to fix the gripper in the world.
        offset: gripper frame in the mount link's frame (or its world pose when ``mount`` is None).
        **params: any :class:`ParallelJawParams` field; unknown keys raise.
    """

    def __init__(self, world: SimWorld, mount: tuple[int, int] | None = None,
                 offset: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), **params: Any) -> None:
        model_params = dataclass_from_mapping(ParallelJawParams, params, "parallel-jaw gripper parameter")
        self.model = ParallelJawModel(world, model_params, mount=mount, offset=offset)

    @property
    def body(self) -> int:
        """The gripper's pybullet body (for collision worlds and ``plant.watch``)."""
        return self.model.body

    @property
    def tcp_local(self) -> tuple[float, float, float]:
        """The grasp centre (the middle thin-film sensor on the pad centre line) in the gripper frame."""
        return (0.0, 0.0, self.model.params.tcp_z)

    @property
    def max_width_m(self) -> float:
        return self.model.params.max_width_m

    @property
    def force_range_n(self) -> tuple[float, float]:
        return self.model.params.min_force_n, self.model.params.max_force_n

    def move(self, width_m: float, force_n: float) -> None:
        self.model.command(width_m, force_n)

    def open_fully(self) -> None:
        self.model.command(self.max_width_m, self.model.servo.force_limit)

    def stop(self) -> None:
        self.model.hold()

    def width(self) -> float:
        return self.model.width()

    def target_width(self) -> float:
        return self.model.servo.target_width

    def force(self) -> float:
        """The servo's force per jaw: the mean of the two jaw drives (what its current reports)."""
        return float(self.model.jaw_forces().mean())

    def _speed(self) -> float:
        return float(abs(self.model.joint_state()[1]).max())

    def is_moving(self) -> bool:
        if self._speed() > MOVING_SPEED_MPS:
            return True
        return not self.model.servo.settled_setpoint and not self._stalled()

    def _stalled(self) -> bool:
        return self.force() >= 0.95 * self.model.servo.force_limit

    def holding(self) -> bool:
        """Stalled short of the target, squeezing at the force, with something between the pads."""
        short = self.width() > self.target_width() + ARRIVED_M
        return short and self._stalled() and self._speed() <= MOVING_SPEED_MPS and self.width() > ARRIVED_M


@dataclass(frozen=True)
class ParallelJawDriverParams(ParallelJawParams):
    """Profile parameters of ``sim.parallel_jaw``: the gripper model's, plus the grasp force.

    ``grasp_force_n`` is the paper's F_e (17.3 N), the force grasping leaves command.
    """

    grasp_force_n: float = 17.3

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.min_force_n <= self.grasp_force_n <= self.max_force_n:
            raise ValueError(f"grasp_force_n {self.grasp_force_n} is outside [{self.min_force_n}, {self.max_force_n}]")


class SimParallelJawDriver(SimParallelJaw):
    """The ``sim.parallel_jaw`` profile driver: the gripper welded to the arm's flange.

    Built as ``SimParallelJawDriver(params, robot)`` after the arm, its approach axis along the tool's
    z; the arm ignores its contacts and the crop watches it (fruits near its grasp centre wake). The
    arm's ``tool_offset_m`` must put the TCP on the grasp centre.
    """

    capability = "gripper"
    Params = ParallelJawDriverParams

    def __init__(self, params: ParallelJawDriverParams, robot: Any) -> None:
        arm = mounting_arm(robot, "sim.parallel_jaw")
        super().__init__(robot.backend.scene.world, mount=(arm.body, arm.model.flange_link),
                         **model_fields(params, ParallelJawParams))
        self.grasp_force_n = params.grasp_force_n
        self.max_force_n = params.max_force_n
        attach(robot, arm, self.body, self.tcp_local)

    def safe_stop(self) -> None:
        """Runtime hook: open the jaws (the paper's failure response: the gripper opens)."""
        self.open_fully()
