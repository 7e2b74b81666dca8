"""bench/obstacle_occlusion.py: rim points lie on the hole's outline, and a ray is hidden
exactly when a box stands between the eye and the rim."""

import sys
from pathlib import Path

import numpy as np
import pybullet as pb

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.obstacle_occlusion import ABOVE_FACE, boxes_client, hidden_fraction, rim_points  # noqa: E402
from insertionctl.spec import load_task  # noqa: E402
from insertionctl.spec.frames import socket_in_world  # noqa: E402
from insertionctl.spec.obstacles import Obstacle  # noqa: E402


def test_rim_points_run_around_the_hole_just_above_the_face():
    spec = load_task("tasks/square_peg.yaml")
    rim = rim_points(spec)
    local = np.array([socket_in_world(spec.board, spec.socket).inverse().transform_point(p) for p in rim])
    half = spec.socket.holes[0].profile.width / 2
    assert np.allclose(local[:, 2], ABOVE_FACE)
    # every point on the square's boundary, spread evenly over its four sides
    assert np.allclose(np.max(np.abs(local[:, :2]), axis=1), half, atol=1e-9)
    for axis in (0, 1):
        for side in (-half, half):
            assert np.sum(np.isclose(local[:, axis], side)) >= len(rim) // 4 - 1


def test_a_box_between_eye_and_hole_hides_the_rim_and_one_beside_it_does_not():
    spec = load_task("tasks/square_peg.yaml")
    rim = rim_points(spec)
    board_top = socket_in_world(spec.board, spec.socket).position
    eye = board_top + np.array([0.08, 0.0, 0.08])
    # board frame: a 30 mm block half-way to the eye, and a 10 mm one off to the side
    sx, sy = spec.socket.position[:2]
    between = Obstacle((sx + 0.04, sy), 0.0, (0.03, 0.03, 0.06), (1, 0, 0, 1))
    aside = Obstacle((sx, sy + 0.06), 0.0, (0.01, 0.01, 0.06), (1, 0, 0, 1))
    for boxes, expected in (([between], 1.0), ([aside], 0.0), ([], 0.0)):
        client = boxes_client(spec, boxes)
        try:
            assert hidden_fraction(client, [eye], rim) == [expected]
        finally:
            pb.disconnect(client)
