"""The perception service's own logic on plain inputs: joint labels, confidence, the table offset and frame, aiming."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from perception.heading import wrap_yaw
from perception.objects import TableObject
from skills.services.knowledge import MemorisedTable
from skills.services.perception import (HeadModel, _Cluster, as_learned, assign, associate, certainty,
                                       scene_object, union_frame, unmerged)
from skills.types import TURN

T = 0.15   # the unknown threshold


def test_each_learned_object_is_given_once_to_the_likeliest_claimant():
    # Two seen objects both look most like learned object 0 (a mug); the second also looks like 1.
    verdicts = np.array([[0.9, 0.05], [0.6, 0.4]])
    labels, conf = assign(np.log(verdicts), verdicts, T)
    assert labels == [0, 1]
    # Row 1 keeps its second choice, but it was a contest: 0.4 against its own 0.6 for the mug.
    assert conf[1] < conf[0]


def test_an_object_that_loses_its_only_match_is_unknown_and_says_how_clearly():
    verdicts = np.array([[0.9, 0.01], [0.5, 0.02]])       # both look like the mug, nothing else fits
    labels, conf = assign(np.log(verdicts), verdicts, T)
    assert labels == [0, None]
    assert conf[1] == pytest.approx(1 - 0.5 / 0.9)
    close = np.array([[0.9, 0.01], [0.88, 0.02]])         # nearly as mug-like as the mug: unsure
    assert assign(np.log(close), close, T)[1][1] < 0.05


def test_below_the_threshold_is_unknown_and_far_below_is_sure():
    verdicts = np.array([[0.14, 0.01], [0.01, 0.0001]])
    labels, conf = assign(np.log(verdicts), verdicts, T)
    assert labels == [None, None]
    assert conf[0] < 0.05 and conf[1] > 0.9


def test_an_object_without_colour_pixels_gets_no_label_and_no_confidence():
    choice = np.array([[-np.inf, -np.inf], [np.log(0.9), np.log(0.1)]])
    verdicts = np.exp(choice)
    labels, conf = assign(choice, verdicts, T)
    assert labels == [None, 0] and conf[0] == 0.0


def test_certainty_is_zero_at_the_threshold_and_one_at_certainty():
    assert certainty(T, T) == pytest.approx(0.0)
    assert certainty(1.0, T) == pytest.approx(1.0)
    assert certainty(T * T, T) == pytest.approx(1.0)
    assert 0 < certainty(0.5, T) < 1


def _object(x, y, yaw=0.0, size=(0.06, 0.06, 0.1), period=0.0, box_yaw=None, sight=0.0, top_fill=0.8, hint=None):
    return TableObject(np.zeros((20, 3)), np.zeros((2, 2), bool), (0, 0, 1, 1), None, None, np.array([x, y]), yaw,
                       size, 0.78 if period == 0 else 1.0, 1.0, period,
                       box_yaw=yaw if box_yaw is None else box_yaw, sight=sight, top_fill=top_fill, handle_hint=hint)


def test_views_of_one_object_join_across_viewpoints_and_neighbours_stay_apart():
    clusters = []
    associate(clusters, 0, [_object(0.0, 0.0), _object(0.2, 0.0)], 0.05)
    associate(clusters, 1, [_object(0.03, 0.0), _object(0.21, 0.01), _object(-0.3, 0.1)], 0.05)
    assert [len(c.members) for c in clusters] == [2, 2, 1]
    # a plate's rim seen from two sides: centres 8 cm apart, but the plates would overlap
    plates = []
    associate(plates, 0, [_object(0.0, 0.0, size=(0.26, 0.25, 0.02))], 0.05)
    associate(plates, 1, [_object(0.08, 0.0, size=(0.2, 0.18, 0.02))], 0.05)
    assert len(plates) == 1


def test_the_views_from_beside_the_table_add_what_they_alone_show_but_no_slice_of_a_learned_object():
    """Seed 47's mug and bottle, behind a box from every view of the table's end, are seen from beside
    it; a tall box's edge there comes out as a slice centimetres off, and two neighbours as one."""
    from skills.services.perception import Perception, Settings

    box = _Cluster([(0, _object(-0.19, -0.11, size=(0.2, 0.08, 0.28), period=math.pi)),
                    (1, _object(-0.19, -0.11, size=(0.2, 0.08, 0.28), period=math.pi))])
    cup = _Cluster([(0, _object(0.3, -0.2)), (1, _object(0.3, -0.2))])
    behind, slice_, merged = (0.17, 0.22), dict(size=(0.07, 0.03, 0.28)), dict(size=(0.6, 0.08, 0.1))
    seen_across = [      # behind the box; a slice of it; the cup; box and cup as one
        [_object(*behind), _object(-0.16, -0.05, **slice_), _object(0.31, -0.19), _object(0.05, -0.15, **merged)],
        # ... and something only this view shows
        [_object(0.18, 0.22), _object(-0.16, -0.05, **slice_), _object(0.05, -0.15, **merged), _object(-0.4, 0.3)],
    ]
    p = Perception.__new__(Perception)
    p.settings = Settings()
    tables = [None, None]

    def whole(obs, pose, size, tables_):
        tables_.append(None)
        return seen_across[obs]

    p._whole = whole
    added = p._behind([0, 1], np.eye(4), (1.2, 0.8), tables, [box, cup])
    assert [tuple(np.round(c.position, 3)) for c in added] == [(0.175, 0.22), (-0.4, 0.3)]
    assert len(added[0].members) == 2 and len(cup.members) == 3      # the cup gets the view that sees it
    assert len(tables) == 4


def test_a_box_is_learned_where_and_as_the_views_that_see_most_of_it_show_it():
    """Seed 24's tea box as its seven views saw it (centre y 0.12, yaw 0.76 rad as it stands): from
    the table's end a strip of its near side, short of its centre and with that side's heading, from
    closer and beside nearly all of it. The even mean puts it 3.1 cm off (past the cleaning task's
    3 cm) and 21 deg turned; the mean weighted by footprint area 2.0 cm and 13 deg."""
    views = [((-0.114, 0.069), (0.076, 0.034), 0.08), ((-0.124, 0.069), (0.064, 0.033), 0.08),
             ((-0.086, 0.099), (0.146, 0.073), 0.43), ((-0.096, 0.090), (0.135, 0.073), 0.29),
             ((-0.109, 0.075), (0.074, 0.036), 0.35), ((-0.107, 0.110), (0.138, 0.090), 0.77),
             ((-0.106, 0.112), (0.161, 0.096), 0.75)]
    box = _Cluster([(k, _object(*xy, yaw=yaw, size=(*footprint, 0.074), period=math.pi))
                    for k, (xy, footprint, yaw) in enumerate(views)])
    assert box.yaw_period == math.pi
    assert box.centre[1] == pytest.approx(0.100, abs=0.001) and box.position[1] == pytest.approx(0.089, abs=0.001)
    assert box.yaw == pytest.approx(0.54, abs=0.01)        # the even mean: 0.39
    same = _Cluster([(0, _object(0.1, 0.0)), (1, _object(0.2, 0.0))])     # views that see alike: the plain mean
    assert same.centre == pytest.approx((0.15, 0.0))


def test_a_detection_spanning_two_objects_seen_apart_elsewhere_is_dropped():
    mug, jar = _Cluster([(0, _object(0.18, -0.11)), (1, _object(0.18, -0.11))]), _Cluster([(1, _object(0.45, -0.12))])
    merged = _Cluster([(0, _object(0.31, -0.115, size=(0.33, 0.08, 0.1), period=math.pi))])
    kept = unmerged([mug, jar, merged])
    assert len(kept) == 2 and {round(c.position[0], 2) for c in kept} == {0.18, 0.45}


def test_a_round_thing_stays_round_when_some_views_see_it_boxy():
    c = _Cluster([(0, _object(0, 0)), (1, _object(0, 0, size=(0.07, 0.04, 0.1), period=math.pi)),
                  (2, _object(0, 0, size=(0.07, 0.04, 0.1), period=math.pi))])
    assert c.yaw_period == 0.0 and c.yaw == 0.0
    box = _Cluster([(k, _object(0, 0, yaw=yaw, size=(0.2, 0.1, 0.1), period=math.pi))
                    for k, yaw in enumerate((0.1, 0.1 + math.pi, 0.12))])
    assert box.yaw_period == math.pi and box.yaw == pytest.approx(0.1067, abs=1e-3)   # modulo pi


def test_a_square_box_is_known_by_its_tops_where_its_footprints_look_round():
    """Seed 27's juice carton (7 x 7 x 20 cm, standing at -0.61 rad) as its five views saw it: its
    tall sides make the footprints hardly longer than wide (learned round before), but the tops'
    rectangles agree on its heading from sides 120 deg apart. Seed 5's cola can: its tops agree
    nearly as well, each along its line of sight, so it stays round."""
    carton = [((0.102, 0.080), math.pi, -0.559, -0.559, 0.279), ((0.104, 0.078), 2 * math.pi, -0.985, 1.015, 0.252),
              ((0.087, 0.074), math.pi, -0.621, -0.621, 0.328), ((0.080, 0.078), math.pi / 2, -0.592, 0.978, -1.883),
              ((0.132, 0.089), math.pi, -0.658, -0.658, -1.833)]
    box = _Cluster([(k, _object(0, 0, yaw=yaw, size=(*footprint, 0.204), period=period, box_yaw=top, sight=sight))
                    for k, (footprint, period, yaw, top, sight) in enumerate(carton)])
    assert box._footprint_period() == 0.0          # as before: hardly longer than wide
    assert box.yaw_period == math.pi / 2 and box.yaw == pytest.approx(-0.61, abs=0.02)
    can = [((0.057, 0.053), 0.0, -1.520, 0.050), ((0.081, 0.063), math.pi, 0.054, 0.065),
           ((0.069, 0.061), math.pi, 0.127, 0.038), ((0.079, 0.065), 0.0, -1.269, -1.249)]
    cola = _Cluster([(k, _object(0, 0, yaw=0.0 if period == 0 else top, size=(*footprint, 0.12), period=period,
                                 box_yaw=top, sight=sight)) for k, (footprint, period, top, sight) in enumerate(can)])
    assert cola.yaw_period == 0.0 and cola.yaw == 0.0
    two = _Cluster(box.members[:2])                 # two views are too few to know a box by its tops
    assert two.yaw_period != math.pi / 2


def test_a_top_seen_in_part_does_not_count_for_a_square_box_s_heading():
    """Seed 42's 6 cm cube (standing at -0.21 rad): two of its six views see only a part of its top
    (filling 0.65 of the rectangle, less than a disc), at headings 20 and 60 deg off the others."""
    views = [((0.064, 0.060), 0.0, -0.269, -0.137, 0.79), ((0.057, 0.040), math.pi, 1.024, -0.120, 0.65),
             ((0.064, 0.060), math.pi / 2, -0.130, -0.162, 0.93), ((0.065, 0.065), 0.0, -0.187, -0.137, 0.65),
             ((0.077, 0.073), 0.0, 1.328, -1.404, 0.79), ((0.075, 0.066), math.pi / 2, -0.140, -1.372, 0.92)]
    cube = _Cluster([(k, _object(0, 0, yaw=top if period else 0.0, size=(*footprint, 0.06), period=period, box_yaw=top,
                                 sight=sight, top_fill=fill))
                     for k, (footprint, period, top, sight, fill) in enumerate(views)])
    assert cube._footprint_period() == 0.0
    assert cube.yaw_period == math.pi / 2 and cube.yaw == pytest.approx(-0.21, abs=0.03)


def test_a_mug_s_yaw_is_that_of_the_views_that_saw_its_handle():
    """Two of four views see the handle (a whole turn's yaw, 3 deg apart); the others see a box or a
    disc, whose yaws are noise: the cluster faces where the handle is, and falls back to round when the
    handle views disagree (no round thing shows a handle twice apart)."""
    turn = 2 * math.pi
    views = [_object(0, 0, yaw=2.0, period=turn), _object(0, 0, yaw=0.3, size=(0.11, 0.08, 0.1), period=math.pi),
             _object(0, 0, yaw=2.05, period=turn), _object(0, 0)]
    mug = _Cluster(list(enumerate(views)))
    assert mug.yaw_period == turn and mug.yaw == pytest.approx(2.025, abs=1e-3)
    assert scene_object("obj1", mug.typical).shape == "cylinder"
    assert scene_object("obj1", mug.typical).symmetry == turn
    torn = _Cluster([(0, _object(0, 0, yaw=2.0, period=turn)), (1, _object(0, 0, yaw=-1.0, period=turn)),
                     (2, _object(0, 0))])
    assert torn.yaw_period == 0.0


def test_one_view_s_handle_among_several_does_not_make_a_mug():
    """A block seen from eight views, one of which took a corner for a handle (as in a learning from a long
    side): not turned to face it; an object seen once, with its handle, is a mug."""
    turn = 2 * math.pi
    block = [_object(0, 0, yaw=0.95, size=(0.095, 0.069, 0.065), period=turn)] + \
        [_object(0, 0, yaw=y, size=(0.09, 0.07, 0.065), period=p) for y, p in
         ((-0.62, math.pi), (0.0, 0.0), (0.98, math.pi), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.94, math.pi))]
    assert _Cluster(list(enumerate(block))).yaw_period != turn
    once = _Cluster([(0, _object(0, 0, yaw=2.0, period=turn))])
    assert once.yaw_period == turn and once.yaw == pytest.approx(2.0)


def test_a_box_half_hidden_from_the_table_s_end_is_as_the_views_from_beside_see_it():
    """Seed 42's tea box (12 cm long, at 63.5 deg): from the table's end something in front hid half of it,
    a 7-8 cm square or disc; from beside the table it was 12-13 cm long at 60-64 deg. Seed 2's cube, 13.8
    and 11.2 cm long in two views from the table's end (smears), 7.7-8.4 in the others, stays square."""
    deg = math.radians
    def cluster(views):
        return _Cluster([(k, _object(0, 0, yaw=deg(y) if p else 0.0, size=(*f, 0.07), period=p, box_yaw=deg(b),
                                     sight=deg(s))) for k, (f, p, y, b, s) in enumerate(views)])
    q, h = math.pi / 2, math.pi
    tea_box = cluster([  # footprint (length, width), period, yaw, top's heading, line of sight (deg)
        ((0.074, 0.074), 0.0, 0, 64.4, -5.4), ((0.081, 0.069), 0.0, 0, -24.4, -5.6), ((0.076, 0.074), q, -23.9, 66.1, -3.8),
        ((0.074, 0.066), 0.0, 0, -19.9, -7.0), ((0.077, 0.066), 0.0, 0, -28.4, -6.8), ((0.082, 0.079), 0.0, 0, 66.0, -4.5),
        ((0.123, 0.077), h, 59.7, 59.7, -96.5), ((0.132, 0.082), h, 64.0, 64.0, -94.5)])
    assert tea_box.yaw_period == math.pi
    assert abs(wrap_yaw(tea_box.yaw - deg(63.5), math.pi)) < deg(3)
    cube = cluster([
        ((0.084, 0.083), q, -30.1, -30.1, -12.8), ((0.138, 0.073), h, -33.5, -33.5, -12.7),
        ((0.083, 0.071), h, -32.4, -32.4, -10.0), ((0.077, 0.072), q, -33.9, -33.9, -18.2),
        ((0.112, 0.069), h, -29.2, -29.2, -15.0), ((0.082, 0.060), h, 52.3, 52.3, -112.2)])
    assert cube.yaw_period == pytest.approx(math.pi / 2)


def test_a_handle_seen_edge_on_is_known_by_hints_that_views_from_two_sides_agree_on():
    """Seed 4's red mug, its handle towards the camera at the table's end: no view saw enough of it for a
    handle, each a few points of it (hints 153-171 deg), and its footprints, stretched along the lines of
    sight, made it a box; with the side view's hint it is a mug facing them. Hints along one line of sight
    alone (a box's corner, seen alike from one side) are not enough, nor two views' hints."""
    deg = math.radians
    views = [  # footprint (length, width), box period and yaw, line of sight, hint (table frame, deg)
        ((0.106, 0.071), -2.8, -2.5, 171), ((0.123, 0.074), -3.6, -1.3, 171), ((0.121, 0.058), -13.2, -3.8, 153),
        ((0.117, 0.068), -18.6, -1.6, 164), ((0.115, 0.083), -38.3, -70.9, 161)]
    members = [_object(0, 0, yaw=deg(y), size=(*f, 0.09), period=math.pi, sight=deg(s), hint=deg(h))
               for f, y, s, h in views]
    mug = _Cluster(list(enumerate(members)))
    assert mug.yaw_period == TURN
    assert abs(wrap_yaw(mug.yaw - deg(169.0), TURN)) < deg(10)          # the truth: 169 deg
    one_side = _Cluster(list(enumerate(members[:4])))
    assert one_side.yaw_period == math.pi
    two = _Cluster([(0, members[0]), (1, members[4])])
    assert two.yaw_period == math.pi


def test_the_union_of_visible_tops_gives_the_table_frame():
    near = np.array([[-0.6, -0.4], [0.2, -0.4], [0.2, 0.4], [-0.6, 0.4]])       # the near part of a top...
    far = np.array([[-0.2, -0.4], [0.6, -0.4], [0.6, 0.4], [-0.2, 0.4]])        # ...and its far part
    pose = np.eye(4)
    pose[:3, 3] = [1.5, 0.2, 0.72]
    frame, size = union_frame(pose, [near, far])
    assert size == pytest.approx((1.2, 0.8), abs=1e-6)
    assert frame[:3, 3] == pytest.approx([1.5, 0.2, 0.72], abs=1e-6)
    assert frame[0, 0] == pytest.approx(1.0, abs=1e-6)                          # x along the long side, +map x


def test_the_table_offset_is_how_far_the_top_seen_leaves_the_memorised_one():
    from skills.services.perception import table_offset

    class Seen:
        polygon = np.array([[-0.5, -0.4], [0.7, -0.4], [0.7, 0.4], [-0.5, 0.4]])   # 10 cm further along x
        pose = np.eye(4)

    Seen.pose[2, 3] = 0.72
    memorised = MemorisedTable("t", np.eye(4), (1.2, 0.8), 0.72)
    assert table_offset(Seen, memorised) == pytest.approx(0.1)
    Seen.pose[2, 3] = 0.60                                                      # the top 12 cm lower
    assert table_offset(Seen, memorised) == pytest.approx(0.12)


def test_aiming_puts_the_point_on_the_tof_camera_axis():
    head = HeadModel()
    for point in ((1.2, 0.3, 0.72), (0.8, -0.4, 0.9), (2.0, 0.0, 0.72)):
        pan, tilt, error = head.aim(point)
        local = np.linalg.solve(head.camera(pan, tilt), [*point, 1.0])[:3]
        assert error < 1e-3 and math.hypot(local[0], local[1]) / local[2] < 1e-3
    *_, error = head.aim((-1.0, 0.0, 0.72))          # behind the robot: out of the pan range
    assert error > 0.5


def test_head_motions_are_stretched_to_the_servo_limits():
    head = HeadModel()
    # 0.7 rad of pan: a cubic needs sqrt(6 * 0.7 / (0.8 * 10)) = 0.72 s at 80 % of 10 rad/s^2
    assert head.shortest(np.array([0.7, 0.0]), ("head_pan_joint", "head_tilt_joint")) == pytest.approx(0.7246, abs=1e-3)
    assert head.shortest(np.array([0.0, 0.0]), ("head_pan_joint", "head_tilt_joint")) == 0.05


def test_the_perception_service_runs_blas_on_one_thread(tmp_path):
    """Many small matrix products: BLAS's own threads made a frame 2.3x slower here (perception_latency)."""
    from threadpoolctl import threadpool_info

    from skills.robots.sim import lockstep

    robot = lockstep({"seed": 0, "state": "tidy", "knowledge": str(tmp_path / "site.db")})
    try:
        assert robot.perception is not None
        blas = [lib for lib in threadpool_info() if lib["user_api"] == "blas"]
        assert blas and all(lib["num_threads"] == 1 for lib in blas)
    finally:
        robot.close()


def _seen(id_, xy, label=None, confidence=0.0):
    from types import SimpleNamespace

    from skills.types import SceneObject
    return SceneObject(id_, xy, 0.0, (0.07, 0.07, 0.1), "cylinder", label=label, confidence=confidence,
                       detail=SimpleNamespace(meta={"partial": False}))


def test_an_object_a_recent_view_surely_knew_keeps_its_name_when_seen_badly():
    from skills.services.perception import Perception, Settings

    p = Perception.__new__(Perception)            # _recall needs only settings and its memory
    p.settings, p._sightings, p._placed = Settings(), [], {}
    first = p._recall([_seen("obj1", (0.10, 0.20), "mug", 0.8), _seen("obj2", (-0.3, 0.0), "cup", 0.1)], 10.0, "t")
    assert [o.label for o in first] == ["mug", "cup"]
    # the next view sees the mug as a sliver: rubbish; 3 cm from where the mug was, it is the mug
    again = p._recall([_seen("obj1", (0.12, 0.22)), _seen("obj2", (-0.3, 0.0))], 20.0, "t")
    assert again[0].label == "mug" and again[0].confidence == 0.8 and again[0].detail.meta["recalled"] == 10.0
    assert again[1].label is None                  # the cup was not surely seen (0.1 < 0.3): nothing recalled
    # not when this view names another object the mug, nor on another table, nor far away, nor long after
    assert p._recall([_seen("a", (0.1, 0.2)), _seen("b", (0.4, 0.0), "mug", 0.5)], 30.0, "t")[0].label is None
    assert p._recall([_seen("a", (0.1, 0.2))], 30.0, "other")[0].label is None
    assert p._recall([_seen("a", (0.2, 0.2))], 30.0, "t")[0].label is None
    assert p._recall([_seen("a", (0.1, 0.2))], 10.0 + p.settings.recall_window + 1.0, "t")[0].label is None


def test_an_object_at_the_place_the_robot_put_a_known_one_keeps_its_name_when_seen_badly():
    """The robot put the cup at its place; a later view from elsewhere takes it for rubbish."""
    import threading

    from skills.services.perception import Perception, Settings

    p = Perception.__new__(Perception)
    p.settings, p._sightings, p._placed, p._lock = Settings(), [], {}, threading.RLock()
    cup = dataclasses.replace(_seen("obj3", (0.30, -0.10), "cup", 0.8), target=(0.10, 0.20, 0.0))
    p.put_in_place("t", cup, 10.0)
    heights = {"cup": 0.1, "mug": 0.1}
    later = 10.0 + p.settings.recall_window + 100.0          # long past what a view's sighting holds
    again = p._recall([_seen("obj1", (0.12, 0.19)), _seen("obj2", (-0.3, 0.0))], later, "t", heights)
    assert again[0].label == "cup" and again[0].confidence == 0.8 and again[0].detail.meta["recalled"] == 10.0
    assert again[1].label is None
    # not one of another height, nor when this view names another object the cup, nor on another table,
    # nor once the place's memory has run out
    assert p._recall([_seen("a", (0.1, 0.2))], later, "t", {"cup": 0.2})[0].label is None
    assert p._recall([_seen("a", (0.1, 0.2)), _seen("b", (0.4, 0.0), "cup", 0.5)], later, "t", heights)[0].label is None
    assert p._recall([_seen("a", (0.1, 0.2))], later, "other", heights)[0].label is None
    assert p._recall([_seen("a", (0.1, 0.2))], 10.0 + p.settings.placed_window + 1.0, "t", heights)[0].label is None


def _looking_down(stamp: float, depth: np.ndarray | None = None):
    """An observation whose TOF camera looks straight down at the table frame's origin from 1 m (table
    frame = map frame): table point (x, y) is at TOF pixel (88 + 100 x, 72 - 100 y); ``depth``: its
    depth image (default: the bare top, 1 m everywhere)."""
    from types import SimpleNamespace
    pose = np.eye(4)
    pose[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    pose[2, 3] = 1.0
    k = SimpleNamespace(fx=100.0, fy=100.0, cx=88.0, cy=72.0, width=176, height=144)
    depth = np.ones((144, 176), np.float32) if depth is None else depth
    return SimpleNamespace(stamp=stamp, detail=SimpleNamespace(tof_pose=pose, tof_intrinsics=k, depth=depth))


ONE = np.array([[0.5]])        # one object's likelihood of the one learned name


def _in_view(id_, xy, label=None, confidence=0.0):
    o = _seen(id_, xy, label, confidence)
    mask = np.zeros((144, 176), bool)
    u, v = int(88 + 100 * xy[0]), int(72 - 100 * xy[1])
    mask[max(v - 3, 0):v + 4, max(u - 3, 0):u + 4] = True
    o.detail.meta["table_pose"] = np.eye(4)
    o.detail.tof_mask = mask
    return o


def test_a_known_object_surely_seen_at_its_place_is_not_also_elsewhere():
    from skills.services.perception import Perception, Settings, Sighting

    p = Perception.__new__(Perception)            # _taken needs only settings and its memory
    p.settings, p._placed = Settings(), {("t", "cup"): Sighting(10.0, "t", "cup", (0.10, 0.20), 0.8, 0.05)}
    names = ["mug", "cup"]
    # a look-alike 40 cm away may not be the cup; one beside the place (the cup itself, seen split or
    # shifted: within both footprints) may, and any object may be the mug
    objects = [_in_view("obj1", (-0.30, 0.20)), _in_view("obj2", (0.16, 0.24))]
    verdicts = np.array([[0.1, 0.5], [0.1, 0.6]])      # likelihoods: rows objects, columns names
    assert p._taken(_looking_down(20.0), objects, names, "t", verdicts) == [(0, 1)]
    assert p._taken(_looking_down(20.0), objects, names, "other", verdicts) == []
    # long after, the cup's sighting no longer holds
    assert p._taken(_looking_down(10.0 + p.settings.placed_window + 1.0), objects[:1], names, "t", verdicts) == []
    assert not p._placed


def test_a_place_in_view_whose_object_looks_less_like_it_than_one_elsewhere_does_not_hide_that_one():
    """The robot carried a look-alike to the jar's place; a view showing both sees the jar (0.7) look more
    like itself than the look-alike at its place (0.4): the sighting does not rule the jar out."""
    from skills.services.perception import Perception, Settings, Sighting

    p = Perception.__new__(Perception)
    p.settings, p._placed = Settings(), {("t", "jar"): Sighting(10.0, "t", "jar", (0.10, 0.20), 0.5, 0.05)}
    objects = [_in_view("obj1", (-0.30, 0.20)), _in_view("obj2", (0.10, 0.20))]
    assert p._taken(_looking_down(20.0), objects, ["jar"], "t", np.array([[0.7], [0.4]])) == []
    # less clearly (within placed_doubt), with what stands there cut by the border, or with the place out
    # of view, the memory holds
    assert p._taken(_looking_down(20.0), objects, ["jar"], "t", np.array([[0.55], [0.4]])) == [(0, 0)]
    objects[1].detail.meta["partial"] = True
    assert p._taken(_looking_down(20.0), objects, ["jar"], "t", np.array([[0.7], [0.4]])) == [(0, 0)]
    p._placed[("t", "jar")] = Sighting(10.0, "t", "jar", (0.90, 0.20), 0.5, 0.05)    # beyond the image's edge
    assert p._taken(_looking_down(20.0), objects[:1], ["jar"], "t", np.array([[0.9]])) == [(0, 0)]


def test_a_place_seen_empty_frees_its_objects_name():
    from skills.services.perception import Perception, Settings, Sighting

    p = Perception.__new__(Perception)
    p.settings = Settings()
    cup = Sighting(10.0, "t", "cup", (0.10, 0.20), 0.8, 0.05)
    # the place out of view (x = 0.9 is beyond the image's right edge): the cup's name stays taken
    p._placed = {("t", "cup"): dataclasses.replace(cup, position=(0.90, 0.20))}
    assert p._taken(_looking_down(20.0), [_in_view("obj1", (-0.30, 0.20))], ["cup"], "t", ONE) == [(0, 0)]
    # the place hidden behind an object of this view: still taken
    p._placed = {("t", "cup"): cup}
    hiding = _in_view("obj2", (-0.30, 0.20))
    hiding.detail.tof_mask[72 - 20, 88 + 10] = True
    assert p._taken(_looking_down(20.0), [hiding], ["cup"], "t", ONE) == [(0, 0)]
    # the place in view and bare: the cup was moved by someone; the look-alike may be it
    assert p._taken(_looking_down(20.0), [_in_view("obj1", (-0.30, 0.20))], ["cup"], "t", ONE) == []
    assert not p._placed


def test_an_object_put_at_its_place_counts_as_seen_there():
    import threading

    from skills.services.perception import Perception, Settings

    p = Perception.__new__(Perception)
    p.settings, p._placed, p._lock = Settings(), {}, threading.RLock()
    cup = dataclasses.replace(_seen("obj3", (0.30, -0.10), "cup", 0.8), target=(0.90, 0.20, 0.0))
    p.put_in_place("t", cup, 10.0)
    # its place out of the later view (x = 0.9): a look-alike 60 cm from it is not the cup
    assert p._taken(_looking_down(20.0), [_in_view("obj1", (0.30, 0.20))], ["cup"], "t", ONE) == [(0, 0)]
    # one put there on an unsure recognition does not count
    p._placed.clear()
    p.put_in_place("t", dataclasses.replace(cup, confidence=0.1), 10.0)
    assert not p._placed


def test_an_object_seen_in_one_view_whose_place_others_show_bare_is_not_learned():
    from types import SimpleNamespace

    from skills.services.perception import _Cluster, _phantom

    def view(*masked_at):
        """A looking-down view whose objects cover the given table points."""
        found = [_in_view(f"o{k}", xy).detail for k, xy in enumerate(masked_at)]
        return _looking_down(0.0), SimpleNamespace(pose=np.eye(4)), found

    speck = SimpleNamespace(position=np.array([0.1, 0.2]), size=(0.02, 0.02, 0.01))
    once = _Cluster([(0, speck)])
    assert _phantom(once, [view((0.1, 0.2)), view(), view()])           # two views show its place bare
    assert not _phantom(once, [view((0.1, 0.2)), view(), view((0.1, 0.2))])   # one, the other hides it
    assert not _phantom(_Cluster([(0, speck), (1, speck)]), [view((0.1, 0.2)), view((0.1, 0.2)), view()])


def test_a_place_the_tof_gets_no_return_from_or_sees_something_in_front_of_is_not_shown_bare():
    """Seed 16's far cans on a walnut top, seen whole from close once, were dropped as phantoms: the
    views from the start project their places into the image, where the dark top gave no return."""
    from types import SimpleNamespace

    from skills.services.perception import _Cluster, _phantom

    around = np.s_[72 - 20 - 5:72 - 20 + 6, 88 + 10 - 5:88 + 10 + 6]    # table point (0.1, 0.2) and above
    no_return, in_front, beyond = (np.ones((144, 176), np.float32) for _ in range(3))
    no_return[around] = np.nan
    in_front[around] = 0.9                   # 10 cm above the top: something this view did not mask
    beyond[around] = 1.01                    # the top itself, within the TOF's noise
    seen = _in_view("o0", (0.1, 0.2)).detail
    table = SimpleNamespace(pose=np.eye(4))
    once = _Cluster([(0, SimpleNamespace(position=np.array([0.1, 0.2]), size=(0.07, 0.07, 0.12)))])

    from skills.services.perception import place_seen
    answers = [place_seen(_looking_down(0.0, d), np.eye(4), [], (0.1, 0.2), above=0.06)
               for d in (no_return, in_front, beyond)]
    assert answers == ["unseen", "covered", "bare"]
    assert place_seen(_looking_down(0.0), np.eye(4), [], (0.9, 0.2)) == "unseen"        # out of the image
    assert place_seen(_looking_down(0.0), np.eye(4), [seen.tof_mask], (0.1, 0.2)) == "covered"

    def views(*depths):
        return [(_looking_down(0.0), table, [seen])] + [(_looking_down(0.0, d), table, []) for d in depths]

    assert not _phantom(once, views(no_return, no_return))
    assert not _phantom(once, views(in_front, None))     # one view shows the place bare, one does not
    assert _phantom(once, views(beyond, None))


def test_a_box_seen_round_from_one_view_keeps_the_heading_the_others_agree_on():
    """Seed 38's soap box: five views see it oblong at -85 deg, one sees it round (its yaw a
    placeholder 0); it was learned round, and put back at a random heading."""
    views = [_object(0, 0, yaw=math.radians(y), size=(0.094, 0.06, 0.04), period=math.pi)
             for y in (-84.7, -84.7, -82.9, -84.3, -82.4)] + [_object(0, 0, size=(0.097, 0.092, 0.04))]
    box = _Cluster(list(enumerate(views)))
    assert box.yaw_period == math.pi and math.degrees(box.yaw) == pytest.approx(-83.8, abs=0.2)


def test_a_view_that_sees_a_learned_box_round_gives_its_top_s_heading():
    seen = scene_object("obj1", dataclasses.replace(_object(0, 0, size=(0.086, 0.072, 0.068)),
                                                    box_yaw=math.radians(50.0)))
    assert seen.symmetry == 0.0 and seen.shape == "cylinder"
    cube = as_learned(seen, math.pi / 2)
    assert cube.symmetry == pytest.approx(math.pi / 2) and cube.shape == "box"
    assert math.degrees(cube.yaw) == pytest.approx(-40.0)
    assert as_learned(seen, 0.0) is seen                       # learned round: stays round
    assert as_learned(seen, math.pi) is seen                   # learned oblong (perhaps a can): as seen
    oblong = scene_object("obj2", _object(0, 0, yaw=0.3, size=(0.1, 0.05, 0.04), period=math.pi))
    assert as_learned(oblong, math.pi / 2) is oblong           # this view's own heading stands
    square = scene_object("obj3", _object(0, 0, yaw=math.radians(6.0), size=(0.128, 0.105, 0.07),
                                          period=math.pi / 2, box_yaw=math.radians(-84.0)))
    tea_box = as_learned(square, math.pi)                      # learned oblong, its long side across the view
    assert tea_box.symmetry == pytest.approx(math.pi) and math.degrees(tea_box.yaw) == pytest.approx(-84.0)


def test_an_oblong_box_whose_footprints_look_square_is_known_by_its_tops():
    """Seed 7's tea box (7 x 12 cm, 7 cm tall, at -85.7 deg) from the table's end, its long side across the
    lines of sight: footprints 13 x 8-12 cm, square in two views, round in one; it was learned square, its
    yaw modulo a quarter turn 89 deg off. Its five tops agree on -83 to -86 deg. A cube's tops agree only
    modulo a quarter turn (their long sides are noise's): it stays square."""
    deg = math.radians
    views = [  # footprint (length, width), period, yaw, top's heading, top's fill, line of sight (deg)
        ((0.129, 0.120), math.pi / 2, 3.9, -86.1, 0.94, -7.4), ((0.126, 0.108), 0.0, 0.0, -82.8, 0.73, -5.7),
        ((0.130, 0.103), math.pi, -85.3, -85.3, 0.87, -9.2), ((0.128, 0.105), math.pi / 2, 6.0, -84.0, 0.85, -9.1),
        ((0.131, 0.085), math.pi, -83.3, -83.3, 0.92, -7.4)]
    tea_box = _Cluster([(k, _object(0, 0, yaw=deg(y), size=(*f, 0.073), period=p, box_yaw=deg(b), top_fill=t,
                                    sight=deg(s))) for k, (f, p, y, b, t, s) in enumerate(views)])
    assert tea_box._footprint_period() != math.pi
    assert tea_box.yaw_period == math.pi
    assert abs(wrap_yaw(tea_box.yaw - deg(-85.7), math.pi)) < deg(3)
    cube = _Cluster([(k, _object(0, 0, yaw=deg(5.0), size=(0.08, 0.075, 0.06), period=math.pi / 2,
                                 box_yaw=deg(5.0 if k % 2 else -85.0), top_fill=0.9, sight=deg(-8.0)))
                     for k in range(5)])
    assert cube.yaw_period == pytest.approx(math.pi / 2)


def test_a_cube_that_some_views_see_round_is_square_when_more_see_it_square():
    """Seed 34's cube: square in four of six views (yaws -43 to -48 deg modulo a quarter turn), round in two."""
    views = [_object(0, 0, yaw=math.radians(y), size=(0.086, 0.072, 0.068), period=math.pi / 2)
             for y in (-42.8, -39.7, -48.2, -43.3)] + [_object(0, 0, size=(0.072, 0.071, 0.068))] * 2
    cube = _Cluster(list(enumerate(views)))
    assert cube.yaw_period == pytest.approx(math.pi / 2) and math.degrees(cube.yaw) == pytest.approx(-43.5, abs=0.5)
    can = _Cluster(list(enumerate(views[:1] + views[4:])))                # one square view against two round
    assert can.yaw_period == 0.0
