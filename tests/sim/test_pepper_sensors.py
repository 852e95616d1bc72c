"""The three thin-film sensors at the jaw end: one triggered = in place, three = the grip slid."""

import numpy as np
import pytest

from test_pepper_rig import rig


@pytest.mark.parametrize("sensor", [0, 1, 2])
def test_one_sensor_triggered_where_the_peduncle_is_clamped(sensor):
    r = rig(seed=7)
    pitch = r.gripper.model.params.sensor_pitch_m
    r.approach(depth_m=(1 - sensor) * pitch)          # + depth: the peduncle sits nearer the tips (sensor 0)
    r.grasp()
    reading = r.sensors.latest()
    assert reading.in_place and reading.position == sensor, reading
    assert reading.forces[sensor] == pytest.approx(17.3, abs=1.0)
    assert not reading.failed
    r.world.close()


def test_nothing_between_the_jaws_triggers_all_three():
    r = rig(seed=7)
    r.grasp()                                          # still at the stand-off: closes on nothing
    reading = r.sensors.latest()
    assert reading.failed and reading.count == 3, reading
    assert np.all(reading.forces > 2.5) and reading.forces.sum() < 17.3 + 0.5
    assert not r.gripper.holding() and r.gripper.width() < 5e-4
    r.world.close()


def test_a_peduncle_grasped_off_the_pad_triggers_none():
    r = rig(seed=7)
    r.approach(depth_m=-0.025)                        # clamped by the bare jaw behind the pad
    r.grasp()
    reading = r.sensors.latest()
    assert reading.count == 0 and r.gripper.holding(), reading
    r.world.close()


def test_the_grip_slides_off_the_end_three_triggered_fruit_stays():
    """Pull the gripper straight back: the plant bends until the jaws' friction gives, the peduncle slides
    out of the jaw ends, the jaws snap shut on each other: three sensors, and the fruit is still on the plant."""
    r = rig(seed=8)
    target = r.approach()
    r.grasp()
    assert r.sensors.latest().in_place
    counts, max_load = [], 0.0
    back = target - 0.2 * r.rotation[:, 2]
    steps = 240
    for k in range(1, steps + 1):
        r.place(target + (back - target) * k / steps)
        r.world.step()
        max_load = max(max_load, r.plant.load(r.fruit))
        counts.append(r.sensors.latest().count)
    r.run(0.5)
    reading = r.sensors.latest()
    assert reading.failed, reading
    assert 1 in counts and counts.index(3) > counts.index(1)
    assert r.fruit.truth.attached and not r.fruit.truth.damaged
    assert 12.0 < max_load < 0.5 * r.plant.strength(r.fruit)     # friction-limited, far below F_break
    events = r.world.drain_events()
    assert any(e["event"] == "plant_shook" for e in events)
    assert not any(e["event"] == "detach" for e in events)
    r.world.close()


def _readings(seed):
    r = rig(seed=seed)
    r.approach()
    r.grasp()
    out = []
    for _ in range(48):
        r.world.step()
        reading = r.sensors.latest()
        if not out or reading.seq != out[-1].seq:
            out.append(reading)
    r.world.close()
    return out


def test_rate_stamps_and_seeded_noise():
    a, b, c = _readings(9), _readings(9), _readings(10)
    assert [x.forces.tolist() for x in a] == [x.forces.tolist() for x in b]
    assert [x.forces.tolist() for x in a] != [x.forces.tolist() for x in c]
    stamps = np.array([x.stamp for x in a])
    assert np.diff(stamps).mean() == pytest.approx(0.02, abs=0.002)     # 50 Hz
    assert [x.seq for x in a] == list(range(a[0].seq, a[0].seq + len(a)))
    untouched = np.concatenate([[x.forces[0], x.forces[2]] for x in a])
    assert 0.0 <= untouched.min() and untouched.mean() < 0.1          # noise only, clipped at 0
    with pytest.raises(ValueError):
        a[0].forces[0] = 1.0
