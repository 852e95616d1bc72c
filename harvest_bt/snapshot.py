"""``harvest-bt snapshot``: the initial scene of a scenario, rendered to a PNG.

The scenario's world is built as an episode builds it (same seed, same ``--set scenario.*``
overrides): with ``--robot PROFILE`` the whole robot of a simulated profile stands in it (arm at
home, gripper, cameras), without one only the world (floor, pedestal, crate, crop). The picture is
taken at t = 0 from a viewpoint of ``harvest_bt.sim.render``: ``view`` (third person, default),
``side``, ``top``, ``far`` (the scenario's far camera) or, with a robot, ``hand`` and any other
camera of its profile.
"""

from __future__ import annotations

from pathlib import Path

from harvest_bt.episode import split_sets
from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.robot import Robot, load_profile, resolve


def snapshot(scenario: str, out: str, robot: str | None = None, camera: str = "view", seed: int = 0,
             sets: tuple[str, ...] = ()) -> tuple[int, int]:
    """Render the scenario's initial scene from ``camera`` to the PNG file ``out``; return (width, height)."""
    params, overrides = split_sets(sets)
    problems = [Problem(Location("--set"), f"'{key}': snapshot takes only scenario.KEY=VALUE") for key in params]
    if Path(out).suffix.lower() != ".png":
        problems.append(Problem(Location("--out"), f"'{out}': the file must end in .png"))
    elif not Path(out).parent.is_dir():
        problems.append(Problem(Location("--out"), f"'{out}': there is no folder '{Path(out).parent}'"))
    if robot is None and camera == "hand":
        problems.append(Problem(Location("--camera"), "the hand camera needs a robot: add --robot PROFILE"))
    profile = None
    if robot is not None:
        profile = load_profile(resolve(robot, "harvest_bt.robots", "robot profile", where=Location("--robot")))
        if not profile.simulated:
            problems.append(Problem(Location("--robot"), f"'{profile.name}' is not a simulated robot"))
    if problems:
        raise ConfigError(problems)

    from PIL import Image

    from harvest_bt.sim.render import render, viewpoint
    from harvest_bt.sim.scenario import load_scenario
    from harvest_bt.sim.scene import build_scene

    built = scene = None
    try:
        if profile is not None:
            built = Robot(profile, scenario, seed, overrides)
            scene, drivers = built.backend.scene, built.drivers
        else:
            scene, drivers = build_scene(load_scenario(scenario, overrides), seed), {}
        try:
            view = viewpoint(scene, camera, drivers)
        except KeyError as exc:
            raise ConfigError(Problem(Location("--camera"), str(exc.args[0]))) from None
        Image.fromarray(render(scene.world.client, view)).save(out)
        return view.size
    finally:
        if built is not None:
            built.close()
        elif scene is not None:
            scene.world.close()
