"""Cartesian lines (approach, retreat, vacuum) and the tool poses they start from."""

import numpy as np

from planning.arm import (IK, AxisGoal, Box, Cylinder, Region, boustrophedon, box_grasps,
                          PoseGoal, cartesian_path, cylinder_grasps, drop_poses, place_poses, upright_box)
from planning.failure import Reason
from planning.geometry import Pose

from planning_scenes import TABLE_EDGE, TABLE_HEIGHT


def _line_deviation(model, waypoints, frame, a, b):
    pts = np.array([model.pose(q, frame).position for q in waypoints])
    d = (b - a) / np.linalg.norm(b - a)
    rel = pts - a
    return np.max(np.linalg.norm(rel - np.outer(rel @ d, d), axis=1))


def test_grasp_approach_and_retreat_are_straight(tablebot):
    can = Cylinder.upright("can", TABLE_EDGE + 0.2, 0.05, TABLE_HEIGHT, 0.033, 0.12)
    tablebot.add_obstacle(can)
    top = cylinder_grasps(can, robot_xy=(0.12, 0.0))[0]
    assert top.kind == "top"
    pre = IK(tablebot, "gripper_tcp").solve(top.pre_grasp, tablebot.home(), attempts=40)
    assert pre.ok, pre.message
    fingers = tablebot.links_fixed_to("gripper_tcp")
    line = cartesian_path(tablebot, pre.q, "gripper_tcp", top.position, allow=[("can", f) for f in fingers])
    assert line.ok and line.fraction == 1.0, line.message
    start = tablebot.pose(pre.q, "gripper_tcp")
    assert _line_deviation(tablebot, line.waypoints, "gripper_tcp", start.position, top.position) < 1e-3
    end = tablebot.pose(line.waypoints[-1], "gripper_tcp")
    assert np.allclose(end.position, top.position, atol=2e-4) and end.distance(start)[1] < 2e-3
    tablebot.attach("can", line.waypoints[-1], "gripper_tcp")
    up = cartesian_path(tablebot, line.waypoints[-1], "gripper_tcp", top.position + top.retreat)
    assert up.reason is Reason.START_IN_COLLISION and "table touches can" in up.message  # it stands on it
    up = cartesian_path(tablebot, line.waypoints[-1], "gripper_tcp", top.position + top.retreat,
                        allow=[("can", "table")])  # lifting it off is the point
    assert up.ok, up.message
    held = tablebot.detach("can", up.waypoints[-1])
    assert np.allclose(held.pose.position, can.pose.position + top.retreat, atol=1e-3)


def test_blocked_line_reports_how_far_it_got(tablebot):
    q = IK(tablebot, "gripper_tcp").solve(AxisGoal([TABLE_EDGE + 0.2, 0.0, TABLE_HEIGHT + 0.2], [0, 0, -1]),
                                          tablebot.home(), attempts=40).q
    tablebot.add_obstacle(Box("brick", (0.1, 0.1, 0.05), Pose([TABLE_EDGE + 0.2, 0.0, TABLE_HEIGHT + 0.025])))
    line = cartesian_path(tablebot, q, "gripper_tcp", [TABLE_EDGE + 0.2, 0.0, TABLE_HEIGHT + 0.02], margin=0.0)
    assert line.reason is Reason.PATH_IN_COLLISION and "brick" in line.message
    assert 0.5 < line.fraction < 1.0 and len(line.waypoints) > 2
    tip = tablebot.pose(line.waypoints[-1], "gripper_tcp").position[2]
    assert tip > TABLE_HEIGHT + 0.05  # stopped above the brick


def test_vacuum_pass_sweeps_at_working_height(tablebot):
    region = Region((TABLE_EDGE + 0.18, -0.05), (0.10, 0.06), TABLE_HEIGHT)
    sweep = boustrophedon(region, lane_spacing=0.025, working_height=0.01)
    entry = IK(tablebot, "vacuum_nozzle").solve(AxisGoal(sweep.entry, [0, 0, -1]), tablebot.home(), attempts=60)
    assert entry.ok, entry.message
    path = cartesian_path(tablebot, entry.q, "vacuum_nozzle", [sweep.points[0], *sweep.points[1:], sweep.exit],
                          free_spin=True, margin=0.004)
    assert path.ok, path.message
    nozzle = np.array([tablebot.pose(q, "vacuum_nozzle").matrix for q in path.waypoints])
    down = nozzle[:, :3, 2] @ [0, 0, -1]
    assert np.all(down > np.cos(0.01))
    working = nozzle[(nozzle[:, 2, 3] < TABLE_HEIGHT + 0.011), 2, 3]
    assert len(working) > 20 and np.allclose(working, TABLE_HEIGHT + 0.01, atol=1e-3)
    assert not any(tablebot.in_collision(q, margin=0.0) for q in path.waypoints)


def test_boustrophedon_covers_the_region():
    region = Region((0.5, 0.1), (0.12, 0.2), 0.72, yaw=0.4)
    sweep = boustrophedon(region, lane_spacing=0.025, working_height=0.01)
    assert sweep.lanes == 5  # lanes along the longer (0.2 m) side, 0.12 m / 0.025 m apart
    assert np.allclose(sweep.points[:, 2], 0.73)
    # every point of the region lies within the nozzle's reach (1.5 cm radius) of the path
    rng = np.random.default_rng(1)
    u, v = rng.uniform(-0.06, 0.06, 2000), rng.uniform(-0.1, 0.1, 2000)
    c, s = np.cos(0.4), np.sin(0.4)
    pts = np.column_stack([0.5 + c * u - s * v, 0.1 + s * u + c * v])
    a, b = sweep.points[:-1, :2], sweep.points[1:, :2]
    d = b - a
    t = np.clip(np.einsum("mkd,kd->mk", pts[:, None] - a[None], d) / np.sum(d * d, 1), 0, 1)
    gap = np.min(np.linalg.norm(pts[:, None] - (a[None] + t[..., None] * d[None]), axis=2), axis=1)
    assert np.max(gap) <= 0.0125 + 1e-9
    # lanes alternate direction
    first, second = sweep.points[1] - sweep.points[0], sweep.points[3] - sweep.points[2]
    assert np.dot(first, second) < 0


def test_cylinder_grasp_geometry():
    can = Cylinder.upright("can", 0.6, -0.2, 0.72, 0.03, 0.12)
    grasps = cylinder_grasps(can, robot_xy=(0.0, 0.0))
    top, sides = grasps[0], [g for g in grasps if g.kind == "side"]
    assert isinstance(top.goal, AxisGoal) and np.allclose(top.goal.direction, [0, 0, -1])
    assert np.isclose(top.position[2], 0.72 + 0.12 - 0.025)
    assert np.allclose(top.pre_grasp.position, top.position + [0, 0, 0.08]) and top.retreat[2] > 0
    spun = [g for g in grasps if g.kind == "top"][1:]          # fixed headings, for a neighbour in the way
    closing = [g.goal.pose.rotation[:, 1] for g in spun]
    assert len(spun) == 4 and all(np.allclose(g.position, top.position) for g in spun)
    assert all(np.allclose(g.goal.pose.rotation[:, 2], [0, 0, -1]) and abs(y[2]) < 1e-9 for g, y in zip(spun, closing))
    assert min(abs(float(np.dot(a, b))) for i, a in enumerate(closing) for b in closing[i + 1:]) < 1e-9  # 90 deg apart
    straight = sides[0]
    toward = np.array([0.6, -0.2, 0.0]) / np.linalg.norm([0.6, -0.2])
    assert np.allclose(straight.approach, toward)  # the first side grasp comes straight from the robot
    for g in sides:
        rot = g.goal.pose.rotation
        assert abs(rot[2, 1]) < 1e-9 and abs(rot[2, 2]) < 1e-9  # fingers close horizontally, z level
        assert np.allclose(g.goal.pose.position[:2], [0.6, -0.2])
    assert cylinder_grasps(Cylinder.upright("jar", 0.6, 0.0, 0.72, 0.05, 0.1)) == []  # 10 cm: too wide


def test_a_mug_whose_handle_is_known_is_gripped_across_the_handle_line_from_the_side_away_from_it():
    """Fingers closing on the handle would grip the mug too wide to open past it again: the top grasps
    close at right angles to the handle only (no free spin), the side grasps come from behind the body."""
    mug = Cylinder.upright("mug", 0.6, -0.2, 0.72, 0.04, 0.09)
    handle = np.array([np.cos(0.4), np.sin(0.4), 0.0])
    grasps = cylinder_grasps(mug, robot_xy=(0.0, 0.0), handle=handle, spread=np.radians(90))
    tops = [g for g in grasps if g.kind == "top"]
    assert len(tops) == 2 and all(isinstance(g.goal, PoseGoal) for g in tops)
    assert all(abs(float(np.dot(g.goal.pose.rotation[:, 1], handle))) < 1e-9 for g in tops)
    sides = [g for g in grasps if g.kind == "side"]
    assert sides and all(np.dot(g.approach, handle) >= np.cos(np.radians(45)) - 1e-9 for g in sides)
    everywhere = [g for g in cylinder_grasps(mug, robot_xy=(0.0, 0.0), spread=np.radians(90)) if g.kind == "side"]
    assert len(sides) < len(everywhere)      # the approaches on the handle's side are gone
    assert not [g for g in cylinder_grasps(mug, robot_xy=(0.0, 0.0), handle=-handle) if g.kind == "side"]


def test_box_grasps_close_across_the_narrow_side():
    box = upright_box("book", 0.6, 0.0, 0.72, (0.2, 0.05, 0.15), yaw=0.3)
    tops = [g for g in box_grasps(box) if g.kind == "top"]
    assert len(tops) == 2 and all(np.isclose(g.width, 0.05) for g in tops)
    y_axis = tops[0].goal.pose.rotation[:, 1]
    assert abs(np.dot(y_axis, [-np.sin(0.3), np.cos(0.3), 0])) > 0.999  # closing across the 5 cm side
    sides = [g for g in box_grasps(box) if g.kind == "side"]
    assert sides and all(np.dot(g.approach, [0.6, 0.0, 0.0]) > 0 for g in sides)


def test_place_and_drop_poses_put_the_object_where_asked():
    tool = Pose.from_rotation([0.6, 0.1, 0.8], np.diag([1.0, -1.0, -1.0]))  # tool pointing down
    can = Cylinder.upright("can", 0.6, 0.1, 0.72, 0.03, 0.12)
    tool_T_object = tool.inverse() @ can.pose
    target = Pose([0.5, -0.2, 0.72 + 0.06])
    places = place_poses(tool_T_object, target, symmetric=True, yaws=4)
    assert len(places) == 4
    for p in places:
        placed = p.goal.pose @ tool_T_object
        assert np.allclose(placed.position, target.position, atol=1e-9)
        assert placed.rotation[2, 2] > 0.999  # still upright
        assert np.allclose(p.pre_place.pose.position, p.goal.pose.position + [0, 0, 0.08])
    drops = drop_poses(tool_T_object, can, (0.25, -0.55, 0.45), clearance=0.05)
    for d in drops:
        obj = d.pose @ tool_T_object
        assert np.allclose(obj.position[:2], [0.25, -0.55], atol=1e-9)
        bottom = obj.position[2] - (abs(obj.rotation[2, 2]) * 0.06 + np.sqrt(1 - obj.rotation[2, 2] ** 2) * 0.03)
        assert np.isclose(bottom, 0.45 + 0.05, atol=1e-9)
