"""The crops' shared per-step tests: the shortcut wake tests decide as the plain one."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from harvest_bt.sim.crops.common import NearTest, grasp_centre, points_near


def test_near_test_answers_as_points_near_for_centres_around_and_on_the_wake_spheres():
    rng = np.random.default_rng(5)
    points = [tuple(q) for q in rng.uniform([-0.3, 0.5, 0.8], [0.3, 0.8, 1.4], (6, 3)).tolist()]
    radius = 0.15
    near = NearTest(points, radius)
    centres = [tuple(c) for c in rng.uniform([-1.0, -0.5, 0.0], [1.0, 1.5, 2.0], (20000, 3)).tolist()]
    for q in points:            # centres a hair inside, on and outside each point's wake sphere
        for d in rng.normal(size=(200, 3)):
            for r in (radius * (1 - 1e-15), radius, radius * (1 + 1e-15)):
                centres.append(tuple(v + r * u for v, u in zip(q, d / np.linalg.norm(d))))
    centres += [(math.nan, 0.6, 1.0), (math.inf, 0.6, 1.0)]
    hits = 0
    for c in centres:
        assert near([c]) == points_near(points, [c], radius)
        hits += any(near([c]))
    assert near(centres[:50]) == points_near(points, centres[:50], radius)
    assert near([]) == [False] * len(points)
    assert 0 < hits < len(centres)


def test_a_link_beyond_the_wake_test_has_its_grasp_centre_near_no_point():
    rng = np.random.default_rng(6)
    points = [tuple(q) for q in rng.uniform([-0.3, 0.5, 0.8], [0.3, 0.8, 1.4], (6, 3)).tolist()]
    near = NearTest(points, 0.15)
    tcp_local = np.array([0.0, 0.0, 0.079])
    lever = float(np.linalg.norm(tcp_local))
    beyond = 0
    for pos, quat in zip(rng.uniform([-1.0, -0.5, 0.0], [1.0, 1.5, 2.0], (20000, 3)).tolist(),
                         rng.normal(size=(20000, 4)).tolist()):
        if near.beyond(pos, lever):
            beyond += 1
            matrix = p.getMatrixFromQuaternion((np.array(quat) / np.linalg.norm(quat)).tolist())
            assert not any(points_near(points, [grasp_centre(pos, matrix, tcp_local)], 0.15))
    assert 0 < beyond < 20000
