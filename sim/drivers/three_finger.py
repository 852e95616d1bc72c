"""Sim driver ``sim.three_finger_pps``: the strawberry gripper (ThreeFingerGripper) on pybullet.

Builds a :class:`~harvest_bt.sim.grippers.three_finger.ThreeFingerGripperModel` in the world, welded
to ``mount`` (the arm's tool flange) or fixed in the world, and exposes it through the capability
interface. The PPS arrays on its fingers are a separate driver (``harvest_bt.sim.drivers.pps``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harvest_bt.robots.interfaces.gripper import ThreeFingerGripper
from harvest_bt.sim.drivers.mounting import attach, model_fields, mounting_arm
from harvest_bt.sim.grippers.three_finger import ThreeFingerGripperModel, ThreeFingerParams
from harvest_bt.sim.world import SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


class SimThreeFingerGripper(ThreeFingerGripper):
    """The pybullet three-finger gripper behind the ``ThreeFingerGripper`` interface.

    Args:
        world: the episode.
        mount: ``(body, link)`` of the tool flange, or None to fix the gripper in the world.
        offset: gripper frame in the mount link's frame (or its world pose when ``mount`` is None).
        **params: any :class:`ThreeFingerParams` field (e.g. ``steps_to_closure``); unknown keys raise.
    """

    def __init__(self, world: SimWorld, mount: tuple[int, int] | None = None,
                 offset: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), **params: Any) -> None:
        model_params = dataclass_from_mapping(ThreeFingerParams, params, "three-finger gripper parameter")
        self.model = ThreeFingerGripperModel(world, model_params, mount=mount, offset=offset)

    @property
    def steps_to_closure(self) -> int:
        return self.model.stepper.steps_to_closure

    @property
    def max_step_rate(self) -> float:
        return self.model.stepper.travel_rate

    @property
    def body(self) -> int:
        """The gripper's pybullet body (for collision worlds and ``plant.watch``)."""
        return self.model.body

    @property
    def tcp_local(self) -> tuple[float, float, float]:
        """The grasp centre (axis l on the approach axis) in the gripper frame."""
        return (0.0, 0.0, self.model.params.tcp_z)

    def move_steps(self, steps: int) -> None:
        self.model.stepper.move_steps(int(steps))

    def move_to_steps(self, steps: int) -> None:
        """Absolute move (pre-positioning near a fruit's size) at the travel acceleration."""
        self.model.stepper.move_to(int(steps))

    def open_fully(self) -> None:
        self.model.stepper.move_to(0)

    def stop(self) -> None:
        self.model.stepper.stop()

    def position_steps(self) -> int:
        return self.model.stepper.position

    def target_steps(self) -> int:
        return self.model.stepper.target

    def is_moving(self) -> bool:
        return self.model.stepper.moving

    def steps_for_width(self, diameter_m: float) -> int:
        """Stepper position at which the pads just touch a centred sphere of this diameter."""
        prm = self.model.params
        closure = (prm.open_radius_m - diameter_m / 2.0) / prm.stroke_m
        return int(round(min(1.0, max(0.0, closure)) * prm.steps_to_closure))


@dataclass(frozen=True)
class ThreeFingerDriverParams(ThreeFingerParams):
    """Profile parameters of ``sim.three_finger_pps``: the gripper model's, plus the force limit.

    ``max_force_n`` is the crop's damage limit on the total grip force (10 N for strawberries,
    Table II); force-regulating leaves read it and never command past it.
    """

    max_force_n: float = 10.0


class SimThreeFingerDriver(SimThreeFingerGripper):
    """The ``sim.three_finger_pps`` profile driver: the gripper welded to the arm's flange.

    Built as ``SimThreeFingerDriver(params, robot)`` after the arm. It is mounted on the flange with
    its approach axis along the tool's z, the arm ignores its contacts, and the crop watches it (so
    a fruit shifts as the gripper arrives, and grip forces are checked against the damage limit).
    The arm's ``tool_offset_m`` must put the TCP on the grasp centre (axis l).
    """

    capability = "gripper"
    Params = ThreeFingerDriverParams

    def __init__(self, params: ThreeFingerDriverParams, robot: Any) -> None:
        arm = mounting_arm(robot, "sim.three_finger_pps")
        super().__init__(robot.backend.scene.world, mount=(arm.body, arm.model.flange_link),
                         **model_fields(params, ThreeFingerParams))
        self.max_force_n = params.max_force_n
        attach(robot, arm, self.body, self.tcp_local)

    def safe_stop(self) -> None:
        """Runtime hook: release the fruit (open to F_ref = 0)."""
        self.open_fully()
