"""Tidy-state comparison: each kind of defect, yaw symmetry, and the score."""

import numpy as np
import pytest

from perception.tidy import Layout, Placement, Seen, compare, yaw_error

LAYOUT = Layout([Placement("mug", 0.0, 0.0, 0.0, np.pi), Placement("can", 0.3, 0.1, 0.0, 0.0),
                 Placement("box", -0.2, 0.2, 0.5, np.pi)])


def test_tidy_table_scores_one():
    seen = [Seen("mug", 0.01, 0.0, np.pi), Seen("can", 0.3, 0.12, 2.0), Seen("box", -0.2, 0.2, 0.5)]
    r = compare(LAYOUT, seen)
    assert r.tidy and r.score == 1.0 and sorted(r.in_place) == ["box", "can", "mug"]


def test_each_defect_is_reported():
    seen = [Seen("mug", 0.10, 0.0, 0.0),               # moved 10 cm
            Seen("box", -0.2, 0.2, 0.5 + np.radians(40)),  # turned 40 degrees
            Seen("mug", 0.0, 0.0, 0.0),                # a second mug: the one in place counts
            Seen("bowl", 0.5, 0.5), Seen(None, 0.4, -0.2)]
    r = compare(LAYOUT, seen, [3e-4, 1e-4])
    assert r.in_place == ["mug"] and r.missing == ["can"]
    (box,) = r.out_of_place
    assert box.name == "box" and box.position_error < 1e-9 and box.yaw_error == pytest.approx(np.radians(40))
    assert sorted(s.name for s in r.extra) == ["bowl", "mug"]
    assert len(r.rubbish) == 1 and r.debris_area == pytest.approx(4e-4) and r.debris_regions == 2
    # 1 in place of 3 layout + 2 extra + 1 rubbish + 2 debris regions
    assert r.score == pytest.approx(1 / 8) and not r.tidy


def test_an_object_not_seen_counts_as_in_place_only_if_no_view_shows_its_place():
    seen = [Seen("mug", 0.0, 0.0, 0.0), Seen("box", -0.2, 0.2, 0.5)]       # the can: not seen
    hidden = compare(LAYOUT, seen, hidden={"can"})
    assert hidden.tidy and hidden.hidden == ["can"] and hidden.missing == [] and hidden.score == 1.0
    shown = compare(LAYOUT, seen, hidden={"box"})                        # the box is seen: no matter
    assert not shown.tidy and shown.missing == ["can"] and shown.hidden == [] and shown.score == pytest.approx(2 / 3)
    # seen elsewhere, it is out of place, hidden place or not
    moved = compare(LAYOUT, seen + [Seen("can", 0.5, 0.3)], hidden={"can"})
    assert not moved.tidy and [m.name for m in moved.out_of_place] == ["can"]


def test_tolerances_decide():
    seen = [Seen("mug", 0.025, 0.0), Seen("can", 0.3, 0.1), Seen("box", -0.2, 0.2, 0.5)]
    assert compare(LAYOUT, seen).tidy
    assert not compare(LAYOUT, seen, position_tolerance=0.02).tidy
    assert not compare(LAYOUT, seen, [6e-4]).tidy


def test_yaw_error_respects_symmetry():
    assert yaw_error(0.1, np.pi + 0.1, np.pi) == pytest.approx(0.0, abs=1e-12)
    assert yaw_error(0.0, np.pi / 2, np.pi / 2) == pytest.approx(0.0, abs=1e-12)
    assert yaw_error(0.0, np.pi / 2, np.pi) == pytest.approx(np.pi / 2)
    assert yaw_error(0.0, 3.0, 0.0) == 0.0


def test_layout_round_trips_as_json():
    import json

    assert Layout.from_dict(json.loads(json.dumps(LAYOUT.to_dict()))) == LAYOUT
