"""A test rig for the sweet-pepper world: one plant, the parallel gripper, its sensors and the cutter,
fixed in the world and moved by scripted poses (no arm), as the lab would test an end-effector.

The gripper frame is posed as the paper's grasp (III.C): its y axis along the peduncle towards the
node, its approach axis z horizontal-ish towards the plant, so the jaws close across the peduncle and
the cutter (on the +y side) cuts between the grip and the node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from harvest_bt.sim import props, ur5
from harvest_bt.sim.crops import sweet_pepper
from harvest_bt.sim.drivers.cutter import SimSwingCutter
from harvest_bt.sim.drivers.jaw_sensors import SimJawSensors
from harvest_bt.sim.drivers.parallel_jaw import SimParallelJaw
from harvest_bt.sim.world import SimWorld


def pepper_world(seed: int = 3, stem_mm: float = 8.0, tilt_deg: float = 0.0, count: int = 1, leaves: int = 0,
                 **layout) -> tuple[SimWorld, sweet_pepper.SweetPepperPlant]:
    world = SimWorld(seed=seed)
    props.add_floor(world.client)
    plant = sweet_pepper.build(world, {
        "fruits": {"count": count, "ripe_fraction": 1.0},
        "layout": {"stems": max(1, min(count, 3)), "leaves": leaves, "floor": False, **layout},
        "disturbances": {"stem_diameter_mm": [stem_mm, stem_mm], "peduncle_tilt_deg": [tilt_deg, tilt_deg]}})
    return world, plant


@dataclass
class Rig:
    world: SimWorld
    plant: sweet_pepper.SweetPepperPlant
    fruit: sweet_pepper.PepperFruit
    gripper: SimParallelJaw
    sensors: SimJawSensors
    cutter: SimSwingCutter
    rotation: np.ndarray

    @property
    def tcp_z(self) -> float:
        return self.gripper.tcp_local[2]

    def pose_at(self, tcp: np.ndarray) -> tuple[list[float], list[float]]:
        """Gripper-frame origin and quaternion that put the grasp centre at ``tcp``."""
        origin = tcp - self.rotation[:, 2] * self.tcp_z
        return origin.tolist(), ur5.quaternion(self.rotation)

    def place(self, tcp: np.ndarray) -> None:
        pos, orn = self.pose_at(tcp)
        self.gripper.model.set_world_pose(pos, orn)
        self.cutter.model.set_world_pose(pos, orn)

    def glide(self, start: np.ndarray, end: np.ndarray, seconds: float) -> None:
        """Move the grasp centre from ``start`` to ``end`` in a straight line, at constant speed."""
        steps = max(1, int(round(seconds * self.world.physics_hz)))
        for k in range(1, steps + 1):
            self.place(start + (end - start) * k / steps)
            self.world.step()

    def approach(self, depth_m: float = 0.0, lateral_m: float = 0.0, standoff_m: float = 0.08) -> np.ndarray:
        """Bring the open jaws in along the approach axis onto the picking point, shifted ``depth_m`` along
        the approach axis (+: the peduncle sits nearer the jaw tips) and ``lateral_m`` along the closing axis."""
        target = (self.fruit.truth.extra["picking_point"] - depth_m * self.rotation[:, 2]
                  + lateral_m * self.rotation[:, 0])
        self.glide(target - standoff_m * self.rotation[:, 2], target, 1.0)
        self.world.step(24)
        return target

    def run(self, seconds: float) -> None:
        self.world.step(int(round(seconds * self.world.physics_hz)))

    def grasp(self, force_n: float = 17.3) -> None:
        self.gripper.grasp(force_n)
        self.run(1.0)

    def cut_through(self) -> None:
        self.cutter.extend()
        self.run(1.6)
        self.cutter.cut()
        self.run(0.6)

    def events(self, name: str) -> list[dict]:
        return [e for e in self.world.drain_events() if e["event"] == name]


def grasp_frame(axis: np.ndarray) -> np.ndarray:
    """Gripper rotation: y along the peduncle (towards the node), z towards the plant (+y world), x = y x z."""
    y = axis / np.linalg.norm(axis)
    z = np.array([0.0, 1.0, 0.0]) - y[1] * y
    z /= np.linalg.norm(z)
    return np.stack([np.cross(y, z), y, z], axis=1)


def rig(seed: int = 3, stem_mm: float = 8.0, tilt_deg: float = 0.0, standoff_m: float = 0.08, **layout) -> Rig:
    world, plant = pepper_world(seed, stem_mm, tilt_deg, **layout)
    fruit = plant.fruits[0]
    rotation = grasp_frame(fruit.truth.extra["peduncle_axis"])
    start = fruit.truth.extra["picking_point"] - (standoff_m + 0.079) * rotation[:, 2]
    pose = (start.tolist(), ur5.quaternion(rotation))
    gripper = SimParallelJaw(world, offset=pose)
    sensors = SimJawSensors(world, gripper)
    cutter = SimSwingCutter(world, gripper, offset=pose, crop=plant)
    plant.watch(gripper.body, tcp_local=gripper.tcp_local)
    world.step(24)
    return Rig(world, plant, fruit, gripper, sensors, cutter, rotation)


def contact_force(world: SimWorld, body_a: int, link_a: int, body_b: int) -> float:
    return float(sum(cp[9] for cp in p.getContactPoints(bodyA=body_a, bodyB=body_b, linkIndexA=link_a,
                                                        physicsClientId=world.client)))
