"""Scenario files: the packaged ones load; every mistake is a located error; --set overrides."""

from __future__ import annotations

import re
import sys

import pytest

from harvest_bt.sim.crops.strawberry import Layout, ModelParams
from harvest_bt.sim.scenario import apply_override, load_scenario, scenario_names, validate

from harvest_bt.errors import ConfigError
from harvest_bt.yamlsrc import load_file, load_text

BASE = """\
scenario: test
crop: strawberry
fruits: {count: 4, ripe_fraction: 0.5}
robot_base:
  position: [0.0, 0.0, 0.6]
cameras:
  far: {position: [0.3, 0.0, 1.2], target: [0.0, 0.45, 0.85]}
disturbances:
  approach_offset_mm: [0, 3]
"""


@pytest.fixture
def write(tmp_path):
    def write(text: str):
        path = tmp_path / "scenario.yaml"
        path.write_text(text, encoding="utf-8")
        return path

    return write


def error_of(path) -> str:
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    return str(caught.value)


def test_packaged_scenarios_load():
    assert "strawberry_standard" in scenario_names()
    for name in scenario_names():
        scenario = load_scenario(name)
        assert scenario.scenario == name
    standard = load_scenario("strawberry_standard")
    assert isinstance(standard.layout, Layout) and isinstance(standard.model, ModelParams)
    assert standard.disturbances.stem_diameter_mm == (1.53, 2.69)
    assert standard.disturbances.leaf_interference is None  # left to the crop's default
    assert standard.cameras.far.width == 320 and standard.cameras.hand.fov_deg == 70.0


def test_a_minimal_scenario_takes_the_defaults(write):
    scenario = load_scenario(write(BASE))
    assert scenario.layout == Layout() and scenario.crate is None
    assert scenario.robot_base.yaw_deg == 0.0 and scenario.cameras.far.fov_deg == 60.0
    assert scenario.disturbances.approach_offset_mm == (0.0, 3.0)


CASES = {
    "unknown_top_key": (BASE + "disturbance: {}\n", "10:1",
                        "unknown key 'disturbance' (did you mean 'disturbances'?)"),
    "unknown_nested_key": (BASE + "  aproach_offset_mm: [0, 1]\n", "10:3",
                           "unknown key 'aproach_offset_mm' in 'disturbances' (did you mean 'approach_offset_mm'?)"),
    "wrong_type": (BASE.replace("count: 4", "count: six"), "3:17", "'fruits.count': expected int, got str 'six'"),
    "out_of_range": (BASE.replace("ripe_fraction: 0.5", "ripe_fraction: 1.5"), "3:35",
                     "'fruits.ripe_fraction' must be in [0, 1], got 1.5"),
    "reversed_range": (BASE.replace("[0, 3]", "[3, 0]"), "9:23",
                       "'disturbances.approach_offset_mm' is a [lo, hi] range but lo 3 is above hi 0"),
    "short_vector": (BASE.replace("[0.0, 0.0, 0.6]", "[0.0, 0.6]"), "5:13",
                     "'robot_base.position': expected tuple[float, float, float] (3 items), got 2 items"),
    "unknown_crop": (BASE.replace("crop: strawberry", "crop: strawbery"), "2:7",
                     "unknown crop 'strawbery' (did you mean 'strawberry'?); crops: strawberry, apple, sweet_pepper"),
    "missing_key": (BASE.replace("robot_base:\n  position: [0.0, 0.0, 0.6]\n", ""), "1:1",
                    "missing key 'robot_base'"),
    "missing_nested_key": (BASE.replace("position: [0.3, 0.0, 1.2], ", ""), "7:8",
                           "missing key 'position' in 'cameras.far'"),
    "camera_fov": (BASE.replace("target: [0.0, 0.45, 0.85]", "target: [0.0, 0.45, 0.85], fov_deg: 200"), "7:72",
                   "'cameras.far.fov_deg' must be in [1, 170], got 200"),
    "layout_unknown_key": (BASE + "layout: {row_lenght_m: 0.5}\n", "10:10",
                           "unknown key 'row_lenght_m' in 'layout' (did you mean 'row_length_m'?)"),
    "layout_wrong_type": (BASE + "layout:\n  leaves: many\n", "11:11", "'layout.leaves': expected int, got str 'many'"),
    "model_wrong_type": (BASE + "model: {damage_force_n: high}\n", "10:25",
                         "'model.damage_force_n': expected float, got str 'high'"),
    "not_a_mapping": (BASE + "crate: [1, 2]\n", "10:8", "'crate' must be a mapping"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_validation_errors_are_located(write, case):
    text, where, message = CASES[case]
    path = write(text)
    assert error_of(path) == f"{path}:{where}: {message}"


def test_every_problem_is_reported_in_one_pass(write):
    text = BASE.replace("count: 4", "count: 0").replace("[0, 3]", "[0, 99]") + "colour: red\n"
    path = write(text)
    lines = error_of(path).splitlines()
    assert lines == [
        f"{path}:3:17: 'fruits.count' must be in [1, 200], got 0",
        f"{path}:9:23: 'disturbances.approach_offset_mm' must be in [-50, 50], got [0, 99]",
        f"{path}:10:1: unknown key 'colour'",
    ]


def test_a_crop_without_a_world_module_is_a_located_error(write, monkeypatch):
    monkeypatch.setitem(sys.modules, "harvest_bt.sim.crops.apple", None)  # makes the import fail
    path = write(BASE.replace("crop: strawberry", "crop: apple"))
    assert error_of(path) == f"{path}:2:7: crop 'apple' has no world yet (no module harvest_bt.sim.crops.apple)"


def test_a_scenario_must_be_a_mapping(write):
    path = write("- just\n- a list\n")
    assert error_of(path) == f"{path}:1:1: a scenario must be a mapping"


def test_unknown_scenario_name_suggests_the_packaged_one():
    with pytest.raises(ConfigError, match=re.escape("no scenario 'strawberry_standart' (did you mean "
                                                     "'strawberry_standard'?)")):
        load_scenario("strawberry_standart")


# ----------------------------------------------------------------------------------------------------
# --set scenario.KEY=VALUE


def test_override_replaces_a_range(write):
    raw = load_file(write(BASE))
    apply_override(raw, "disturbances.approach_offset_mm", "[8, 12]")
    assert validate(raw, "x").disturbances.approach_offset_mm == (8.0, 12.0)


def test_overrides_reach_keys_the_file_does_not_have():
    scenario = load_scenario("strawberry_standard", {
        "disturbances.leaf_interference": "0.3",
        "layout.leaves": "2",
        "model.damage_force_n": "12",
        "fruits": "{count: 2, ripe_fraction: 1.0}",
        "robot_base.yaw_deg": 45,
    })
    assert scenario.disturbances.leaf_interference == 0.3
    assert scenario.layout.leaves == 2 and scenario.model.damage_force_n == 12.0
    assert (scenario.fruits.count, scenario.fruits.ripe_fraction) == (2, 1.0)
    assert scenario.robot_base.yaw_deg == 45.0


def test_override_of_an_unknown_key_is_a_located_error(write):
    raw = load_file(write(BASE))
    with pytest.raises(ConfigError) as caught:
        apply_override(raw, "disturbances.aproach_offset_mm", "[8, 12]")
    assert str(caught.value) == ("--set scenario.disturbances.aproach_offset_mm: unknown scenario key "
                                 "'aproach_offset_mm' in 'disturbances' (did you mean 'approach_offset_mm'?)")
    with pytest.raises(ConfigError, match=re.escape("unknown scenario key 'layuot' (did you mean 'layout'?)")):
        apply_override(raw, "layuot.leaves", "3")
    with pytest.raises(ConfigError, match=re.escape("unknown scenario key 'leafs' in 'layout' (did you mean "
                                                     "'leaves'?)")):
        apply_override(raw, "layout.leafs", "3")


def test_a_bad_override_value_is_located_at_the_set(write):
    with pytest.raises(ConfigError) as caught:
        load_scenario(write(BASE), {"fruits.ripe_fraction": "2"})
    assert str(caught.value) == ("--set scenario.fruits.ripe_fraction: 'fruits.ripe_fraction' must be in [0, 1], "
                                 "got 2")


def test_override_does_not_touch_other_locations(write):
    raw = load_text(BASE, "f.yaml")
    apply_override(raw, "fruits.count", "5")
    with pytest.raises(ConfigError) as caught:
        apply_override(raw, "crop", "pear")
        validate(raw, "f.yaml")
    assert str(caught.value).startswith("--set scenario.crop: unknown crop 'pear'")
