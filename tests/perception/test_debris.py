"""The table GMM flags what is not table: a dark spot, and a same-coloured one by NIR."""

import dataclasses

import numpy as np
import pytest
import synthetic_frames as sf

from perception.debris import TableModel, TableModelParams
from perception.objects import extract_objects
from perception.table import detect_table

TABLE = dict(color=(0.85, 0.8, 0.7), rho=0.6)


def _scene(*extra, seed=0):
    bodies = [sf.table_top(**TABLE), sf.box((3, 3, 0.01), (1, 0, 0.0), color=(0.3, 0.3, 0.3), rho=0.4),
              sf.cylinder(0.035, 0.12, (0.95, -0.2, 0.72), color=(0.1, 0.2, 0.9), rho=0.3), *extra]
    return sf.render(bodies, noise=0.001, seed=seed)


def _spot(centre, color, rho, size=0.05, height=0.003):
    return sf.box((size, size, height), (centre[0], centre[1], 0.72 + height / 2), color=color, rho=rho)


def _learn(frame, params):
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration)
    return TableModel.learn_from(frame.cloud, table, frame.registration, frame.color, frame.nir,
                                 frame.integration_time, objects, params)


def _detect(model, frame):
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration)
    return table, model.detect(frame.cloud, table, frame.registration, frame.color, frame.nir,
                               frame.integration_time, objects)


def _iou(a, b):
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


@pytest.fixture(scope="module")
def model():
    return _learn(_scene(seed=1), TableModelParams())


def test_clean_table_and_its_objects_give_no_debris(model):
    _, regions = _detect(model, _scene(seed=2))
    assert regions == []


def test_dark_spot_is_found_with_a_matching_box(model):
    table, regions = _detect(model, _scene(_spot((1.15, 0.1), (0.25, 0.18, 0.1), 0.25), seed=3))
    assert len(regions) == 1
    r = regions[0]
    truth = table.to_table(np.array([[1.125, 0.075, 0.72], [1.175, 0.125, 0.72]]))[:, :2]
    box = (truth[:, 0].min(), truth[:, 1].min(), truth[:, 0].max(), truth[:, 1].max())
    assert _iou(r.table_box, box) > 0.5
    assert r.area == pytest.approx(0.05 * 0.05, rel=0.4)
    x0, y0, x1, y1 = r.color_box
    assert 0 <= x0 < x1 <= 640 and 0 <= y0 < y1 <= 480


def test_nir_finds_what_colour_cannot(model):
    same_colour = _spot((1.15, 0.1), TABLE["color"], 0.2)      # table-coloured, dark in NIR
    frame = _scene(same_colour, seed=4)
    _, regions = _detect(model, frame)
    assert len(regions) == 1
    colour_only = _learn(_scene(seed=1), TableModelParams(use_nir=False))
    _, regions = _detect(colour_only, frame)
    assert regions == []


def test_table_model_survives_the_database(model, tmp_path):
    from perception.database import Database

    with Database(tmp_path / "t.db") as db:
        db.set_table_model("kitchen", model)
        again = db.table_model("kitchen")
    values = np.random.default_rng(0).normal(size=(50, 3))
    assert np.allclose(model.score(values), again.score(values))
    assert again.threshold == model.threshold


def _grains(centre, spacing, n=4, size=0.006):
    """An n x n lattice of dark grains ``spacing`` apart (centre to centre), 1 mm high."""
    offsets = (np.arange(n) - (n - 1) / 2) * spacing
    return [sf.box((size, size, 0.001), (centre[0] + dx, centre[1] + dy, 0.7205),
                   color=(0.25, 0.18, 0.1), rho=0.25) for dx in offsets for dy in offsets]


def _table_box(table, x0, y0, x1, y1):
    """A world-frame rectangle on the top as a table-frame box."""
    truth = table.to_table(np.array([[x0, y0, 0.72], [x1, y1, 0.72]]))[:, :2]
    return truth[:, 0].min(), truth[:, 1].min(), truth[:, 0].max(), truth[:, 1].max()


def test_scattered_grains_are_one_region_with_the_spills_box(model):
    spacing, size = 0.015, 0.006                        # 9 mm of table between grains
    frame = _scene(*_grains((1.15, 0.1), spacing, size=size), seed=5)
    table, regions = _detect(model, frame)
    assert len(regions) == 1
    half = 1.5 * spacing + size / 2
    assert _iou(regions[0].table_box, _table_box(table, 1.15 - half, 0.1 - half, 1.15 + half, 0.1 + half)) > 0.5
    # Joined within 5 mm, the grains fall apart: no region has the spill's box.
    _, regions = _detect(_learn(_scene(seed=1), TableModelParams(join=0.005)), frame)
    truth = _table_box(table, 1.15 - half, 0.1 - half, 1.15 + half, 0.1 + half)
    assert all(_iou(r.table_box, truth) <= 0.5 for r in regions)


def test_two_spills_a_few_centimetres_apart_stay_two(model):
    frame = _scene(_spot((1.15, 0.06), (0.25, 0.18, 0.1), 0.25, size=0.04),
                   _spot((1.15, 0.13), (0.25, 0.18, 0.1), 0.25, size=0.04), seed=6)   # 3 cm gap
    table, regions = _detect(model, frame)
    assert len(regions) == 2
    truths = [_table_box(table, 1.13, y - 0.02, 1.17, y + 0.02) for y in (0.06, 0.13)]
    assert sorted(max(_iou(r.table_box, t) for r in regions) for t in truths)[0] > 0.5


def test_a_raised_flat_thing_is_no_debris(model):
    slab = sf.box((0.05, 0.05, 0.012), (1.15, 0.1, 0.726), color=(0.25, 0.18, 0.1), rho=0.25)  # 12 mm high
    frame = _scene(slab, seed=7)
    table = detect_table(frame.cloud)
    # No objects given: the rise test alone must reject it.
    detect = lambda m: m.detect(frame.cloud, table, frame.registration, frame.color, frame.nir,
                                frame.integration_time, ())
    assert detect(model) == []
    truth = _table_box(table, 1.125, 0.075, 1.175, 0.125)
    found = detect(_learn(_scene(seed=1), TableModelParams(max_rise=float("inf"))))
    assert any(_iou(r.table_box, truth) > 0.5 for r in found)


def test_growth_into_the_object_margin_follows_dirty_pixels_only_and_only_so_far():
    from perception.debris import _grow_through

    labels = np.zeros((5, 12), np.int32)
    labels[1:4, 0:3] = 7                                 # a region found outside the margin
    dirty = np.zeros((5, 12), bool)
    dirty[2, 3:12] = True                                # a dirty streak into the margin
    dirty[0, 8:12] = True                                # dirt not touching the region
    grown = _grow_through(labels, dirty, steps=4)
    assert (grown[2, 3:7] == 7).all() and (grown[2, 7:] == 0).all()
    assert (grown[0] == 0).all() and (grown[labels == 7] == 7).all()
    assert ((grown > 0) & ~dirty & (labels == 0)).sum() == 0


def test_params_name_the_bad_join_rule():
    with pytest.raises(ValueError, match="join_by"):
        TableModelParams(join_by="grid")


def _far_part_unseen(frame, beyond: float):
    """``frame`` as a TOF camera that gets no light back from the top beyond x = ``beyond`` (a dark,
    distant top): those pixels invalid; the colour camera still sees all of it."""
    far = frame.cloud.valid & (frame.cloud.world[..., 0] > beyond)
    depth, nir = frame.depth.copy(), frame.nir.copy()
    depth[far], nir[far] = np.nan, np.nan
    return dataclasses.replace(frame, depth=depth, nir=nir, _cloud=None, _registration=None)


def test_a_spill_where_the_tof_sees_no_top_is_found_on_the_memorised_extent(model):
    """The top's far 25 cm return no TOF light: the visible top ends short of a dark spill there, which only
    the top's known extent (its memorised size, 3 cm in from the edges) lets the colour camera's pixels count."""
    frame = _far_part_unseen(_scene(_spot((1.45, -0.1), (0.25, 0.18, 0.1), 0.25), seed=5), beyond=1.35)
    memorised = np.eye(4)
    memorised[:3, 3] = (1.0, 0.0, 0.72)                                  # the top's centre, x along its length
    table = detect_table(frame.cloud, reference=memorised)
    objects = extract_objects(frame.cloud, table, frame.registration)
    assert table.polygon[:, 0].max() < 0.36                             # the visible top ends at x = 1.35

    def detect(top):
        return model.detect(frame.cloud, top, frame.registration, frame.color, frame.nir, frame.integration_time,
                            objects)

    assert detect(table) == []
    (found,) = detect(table.extended((1.2, 0.8), 0.03))
    assert _iou(found.table_box, (0.425, -0.125, 0.475, -0.075)) > 0.5
    clean = _far_part_unseen(_scene(seed=6), beyond=1.35)                # and the clean top's far part is clean
    top = detect_table(clean.cloud, reference=memorised).extended((1.2, 0.8), 0.03)
    assert model.detect(clean.cloud, top, clean.registration, clean.color, clean.nir, clean.integration_time,
                        extract_objects(clean.cloud, top, clean.registration)) == []


def test_near_part_cuts_the_top_on_the_side_nearest_the_viewpoint():
    frame = _scene(seed=7)
    table = detect_table(frame.cloud)
    lo, hi = table.polygon.min(axis=0), table.polygon.max(axis=0)
    beside = table.to_world(np.array([0.0, lo[1] - 0.9, 0.6]))          # beyond the -y long side
    part = table.near_part(beside, 0.5)
    assert part.polygon[:, 1].min() == pytest.approx(lo[1])
    assert part.polygon[:, 1].max() == pytest.approx((lo[1] + hi[1]) / 2)
    assert part.polygon[:, 0].min() == pytest.approx(lo[0], abs=0.01)
    assert part.polygon[:, 0].max() == pytest.approx(hi[0], abs=0.01)
    trimmed = table.near_part(beside, 0.5, trim=0.03).polygon            # and 3 cm in from the near edge
    assert trimmed[:, 1].min() == pytest.approx(lo[1] + 0.03)
    assert trimmed[:, 1].max() == pytest.approx((lo[1] + hi[1]) / 2)
    end = table.to_world(np.array([hi[0] + 0.7, 0.1, 0.6]))            # beyond the +x end
    assert table.near_part(end, 0.25).polygon[:, 0].min() == pytest.approx(hi[0] - 0.25 * (hi[0] - lo[0]))
    assert table.near_part(end, 1.0) is table


def test_a_look_trusted_for_its_near_part_reports_no_spill_beyond_it(model):
    """A spill on the near half of the top is found and one on the far half is left to a view from there."""
    near, far = (0.9, 0.1), (1.35, -0.1)
    frame = _scene(_spot(near, (0.25, 0.18, 0.1), 0.25), _spot(far, (0.25, 0.18, 0.1), 0.25), seed=9)
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration)

    def found(top):
        regions = model.detect(frame.cloud, top, frame.registration, frame.color, frame.nir,
                               frame.integration_time, objects)
        return sorted(tuple(np.round(table.to_world(np.array([*r.centre, 0.0]))[:2], 2)) for r in regions)

    assert found(table) == [near, far]                                   # both are in view
    assert found(table.near_part(frame.color_pose[:3, 3], 0.5)) == [near]
