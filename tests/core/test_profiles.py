"""Robot profiles: strict validation with exact locations, and the capability check of a tree."""

from __future__ import annotations

import pytest

from harvest_bt.episode import EpisodeConfig, prepare
from harvest_bt.errors import ConfigError
from harvest_bt.robot import load_profile

GOOD = """robot: test_robot
tick_hz: 25
simulation: {driver: sim.pybullet}
arm: {driver: sim.ur5, tool_offset_m: 0.025}
"""

CASES = {
    "unknown_key": (GOOD + "grippr: {driver: sim.three_finger_pps}\n", "5:1",
                    "unknown key 'grippr' in a robot profile (did you mean 'gripper'?)"),
    "unknown_driver": (GOOD + "gripper: {driver: sim.three_fingers}\n", "5:19",
                       "unknown driver 'sim.three_fingers' (did you mean 'sim.three_finger_pps'?)"),
    "wrong_capability": (GOOD + "gripper: {driver: sim.ur5}\n", "5:19", "driver 'sim.ur5' provides 'arm', not 'gripper'"),
    "unknown_parameter": (GOOD.replace("tool_offset_m", "tool_ofset_m"), "4:24",
                          "unknown parameter 'tool_ofset_m' for driver 'sim.ur5' (did you mean 'tool_offset_m'?)"),
    "mistyped_parameter": (GOOD.replace("0.025", "long"), "4:39",
                           "parameter 'tool_offset_m' of driver 'sim.ur5': expected float, got str 'long'"),
    "bad_tick_rate": (GOOD.replace("tick_hz: 25", "tick_hz: -1"), "2:10", "'tick_hz' must be a positive number"),
    "no_driver": (GOOD + "tactile: {rate_hz: 25}\n", "5:10", "'tactile' needs a mapping with 'driver: NAME'"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_profile_errors_are_located(name, write_tree):
    text, where, message = CASES[name]
    path = write_tree(text, "robot.yaml")
    with pytest.raises(ConfigError) as info:
        load_profile(path)
    rendered = [str(p) for p in info.value.problems]
    assert any(line.startswith(f"{path}:{where}: ") and message in line for line in rendered), rendered


def test_a_leaf_needing_a_missing_capability_is_located_in_the_tree(write_tree):
    write_tree(GOOD, "robot.yaml")
    tree = write_tree("tree: t\nrobot: robot.yaml\nscenario: strawberry_standard\nroot:\n"
                      "  detect: {crop: strawberry, targets: '{targets}'}\n")
    with pytest.raises(ConfigError) as info:
        prepare(EpisodeConfig(tree=str(tree)))
    assert [str(p) for p in info.value.problems] == [
        f"{tree}:5:3: leaf 'detect' needs the capability 'far_camera', which robot 'test_robot' "
        f"({tree.parent / 'robot.yaml'}) does not have"]


def test_a_tree_needing_a_robot_without_one_is_an_error(write_tree):
    tree = write_tree("tree: t\nroot:\n  home: {}\n")
    with pytest.raises(ConfigError, match="the tree's leaves need the capabilities arm: name a robot"):
        prepare(EpisodeConfig(tree=str(tree)))


def test_the_packaged_profile_and_tree_validate():
    prepared = prepare(EpisodeConfig(tree="strawberry"))
    assert prepared.profile.name == "sim_strawberry" and prepared.scenario == "strawberry_standard"
    assert {"arm", "gripper", "tactile", "far_camera", "hand_camera", "workcell"} <= set(prepared.profile.drivers)
    assert prepared.tick_hz == 25.0


def test_a_driver_whose_package_is_missing_names_the_package():
    from harvest_bt.drivers import DriverEntry
    from harvest_bt.errors import DependencyMissing, Location

    entry = DriverEntry("real.ur5", "arm", "rtde_control_not_installed:URArm")
    with pytest.raises(DependencyMissing, match="driver 'real.ur5' needs the package 'rtde-control-not-installed': "
                                                "pip install rtde-control-not-installed"):
        entry.load(Location("robot.yaml", 4, 6))
