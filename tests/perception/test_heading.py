"""An object's heading and symmetry from plan-view points with known answers."""

import math

import cv2
import numpy as np
import pytest

from perception.heading import Heading, heading

CAMERA = np.array([-1.0, 0.0])        # the camera stands at -x, looking along +x


def _heading(top: np.ndarray, points: np.ndarray) -> Heading:
    """As extract_objects calls it: the top's rectangle and the whole footprint's."""
    xy = points[:, :2].astype(np.float32)
    _, (w, h), _ = cv2.minAreaRect(xy)
    fill = cv2.contourArea(cv2.convexHull(xy)) / (w * h)
    return heading(top, cv2.minAreaRect(top.astype(np.float32)), points, CAMERA, (max(w, h), min(w, h), fill))


def _mug(handle_at: float | None, radius=0.04, height=0.1, spacing=0.004):
    """Plan-view points of a mug at the origin: its rim (the top) and its wall, plus a handle at ``handle_at``."""
    grid = np.mgrid[-radius:radius:spacing, -radius:radius:spacing].reshape(2, -1).T
    disc = grid[np.hypot(*grid.T) <= radius]
    top = disc
    wall = np.column_stack([disc, np.full(len(disc), height * 0.5)])
    rim = np.column_stack([disc, np.full(len(disc), height)])
    points = [wall, rim]
    if handle_at is not None:
        r = np.arange(radius + 0.006, radius + 0.026, spacing)
        z = np.arange(0.35, 0.85, 0.1) * height
        rr, zz = np.meshgrid(r, z)
        c, s = math.cos(handle_at), math.sin(handle_at)
        points.append(np.column_stack([rr.ravel() * c, rr.ravel() * s, zz.ravel()]))
    return top, np.vstack(points)


@pytest.mark.parametrize("handle_at", [math.pi / 2, -math.pi / 2, math.pi, 2.4])
def test_a_mug_faces_its_handle_over_a_whole_turn(handle_at):
    top, points = _mug(handle_at)
    h = _heading(top, points)
    assert h.period == pytest.approx(2 * math.pi)
    assert abs((h.yaw - handle_at + math.pi) % (2 * math.pi) - math.pi) < math.radians(3)


def test_a_handle_straight_behind_the_mug_is_not_believed():
    """There the TOF's mixed pixels behind the far edge look like a handle: no heading."""
    top, points = _mug(0.0)
    assert _heading(top, points).period == 0.0


def test_a_round_thing_without_a_handle_has_no_heading():
    top, points = _mug(None)
    assert _heading(top, points).period == 0.0


def test_a_handle_too_thin_to_believe_in_one_view_is_a_hint_of_its_direction():
    """Seen edge-on, a handle shows a few points: too few for a heading, kept as a hint (which views from
    several sides may confirm, skills.services.perception); a mug without one gives none."""
    top, points = _mug(None)
    tip = np.array([[0.058 * math.cos(2.4), 0.058 * math.sin(2.4), z] for z in (0.04, 0.05, 0.06)])
    h = _heading(top, np.vstack([points, tip]))
    assert h.period == 0.0
    assert h.hint == pytest.approx(2.4, abs=math.radians(4))      # from the top's centre, 2 mm off the grid's
    assert _heading(*_mug(None)).hint is None
    assert _heading(*_mug(2.4)).hint == pytest.approx(_heading(*_mug(2.4)).yaw)


def test_a_box_faces_its_long_side_modulo_half_a_turn_and_a_square_one_a_quarter():
    def box(length, width, yaw):
        grid = np.mgrid[-length / 2:length / 2:0.004, -width / 2:width / 2:0.004].reshape(2, -1).T
        c, s = math.cos(yaw), math.sin(yaw)
        xy = grid @ np.array([[c, s], [-s, c]])
        return xy, np.column_stack([xy, np.full(len(xy), 0.05)])
    h = _heading(*box(0.2, 0.1, 0.4))
    assert h.period == pytest.approx(math.pi) and h.yaw == pytest.approx(0.4, abs=math.radians(2))
    h = _heading(*box(0.08, 0.08, 2.0))
    assert h.period == pytest.approx(math.pi / 2)
    assert abs((h.yaw - 2.0 + math.pi / 4) % (math.pi / 2) - math.pi / 4) < math.radians(2)


def _smeared(yaw: float, disc: bool, side=0.06, spacing=0.002):
    """A 6 cm cube's top (or a 6 cm can's), and the mixed pixels trailing behind its far edge."""
    grid = np.mgrid[-side / 2:side / 2 + 1e-9:spacing, -side / 2:side / 2 + 1e-9:spacing].reshape(2, -1).T
    if disc:
        grid = grid[np.hypot(*grid.T) <= side / 2]
    c, s = math.cos(yaw), math.sin(yaw)
    top = grid @ np.array([[c, s], [-s, c]])
    far = top[np.argmax(top[:, 0])]
    tail = np.column_stack([far[0] + np.linspace(0.004, 0.02, 6), np.full(6, far[1]), np.linspace(0.05, 0.01, 6)])
    return top, np.vstack([np.column_stack([top, np.full(len(top), 0.06)]), tail])


@pytest.mark.parametrize("yaw_deg", [40.0, 45.0, 50.0])
def test_a_cube_with_a_corner_to_the_camera_is_a_square_box_by_its_top(yaw_deg):
    """The trail behind its far corner makes the whole footprint round; the top still fills its rectangle."""
    top, points = _smeared(math.radians(yaw_deg), disc=False)
    xy = points[:, :2].astype(np.float32)
    _, (w, h), _ = cv2.minAreaRect(xy)
    fill = cv2.contourArea(cv2.convexHull(xy)) / (w * h)
    assert fill < 0.85                                                 # round by the footprint alone
    facing = _heading(top, points)
    assert facing.period == pytest.approx(math.pi / 2)
    assert abs((facing.yaw - math.radians(yaw_deg) + math.pi / 4) % (math.pi / 2) - math.pi / 4) < math.radians(2)
    old = heading(top, cv2.minAreaRect(top.astype(np.float32)), points, CAMERA, (max(w, h), min(w, h), fill),
                  box_top=None)
    assert old.period == 0.0                                           # the rule before: round
    can = _heading(*_smeared(math.radians(yaw_deg), disc=True))
    assert can.period == 0.0


def test_a_round_verdict_keeps_the_top_s_rectangle_for_one_known_to_be_a_box():
    top, points = _smeared(math.radians(45.0), disc=False)
    h = heading(top, cv2.minAreaRect(top.astype(np.float32)), points, CAMERA, (0.08, 0.075, 0.8), box_top=None)
    assert h.period == 0.0
    assert abs((h.box_yaw - math.radians(45.0) + math.pi / 4) % (math.pi / 2) - math.pi / 4) < math.radians(2)
