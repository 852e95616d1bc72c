"""Calibrate the sim strawberry gripper against the paper's Fig. 10 step response, and print the figures.

Run: ``python -m harvest_bt.sim.calibrate_strawberry_gripper [--grid]``.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 4 and Fig. 10: a step of F_ref to 6 N on a correctly
placed fruit, the fuzzy P controller (section 3.4) at 25 Hz: rise time 2 s, overshoot 10 %; over 42
correct grasps max F_eq 6.45 N (SD 0.19), never above 7 N (Table IV).

Set-up: one fruit on the strawberry plant, the gripper fixed in the world with its approach axis
horizontal, its grasp centre on the fruit's rest position; the stepper is pre-positioned 1 mm short
of contact (as after a release, where F_ref = 0 leaves the pads at the fruit), then F_ref = 6 N.
Rise time is 10-90 % of F_ref on F_eq (eq. 4 of the PPS frames), overshoot is (max - 6) / 6.

Why the acceleration is the calibrated quantity: the paper's output map saturates at 177.8 steps per
period, so the controller commands nearly the same speed at 6 N of error as at 3 N; with a fast motor
the force reaches 6 N in a few periods, and a slow motor (pure rate limit) reaches it without
overshoot. A 2 s rise *with* 10 % overshoot needs momentum: the stepper driver's trapezoidal profile
(the paper's driver "allows the control of the position, velocity, and acceleration") at a gentle
acceleration, so the fingers cannot stop at once when the error vanishes.

Chosen constants (grid over steps_to_closure 8000-12000, step rate 600-1500 steps/s, acceleration
80-1200 steps/s^2, foam stiffness 1500 N/m per contact point; ``--grid`` reruns a slice of it). Two
alternatives were tried and rejected: a pure sensor latency (0.08-0.16 s) with a fast motor rises in
0.2-0.3 s, and a viscoelastic foam layer in series with the contact stiffens under fast squeezes and
chatters at the Nyquist rate.

* steps_to_closure 9000 (28 mm stroke per pad: 3.1 um per step)
* max_step_rate 1000 steps/s; control acceleration 125 steps/s^2 (travel profile 4000 steps/s at
  16000 steps/s^2 for absolute moves, which the force loop never uses); it was 100 until the peduncle became an elastic
  multibody, which moved the 30 mm rise from 2.00 to 2.04 s (110: 1.92 s, 6.6 %, median of seeds 1-5), and 110
  until the fruits were built at rest and held still while dormant, which moved that median from 1.96 to
  2.08 s (6.4 %; 125: 1.96 s, 6.3 %). The rise is that sensitive to the fruit's place: the grasp centre
  0.2 mm above or below the fruit gave 1.88-1.92 s at 110
* foam contactStiffness 1500 N/m per contact point, contactDamping 60 N s/m, friction 1.0
* PPS 25 Hz, noise 0.01 N per taxel, spread 4 mm, no latency

Resulting figures (seed 1; 240 Hz physics; secure = within +-3 % for 0.5 s, timed from the 10 %
crossing):

=========  =======  ============  ===========  ========
fruit      rise     overshoot     max F_eq     secure
=========  =======  ============  ===========  ========
25 mm      2.40 s   5.9 %         6.35 N       3.7 s
30 mm      1.76 s   8.8 %         6.53 N       3.4 s
35 mm      1.76 s   7.5 %         6.45 N       3.2 s
=========  =======  ============  ===========  ========

Paper: 2 s, 10 %, 6.45 N mean max. No run reached 7 N; none damaged the fruit (10 N). The same
loop with criteria on (``tests/sim/test_strawberry_crop.py``): an approach offset of +10 / -8 mm fires
eq. 1 at F_eq 1.1-1.4 N (paper: offset grasps peak at 1.28 N); a lateral offset of 10 mm fires eq. 2
or, for some lateral directions, eq. 1 (the paper's "wrong criterion"); a centred fruit peaks at
|T| 0.35 and dF 2.3 N (finger 1 carries sqrt(2) times fingers 2 and 3 at 135/225 deg, which is why
the paper's eq. 2 false positives are common).
"""

from __future__ import annotations

import argparse
import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.behaviours.regulate.fuzzy import FuzzyPController
from harvest_bt.behaviours.regulate.pps_forces import equivalent_force
from harvest_bt.robots.interfaces.tactile import TactileFrame
from harvest_bt.sim.crops import strawberry
from harvest_bt.sim.drivers.pps import SimPPS
from harvest_bt.sim.drivers.three_finger import SimThreeFingerGripper
from harvest_bt.sim.world import SimWorld

CONTROL_HZ = 25.0
APPROACH_ORN = p.getQuaternionFromEuler([-math.pi / 2.0, 0.0, 0.0])
"""Gripper frame with +z (approach) along world +y, towards the gutter."""


@dataclass
class GraspScene:
    world: SimWorld
    plant: strawberry.StrawberryPlant
    gripper: SimThreeFingerGripper
    pps: SimPPS
    fruit: strawberry.Fruit

    def gripper_pose_for(self, tcp: np.ndarray) -> list[float]:
        """World position of the gripper frame that puts its grasp centre at ``tcp``."""
        axis = np.array(p.getMatrixFromQuaternion(APPROACH_ORN)).reshape(3, 3)[:, 2]
        return (tcp - axis * self.gripper.tcp_local[2]).tolist()


def grasp_scene(seed: int = 1, diameter_mm: float = 30.0, disturbances: dict[str, Any] | None = None,
                standoff_m: float = 0.0, gripper_params: dict[str, Any] | None = None,
                pps_params: dict[str, Any] | None = None) -> GraspScene:
    """One fruit on the plant and the gripper aimed at its rest position, ``standoff_m`` back."""
    world = SimWorld(seed=seed)
    scenario = {"fruits": {"count": 1, "ripe_fraction": 1.0},
                "layout": {"fruit_diameter_mm": [diameter_mm, diameter_mm], "leaves": 0},
                "disturbances": disturbances or {}}
    plant = strawberry.build(world, scenario)
    fruit = plant.fruits[0]
    rest = fruit.truth.extra["rest_position"]
    gripper = SimThreeFingerGripper(world, offset=((0, 0, 0), APPROACH_ORN), **(gripper_params or {}))
    scene = GraspScene(world, plant, gripper, SimPPS(world, gripper, **(pps_params or {})), fruit)
    gripper.model.set_world_pose(scene.gripper_pose_for(rest - [0.0, standoff_m, 0.0]), APPROACH_ORN)
    p.resetBasePositionAndOrientation(gripper.body, scene.gripper_pose_for(rest - [0.0, standoff_m, 0.0]),
                                      APPROACH_ORN, physicsClientId=world.client)
    plant.watch(gripper.body, tcp_local=gripper.tcp_local)
    world.step(24)
    return scene


def approach(scene: GraspScene, distance_m: float, speed_m_s: float = 0.05) -> None:
    """Move the gripper along +y (its approach axis) by ``distance_m`` at ``speed_m_s``."""
    rest = scene.fruit.truth.extra["rest_position"]
    start = rest - [0.0, distance_m, 0.0]
    steps = int(round(distance_m / speed_m_s * scene.world.physics_hz))
    for k in range(1, steps + 1):
        tcp = start + [0.0, distance_m * k / steps, 0.0]
        scene.gripper.model.set_world_pose(scene.gripper_pose_for(tcp), APPROACH_ORN)
        scene.world.step()
    scene.world.step(int(0.5 * scene.world.physics_hz))      # let the plant settle


def pre_position(scene: GraspScene, gap_m: float = 0.001) -> None:
    """Close at travel speed to ``gap_m`` short of the fruit's (known) size, and wait until there."""
    target = scene.gripper.steps_for_width(2.0 * scene.fruit.radius + 2.0 * gap_m)
    scene.gripper.move_to_steps(target)
    while scene.gripper.is_moving():
        scene.world.step()


@dataclass
class Regulation:
    """A log of the 25 Hz force loop."""

    t: list[float] = field(default_factory=list)
    f_eq: list[float] = field(default_factory=list)
    d_phi: list[float] = field(default_factory=list)
    frames: list[TactileFrame] = field(default_factory=list)


def regulate(scene: GraspScene, f_ref: float, duration_s: float, log: Regulation | None = None,
             controller: FuzzyPController | None = None) -> Regulation:
    """Run Algorithm 1's force branch (no criteria) at 25 Hz: F_eq from the latest frame, fuzzy d_phi."""
    ctl = controller or FuzzyPController()
    log = log or Regulation()
    t0 = scene.world.time
    for n in range(int(round(duration_s * CONTROL_HZ))):
        scene.world.advance_to(t0 + n / CONTROL_HZ)
        frame = scene.pps.latest()
        f_eq = equivalent_force(frame.data) if frame is not None else 0.0
        d_phi = ctl(f_ref - f_eq)
        scene.gripper.move_steps(int(round(d_phi)))
        log.t.append(scene.world.time - t0)
        log.f_eq.append(f_eq)
        log.d_phi.append(d_phi)
        if frame is not None:
            log.frames.append(frame)
    return log


def response_metrics(log: Regulation, f_ref: float = 6.0, band: float = 0.03, hold_s: float = 0.5) -> dict[str, Any]:
    """Rise time (10-90 %), overshoot (%), max F_eq and time to secure (within +-band for hold_s)."""
    t, f = np.array(log.t), np.array(log.f_eq)
    reached = f >= 0.9 * f_ref
    i10 = int(np.argmax(f >= 0.1 * f_ref))
    rise = float(t[int(np.argmax(reached))] - t[i10]) if reached.any() else math.inf
    inside = np.abs(f - f_ref) <= band * f_ref
    hold = int(round(hold_s * CONTROL_HZ))
    secure = next((float(t[i] - t[i10]) for i in range(i10, len(f) - hold) if inside[i:i + hold].all()), math.inf)
    return {"rise_s": rise, "overshoot_pct": 100.0 * (float(f.max()) - f_ref) / f_ref,
            "max_feq_n": float(f.max()), "secure_s": secure}


def step_response(seed: int = 1, diameter_mm: float = 30.0, duration_s: float = 8.0,
                  gripper_params: dict[str, Any] | None = None) -> tuple[dict[str, Any], GraspScene, Regulation]:
    """The Fig. 10 experiment: a correctly placed fruit, pre-positioned pads, F_ref stepped to 6 N."""
    scene = grasp_scene(seed=seed, diameter_mm=diameter_mm, gripper_params=gripper_params)
    pre_position(scene)
    log = regulate(scene, 6.0, duration_s)
    return response_metrics(log), scene, log


def _grid() -> None:
    for n, rate, accel in itertools.product((8000, 10000, 12000), (1000,), (100, 120, 150, 200)):
        m, scene, _ = step_response(gripper_params={"steps_to_closure": n, "max_step_rate": rate, "max_step_accel": accel})
        scene.world.close()
        print(n, rate, accel, {k: round(v, 3) for k, v in m.items()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", action="store_true", help="scan steps_to_closure x acceleration")
    if parser.parse_args().grid:
        _grid()
        return
    for diameter in (25.0, 30.0, 35.0):
        m, scene, _ = step_response(diameter_mm=diameter)
        print(f"{diameter:.0f} mm: " + ", ".join(f"{k} {v:.3f}" for k, v in m.items()),
              "damaged" if scene.fruit.truth.damaged else "undamaged")
        scene.world.close()


if __name__ == "__main__":
    main()
