"""UR5 kinematics: numpy DH forward kinematics against pybullet, and the analytic IK."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.sim import ur5

from tests.sim.conftest import random_pose_q


@pytest.fixture(scope="module")
def placed():
    """A UR5 loaded in its own client with a rotated, shifted base and a 12 cm tool."""
    client = p.connect(p.DIRECT)
    base = ur5.base_transform((0.3, -0.2, 0.75), 37.0)
    body = ur5.load_ur5(client, base, tool_offset=0.12)
    yield client, body, ur5.UR5Kinematics(base, 0.12)
    p.disconnect(client)


def test_fk_matches_pybullet_link_frames(placed):
    client, body, kin = placed
    rng = np.random.default_rng(7)
    for _ in range(40):
        q = rng.uniform(-2 * math.pi, 2 * math.pi, 6)
        for j, value in zip(body.joints, q):
            p.resetJointState(body.body, j, value, physicsClientId=client)
        expected = kin.link_frames(q)
        for link in range(8):  # six moving links, flange, tcp
            state = p.getLinkState(body.body, link, computeForwardKinematics=True, physicsClientId=client)
            np.testing.assert_allclose(ur5.pose_matrix(state[4], state[5]), expected[link], atol=2e-6)
        np.testing.assert_allclose(kin.fk(q), expected[-1], atol=1e-12)


def test_tcp_is_tool_offset_along_flange_z(placed):
    _, _, kin = placed
    q = np.array([0.3, -1.1, 1.2, -0.4, 0.9, 2.0])
    flange, tcp = kin.flange(q), kin.fk(q)
    np.testing.assert_allclose(tcp[:3, 3], flange[:3, 3] + 0.12 * flange[:3, 2], atol=1e-12)
    np.testing.assert_allclose(tcp[:3, :3], flange[:3, :3], atol=1e-12)


def test_zero_pose_matches_published_dh():
    """At q = 0 the UR5 stretches along -x: flange at (a2 + a3, -(d4 + d6), d1 - d5)."""
    flange = ur5.flange_fk(np.zeros(6))
    np.testing.assert_allclose(flange[:3, 3], [-0.425 - 0.39225, -(0.10915 + 0.0823), 0.089159 - 0.09465], atol=1e-12)


def test_ik_round_trip_on_random_reachable_poses(placed):
    _, _, kin = placed
    rng = np.random.default_rng(11)
    for _ in range(150):
        q = random_pose_q(rng)
        pose = kin.fk(q)
        solutions = kin.ik(pose, seed=q)
        assert solutions, "a pose made by FK must be reachable"
        np.testing.assert_allclose(solutions[0], q, atol=1e-7)
        for solution in solutions:
            np.testing.assert_allclose(kin.fk(solution), pose, atol=1e-9)
            assert np.all(solution >= kin.lower) and np.all(solution <= kin.upper)
        distances = [np.linalg.norm(s - q) for s in solutions]
        assert distances == sorted(distances)


def test_generic_pose_has_eight_distinct_solutions():
    kin = ur5.UR5Kinematics()
    pose = kin.fk([0.4, -1.3, 1.1, -1.0, 1.2, 0.3])
    solutions = kin.ik(pose)
    assert len(solutions) == 8
    branches = {(round(s[0], 3), round(math.cos(s[4]), 3), round(s[2], 3)) for s in solutions}
    assert len(branches) == 8


def test_unreachable_pose_has_no_solution():
    kin = ur5.UR5Kinematics()
    pose = np.eye(4)
    pose[:3, 3] = [1.5, 0.0, 0.3]  # the UR5 reaches about 0.85 m
    assert kin.ik(pose) == []
    pose[:3, 3] = [0.0, 0.0, 0.3]  # inside the shoulder offset cylinder (radius d4)
    assert kin.ik_raw(pose) == []


def test_solutions_are_wrapped_into_narrow_limits_nearest_the_seed():
    lower, upper = np.full(6, -math.pi), np.full(6, math.pi)
    kin = ur5.UR5Kinematics(lower=lower, upper=upper)
    q = np.array([3.0, -1.0, 1.5, -2.0, 1.0, -3.0])
    seed = q + 2 * math.pi * np.array([1, 0, 0, 0, 0, -1])  # outside the limits: wrapping must bring it back
    solutions = kin.ik(kin.fk(q), seed=seed)
    assert all(np.all(s >= lower) and np.all(s <= upper) for s in solutions)
    np.testing.assert_allclose(solutions[0], q, atol=1e-7)
    assert ur5.wrap_to_limits(np.array([3.0] * 6), np.zeros(6), np.full(6, -0.5), np.full(6, 0.5)) is None


def test_wrist_singularity_keeps_the_hint_for_the_last_joint():
    kin = ur5.UR5Kinematics()
    q = np.array([0.2, -1.2, 1.4, -0.3, 0.0, 0.0])  # q5 = 0: only q4 + q6 is determined
    pose = kin.fk(q)
    solutions = kin.ik(pose, seed=[0, 0, 0, 0, 0, 0.7])
    assert solutions
    for solution in solutions:
        np.testing.assert_allclose(kin.fk(solution), pose, atol=1e-6)
    assert any(abs(s[5] - 0.7) < 1e-9 for s in solutions)


def test_the_same_pose_asked_again_keeps_each_seed_and_each_singular_hint():
    """ik_raw keeps the last pose's solutions (a planning leaf asks once per seed); at the wrist
    singularity they depend on the hint, so a second hint is honoured, and a caller's edits never leak."""
    kin = ur5.UR5Kinematics()
    pose = kin.fk(np.array([0.3, -1.1, 1.2, -0.4, 0.9, 0.5]))
    first = kin.ik_raw(pose)
    first[0][:] = 9.0
    again = kin.ik_raw(pose, q6_hint=2.0)
    assert all(np.abs(q).max() <= math.pi for q in again)
    np.testing.assert_allclose(kin.fk(again[0]), pose, atol=1e-6)
    for seed in (np.zeros(6), np.full(6, 5.0), np.full(6, -5.0)):
        fresh = ur5.UR5Kinematics().ik(pose, seed=seed)           # nothing kept: the reference
        served = kin.ik(pose, seed=seed)
        assert len(served) == len(fresh) and all(np.array_equal(a, b) for a, b in zip(served, fresh))
    singular = kin.fk(np.array([0.2, -1.2, 1.4, -0.3, 0.0, 0.0]))
    for hint in (0.7, -1.1):
        assert any(abs(q[5] - hint) < 1e-9 for q in kin.ik_raw(singular, q6_hint=hint))


def test_urdf_declares_the_ur5_limits_and_masses(placed):
    client, body, _ = placed
    for j in body.joints:
        info = p.getJointInfo(body.body, j, physicsClientId=client)
        assert info[1].decode() == ur5.JOINT_NAMES[j]
        reach = math.pi if ur5.JOINT_NAMES[j] == "elbow_joint" else 2 * math.pi    # the forearm folds at +-pi
        assert (info[8], info[9]) == pytest.approx((-reach, reach))
        assert info[11] == pytest.approx(math.pi)  # 180 deg/s
        assert info[10] == pytest.approx(150.0 if j < 3 else 28.0)
    masses = [p.getDynamicsInfo(body.body, link, physicsClientId=client)[0] for link in range(6)]
    assert masses == pytest.approx([3.7, 8.393, 2.275, 1.219, 1.219, 0.1879])  # Universal Robots' model


def test_urdf_cache_file_is_named_by_content():
    assert ur5.urdf_path(0.1) == ur5.urdf_path(0.1)
    assert ur5.urdf_path(0.1) != ur5.urdf_path(0.2)
    assert ur5.urdf_path(0.1).read_text() == ur5.ur5_urdf(0.1)
