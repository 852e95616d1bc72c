"""The crop worlds benchmarks run on: a packaged robot profile and standard scenario per crop.

A crop is measured when both its profile and its scenario ship with the package, so a benchmark
picks up a new crop world as soon as it exists.
"""

from __future__ import annotations

from dataclasses import dataclass

from harvest_bt.robot import Robot, load_profile, packaged

CROP_WORLDS = (
    ("strawberry", "sim_strawberry", "strawberry_standard"),
    ("apple", "sim_apple", "apple_standard"),
    ("sweet_pepper", "sim_pepper", "sweet_pepper_standard"),
)


@dataclass(frozen=True)
class CropWorld:
    crop: str
    profile: str
    scenario: str

    def robot(self, seed: int) -> Robot:
        """A fresh robot in this world's standard scenario."""
        return Robot(load_profile(packaged("harvest_bt.robots", self.profile)), self.scenario, seed)


def available() -> list[CropWorld]:
    return [CropWorld(crop, profile, scenario) for crop, profile, scenario in CROP_WORLDS
            if packaged("harvest_bt.robots", profile) and packaged("harvest_bt.sim.scenarios", scenario)]
