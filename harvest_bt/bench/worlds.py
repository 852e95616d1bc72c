"""The crop worlds benchmarks run on: a packaged robot profile and standard scenario per crop.

A crop is measured when both its profile and its scenario ship with the package, so a benchmark
picks up a new crop world as soon as it exists.
"""

from __future__ import annotations

from dataclasses import dataclass

from harvest_bt.robot import Robot, load_profile, packaged

# crop, robot profile, standard scenario, pre-grasp stand-off (clear of the fruit with the gripper open)
CROP_WORLDS = (
    ("strawberry", "sim_strawberry", "strawberry_standard", 0.08),
    ("apple", "sim_apple", "apple_standard", 0.13),
    ("sweet_pepper", "sim_pepper", "sweet_pepper_standard", 0.13),
)


@dataclass(frozen=True)
class CropWorld:
    crop: str
    profile: str
    scenario: str
    standoff_m: float

    def robot(self, seed: int) -> Robot:
        """A fresh robot in this world's standard scenario."""
        return Robot(load_profile(packaged("harvest_bt.robots", self.profile)), self.scenario, seed)


def available() -> list[CropWorld]:
    return [CropWorld(*world) for world in CROP_WORLDS
            if packaged("harvest_bt.robots", world[1]) and packaged("harvest_bt.sim.scenarios", world[2])]
