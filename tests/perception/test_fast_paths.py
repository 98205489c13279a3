"""The per-frame fast paths give the bits the straightforward code gives.

Each speed-up of a stage of ``perceive`` (``benchmarks/perception_latency.py``)
is checked against a plain reference computation (the code it replaced) on a
frame of the latency benchmark's messy table, and on synthetic inputs chosen
to reach the edge cases (every grey level, short rows, NaNs, far outliers).
Equality is exact: these are rearrangements of the same arithmetic, and a
flipped bit could flip a histogram bin or a debris pixel.
"""

from dataclasses import replace
from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from sklearn.mixture import GaussianMixture

from hardware.sim import generate
from hardware.sim.world import World
from perception import cloud as cloud_module
from perception import debris
from perception.camera import bounding_box, project, transform
from perception.debris import TableModel, debris_grid, table_features
from perception.features import (FeatureConfig, FeatureExtractor, _distances, balanced, color_histogram,
                                 grey_world, shape_distribution)
from perception.frame import Frame
from perception.material import MaterialFeatures, PixelSamples, _local_spread, pixel_features
from perception import objects
from perception.objects import Extraction, TableObject, extract_objects
from perception.radiance import plane_incidence, reflectance
from perception.table import detect_table
from perception.texture import DenseSIFT, _first


@pytest.fixture(scope="module")
def messy():
    """The latency benchmark's scene: seed 0's messy table (objects, rubbish, spills), and its tidy state."""
    tidy = generate.tidy(0, n_objects=7)
    learned_on = Frame.of(World(tidy, seed=0).camera.capture())
    frame = Frame.of(World(generate.mess(tidy, 0), seed=1).camera.capture())
    table = detect_table(learned_on.cloud)
    objects = extract_objects(learned_on.cloud, table, learned_on.registration, nir=learned_on.nir)
    model = TableModel.learn_from(learned_on.cloud, table, learned_on.registration, learned_on.color,
                                  learned_on.nir, learned_on.integration_time, objects)
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    assert len(objects) >= 8
    return SimpleNamespace(frame=frame, table=table, objects=objects, model=model)


# -- colour and texture --------------------------------------------------------------


def test_white_balance_is_the_per_pixel_product(messy):
    every_level = (np.arange(37 * 53 * 3) * 7 % 256).astype(np.uint8).reshape(37, 53, 3)
    for image in (messy.frame.color, every_level, every_level[::-1].copy()):
        for gains in (grey_world(image), (1.0, 1.0, 1.0), (0.31, 1.7, 2.9), (1.0243474, 0.88735485, 1.1150461)):
            g = np.asarray(gains, np.float32)
            want = cv2.multiply(image, (float(g[0]), float(g[1]), float(g[2]), 0.0), dtype=cv2.CV_8U)
            assert np.array_equal(balanced(image, g), want)


def _reference_dense_sift(sift: DenseSIFT, gray: np.ndarray, mask: np.ndarray) -> np.ndarray:
    box = bounding_box(mask)
    if box is None:
        return np.zeros((0, 128), np.float32)
    bx0, by0, bx1, by1 = box
    h, w = gray.shape
    pad = sift.reach
    y0, y1 = max(0, by0 - pad), min(h, by1 + pad)
    x0, x1 = max(0, bx0 - pad), min(w, bx1 + pad)
    crop = np.ascontiguousarray(gray[y0:y1, x0:x1])
    half = sift.step // 2
    gy = np.arange(_first(by0, sift.step, half), by1, sift.step)
    gx = np.arange(_first(bx0, sift.step, half), bx1, sift.step)
    grid_y, grid_x = np.meshgrid(gy, gx, indexing="ij")
    inside = mask[grid_y, grid_x]
    if sift.min_contrast > 0:
        inside &= sift._contrast(crop)[grid_y - y0, grid_x - x0] >= sift.min_contrast
    pts = np.stack([grid_x[inside] - x0, grid_y[inside] - y0], axis=1)
    if len(pts) == 0:
        return np.zeros((0, 128), np.float32)
    kps = [cv2.KeyPoint(float(x), float(y), sift.bin_size / 1.5, 0.0) for x, y in pts]
    _, desc = cv2.SIFT_create().compute(crop, kps)
    return np.zeros((0, 128), np.float32) if desc is None else desc.astype(np.float32)


def test_objects_colour_boxes_are_their_masks_boxes(messy):
    # perceive hands each object's colour_box to the cues instead of scanning the frame for it.
    image = FeatureExtractor(FeatureConfig(), None).balance(messy.frame.color)
    for o in messy.objects:
        assert o.color_box == bounding_box(o.color_mask)
        assert np.array_equal(color_histogram(image, o.color_mask, box=o.color_box),
                              color_histogram(image, o.color_mask))


def test_objects_are_described_from_their_whole_frame_masks(messy):
    # each object's points, height and range are read from its mask's box, not the whole TOF frame;
    # nearer objects' colour pixels are taken from farther ones within each one's box
    cloud, table = messy.frame.cloud, messy.table
    height = table.plane.distance(cloud.world.astype(np.float64))
    taken = np.zeros(messy.objects[0].color_mask.shape, bool)
    for o in messy.objects:                                    # nearest first
        assert np.array_equal(o.points, cloud.world[o.tof_mask].astype(np.float64))
        assert o.size[2] == float(np.nanmax(height[o.tof_mask]))
        assert o.range == float(np.median(cloud.ranges[o.tof_mask]))
        own = messy.frame.registration.color_mask(o.tof_mask, Extraction().color_margin) & ~taken
        assert np.array_equal(o.color_mask, own)
        taken |= own


def test_footprint_cells_are_the_whole_grids_rasters():
    # each part's hull raster is kept within its own box; overlaps and gaps are those of whole grids
    rng = np.random.default_rng(3)
    shape, kernel = (60, 70), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
    hulls = []
    for _ in range(40):
        centre = rng.integers(8, 55, size=2)
        ij = (centre + rng.normal(size=(int(rng.integers(1, 30)), 2)) * rng.uniform(0.3, 6)).astype(np.int32)
        hulls.append(np.clip(ij, 2, (shape[1] - 3, shape[0] - 3)).astype(np.int32))
    grow = [0, 1] * 20
    cells = [objects._Cells.of_hull(ij, g) for ij, g in zip(hulls, grow)]
    whole = []
    for ij, g in zip(hulls, grow):
        r = np.zeros(shape, np.uint8)
        cv2.fillConvexPoly(r, cv2.convexHull(ij), 1)
        whole.append(cv2.dilate(r, kernel) if g else r)
    for c, w in zip(cells, whole):
        assert np.array_equal(c.window(0, 0, shape[1], shape[0]), w)
    for a in range(len(cells)):
        for b in range(len(cells)):
            assert cells[a].overlaps(cells[b]) == bool(np.any(whole[a] & whole[b]))
            outside = cv2.distanceTransform((whole[a] == 0).astype(np.uint8), cv2.DIST_L2, 3)
            assert cells[a].gap(cells[b], shape[::-1]) == float(outside[whole[b] > 0].min())
    # every pair that shares a cell (hulls, or a hull and the other's "shadow") is among the meeting
    # pairs, which come in the order of two nested loops
    pairs = objects._meeting_pairs(list(range(len(cells))), cells, cells[::-1])
    want = [(a, b) for a in range(len(cells)) for b in range(a + 1, len(cells))
            if any(x.overlaps(y) for x, y in ((cells[a], cells[b]), (cells[a], cells[::-1][b]),
                                              (cells[b], cells[::-1][a])))]
    assert set(want) <= set(pairs) and pairs == sorted(pairs) and len(want) < len(pairs) < 40 * 39 / 2


def test_top_percentile_of_finite_heights_is_nanpercentiles(messy):
    rng = np.random.default_rng(4)
    height = messy.table.plane.distance(messy.frame.cloud.world.astype(np.float64))
    samples = [height[o.tof_mask] for o in messy.objects] + [rng.normal(size=n) for n in (1, 2, 3, 20, 999)]
    for h in samples:
        assert np.isfinite(h).all()
        assert float(np.percentile(h, 95)) == float(np.nanpercentile(h, 95))


def _reference_footprints(local, parts, camera, cell, link, height_tolerance, use_shadows,
                          shadow_share, shadow_reach, top_percentile=100.0):
    """``objects._footprints`` as of c565bed: every part's rasters over the whole grid."""
    ids = [int(i) for i in np.unique(parts[parts > 0])]
    if len(ids) <= 1:
        return parts.copy()
    pts = {i: local[parts == i] for i in ids}
    cam = np.asarray(camera, dtype=np.float64)
    shade = {}
    for i in ids:
        p = pts[i]
        scale = cam[2] / np.maximum(cam[2] - p[:, 2], 1e-6)
        shade[i] = np.vstack([p[:, :2], cam[:2] + (p[:, :2] - cam[:2]) * scale[:, None]])
    allxy = np.vstack([shade[i] for i in ids])
    origin = allxy.min(axis=0) - (link + 1) * cell
    size = np.ceil((allxy.max(axis=0) - origin) / cell).astype(int) + link + 2
    if size[0] * size[1] > 4_000_000:
        shade = {i: pts[i][:, :2] for i in ids}
        allxy = np.vstack([shade[i] for i in ids])
        origin = allxy.min(axis=0) - (link + 1) * cell
        size = np.ceil((allxy.max(axis=0) - origin) / cell).astype(int) + link + 2
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * link + 1, 2 * link + 1))

    def raster(xy):
        r = np.zeros((size[1], size[0]), np.uint8)
        cv2.fillConvexPoly(r, cv2.convexHull(np.floor((xy - origin) / cell).astype(np.int32)), 1)
        return r

    hull = {i: cv2.dilate(raster(pts[i][:, :2]), kernel) if link > 0 else raster(pts[i][:, :2]) for i in ids}
    shadow = {i: raster(shade[i]) for i in ids}
    top = {i: float(np.percentile(pts[i][:, 2], top_percentile)) for i in ids}
    parent = {i: i for i in ids}

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def gap(a, b):
        outside = cv2.distanceTransform((a == 0).astype(np.uint8), cv2.DIST_L2, 3)
        return float(outside[b > 0].min())

    for a in ids:
        for b in ids:
            if a >= b:
                continue
            joined = bool(np.any(hull[a] & hull[b]))
            small, large = sorted((len(pts[a]), len(pts[b])))
            if (not joined and use_shadows and abs(top[b] - top[a]) <= height_tolerance
                    and small <= shadow_share * large):
                reach = shadow_reach * max(objects._width(pts[a], cam), objects._width(pts[b], cam)) / cell
                joined = ((np.any(hull[b] & shadow[a]) or np.any(hull[a] & shadow[b]))
                          and gap(hull[a], hull[b]) <= reach)
            if joined:
                parent[find(b)] = find(a)
    lut = np.zeros(max(ids) + 1, np.int32)
    for i in ids:
        lut[i] = find(i)
    return lut[parts]


def _reference_components(world, mask, max_distance):
    """``objects._components`` as of c565bed: the 3D steps' squares summed by NumPy along the rows."""
    h, w = mask.shape
    labels = np.zeros((h, w), dtype=np.int32)
    box = bounding_box(mask)
    if box is None:
        return labels
    x0, y0, x1, y1 = box
    m, p = mask[y0:y1, x0:x1], world[y0:y1, x0:x1].astype(np.float32, copy=False)
    hh, ww = m.shape
    n = int(m.sum())
    index = np.full((hh, ww), -1, dtype=np.int64)
    index[m] = np.arange(n)
    rows, cols = [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1), (0, 2), (2, 0), (2, 2), (2, -2)):
        a = (slice(0, hh - dy), slice(max(0, -dx), ww - max(0, dx)))
        b = (slice(dy, hh), slice(max(0, dx), ww - max(0, -dx)))
        diff = p[a] - p[b]
        with np.errstate(invalid="ignore"):
            close = m[a] & m[b] & ((diff * diff).sum(axis=-1) < max_distance * max_distance)
        rows.append(index[a][close])
        cols.append(index[b][close])
    r, c = np.concatenate(rows), np.concatenate(cols)
    _, comp = connected_components(coo_matrix((np.ones(len(r), np.int8), (r, c)), shape=(n, n)), directed=False)
    labels[y0:y1, x0:x1][m] = comp + 1
    return labels


def _reference_holes_filled(mask, cloud, reach):
    """``objects._holes_filled`` as of c565bed: over the whole frame."""
    hole = objects._filled(mask) & ~mask & cloud.valid
    if not hole.any():
        return mask
    with np.errstate(invalid="ignore"):
        hole &= cloud.ranges <= float(np.max(cloud.ranges[mask])) + reach
    return mask | hole


@pytest.fixture(scope="module")
def other_tables():
    """Frames of seeds 1-3's messy tables (other layouts, other tops), with their tables."""
    out = []
    for seed in (1, 2, 3):
        frame = Frame.of(World(generate.mess(generate.tidy(seed, n_objects=7), seed), seed=seed + 1)
                         .camera.capture())
        out.append((frame, detect_table(frame.cloud)))
    return out


def test_extraction_is_the_reference(messy, other_tables, monkeypatch):
    # footprints within boxes, components by coordinates, holes within the mask's box, sizes by
    # bincount, colour masks and boxes from the TOF box: the objects of the code they replaced
    frames = [(messy.frame, messy.table)] + other_tables
    # shadow_share 1.0: every pair of parts reaches the shadow test
    for params in (Extraction(), Extraction(shadow_share=1.0), Extraction(shadow_merge=False)):
        got = [extract_objects(f.cloud, t, f.registration, params, f.nir) for f, t in frames]
        with monkeypatch.context() as m:
            m.setattr(objects, "_footprints", _reference_footprints)
            m.setattr(objects, "_components", _reference_components)
            m.setattr(objects, "_holes_filled", _reference_holes_filled)
            m.setattr(objects, "_describe", _reference_describe)
            want = [extract_objects(f.cloud, t, f.registration, params, f.nir) for f, t in frames]
        for g, w in zip(got, want):
            assert len(g) == len(w) >= 5
            for a, b in zip(g, w):
                for name in TableObject.__dataclass_fields__:
                    x, y = getattr(a, name), getattr(b, name)
                    assert type(x) is type(y), name
                    if isinstance(x, np.ndarray):
                        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), name
                    else:
                        assert x == y, name


_describe = objects._describe


def _reference_describe(cloud, table, mask, height, registration, p):
    """``objects._describe`` with the colour mask and box from the whole frames (as of c565bed)."""
    obj = _describe(cloud, table, mask, height, None, p)
    if registration is not None:
        obj.color_mask = registration.color_mask(mask, p.color_margin)
        obj.color_box = bounding_box(obj.color_mask)
    return obj


def test_colour_region_is_the_whole_images(messy):
    reg = messy.frame.registration
    for o in messy.objects:
        mask, box = reg.color_region(o.tof_mask, 1, o.tof_box)
        assert np.array_equal(mask, reg.color_mask(o.tof_mask, 1)) and box == bounding_box(mask)
        rows, cols = reg.pixels(o.tof_mask, o.tof_box)
        want = reg.pixels(o.tof_mask)
        assert np.array_equal(rows, want[0]) and np.array_equal(cols, want[1])
    mask, box = reg.color_region(np.zeros(reg.visible.shape, bool))
    assert box is None and not mask.any()


@pytest.mark.parametrize("sift", [DenseSIFT(), DenseSIFT(step=3, bin_size=4, min_contrast=0.0)])
def test_dense_sift_is_the_reference(messy, sift):
    ex = FeatureExtractor(FeatureConfig(sift=sift), None)
    image = ex.balance(messy.frame.color)
    gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    assert np.array_equal(ex.gray(image), gray)
    total = 0
    for o in messy.objects:
        want = _reference_dense_sift(sift, gray, o.color_mask)
        assert np.array_equal(sift.compute(gray, o.color_mask, o.color_box), want)
        assert np.array_equal(ex.descriptors(image, o.color_mask), want)
        total += len(want)
    assert total > 500
    edge = np.zeros(gray.shape, bool)
    edge[:9, -7:] = True                                # a corner: the crop meets the image border
    assert np.array_equal(sift.compute(gray, edge), _reference_dense_sift(sift, gray, edge))


# -- debris ---------------------------------------------------------------------------


def test_finite_rows():
    rng = np.random.default_rng(0)
    for shape in ((1000, 2), (40, 30, 3), (7, 4)):
        a = rng.normal(size=shape)
        a[rng.uniform(size=shape) < 0.1] = np.nan
        a[rng.uniform(size=shape) < 0.05] = np.inf
        assert np.array_equal(debris._finite(a), np.isfinite(a).all(axis=-1))


def test_take_is_boolean_indexing():
    rng = np.random.default_rng(5)
    for shape, dims in (((240, 320), 2), ((240, 320, 2), 2), ((240, 320, 3), 2), ((1000, 3), 1), ((50,), 1)):
        a = rng.normal(size=shape)
        mask = rng.uniform(size=shape[:dims]) < 0.3
        assert np.array_equal(debris._take(a, mask), a[mask])
    assert debris._take(np.zeros((4, 5, 3), np.uint8), np.zeros((4, 5), bool)).shape == (0, 3)


def test_inside_top_is_the_reference(messy):
    grid, scored, _ = _scored_features(messy)
    want = np.zeros(grid.shape, bool)
    sel = scored & np.isfinite(grid.xy).all(axis=-1)
    want[sel] = messy.table.contains(grid.xy[sel], -0.01)
    assert np.array_equal(debris._inside_top(grid, scored, messy.table, 0.01), want) and want.any()


def _scored_features(messy):
    p = messy.model.params
    f = messy.frame
    grid = debris_grid(f.cloud, messy.table, f.registration, p, messy.objects)
    scored = grid.region | grid.near_object
    return grid, scored, replace(grid, region=scored)


def test_gmm_log_likelihood_is_scikit_learns(messy):
    f = messy.frame
    m = messy.model
    _, _, grid = _scored_features(messy)
    values = table_features(grid, f.cloud, messy.table, f.color, f.nir, f.integration_time, m.params).values
    z = (values.astype(np.float64) - m.mean) / m.scale
    full = np.isfinite(z).all(axis=1)
    assert full.sum() > 10000 and (~full).sum() > 0
    assert np.array_equal(debris._log_likelihood(m.gmm, z[full]), m.gmm.score_samples(z[full]))
    colour = z[~full][:, :2]
    assert np.array_equal(debris._log_likelihood(m._marginal, colour), m._marginal.score_samples(colour))
    # Far outliers (every component's exp underflows but the top one's), ties, other sizes.
    rng = np.random.default_rng(1)
    wild = np.vstack([rng.normal(size=(5000, 3)) * 40, np.zeros((3, 3)), rng.normal(size=(1, 3))])
    assert np.array_equal(debris._log_likelihood(m.gmm, wild), m.gmm.score_samples(wild))
    other = GaussianMixture(3, covariance_type="full", random_state=0).fit(rng.normal(size=(500, 2)))
    pts = rng.normal(size=(777, 2)) * 3
    assert np.array_equal(debris._log_likelihood(other, pts), other.score_samples(pts))
    # And so the scores the detector works on.
    want = np.full(len(values), np.nan)
    want[full] = m.gmm.score_samples(z[full])
    assert np.array_equal(m.score(values), want, equal_nan=True)


@pytest.mark.parametrize("hue", ["circular", "linear"])
def test_table_features_take_chroma_at_the_scored_pixels(messy, hue):
    f = messy.frame
    p = debris.TableModelParams(hue=hue)
    _, scored, grid = _scored_features(messy)
    got = table_features(grid, f.cloud, messy.table, f.color, f.nir, f.integration_time, p).values
    small = cv2.resize(f.color, (grid.shape[1], grid.shape[0]), interpolation=cv2.INTER_AREA)
    hsv = cv2.cvtColor(small, cv2.COLOR_RGB2HSV)
    image = np.ascontiguousarray(hsv[..., :2]).astype(np.float32) if hue == "linear" else debris._chroma(hsv)
    assert np.array_equal(got[:, 0], image[..., 0][scored]) and np.array_equal(got[:, 1], image[..., 1][scored])
    angle = plane_incidence(f.cloud.world, f.cloud.origin, messy.table.plane.normal)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_rho = np.log(reflectance(f.nir, f.cloud.ranges, angle, f.integration_time)).astype(np.float32)
    ok = np.isfinite(log_rho)
    rho = debris._sample(np.where(ok, log_rho, 0).astype(np.float32), grid.tof_uv, cv2.INTER_NEAREST)
    rho = np.where(debris._sample(ok.astype(np.float32), grid.tof_uv, cv2.INTER_NEAREST) > 0.5, rho, np.nan)
    assert np.array_equal(got[:, 2], rho[scored].astype(np.float32), equal_nan=True)
    # Every hue and saturation, whole and in pieces of odd lengths: the same chroma anywhere.
    h, s = np.meshgrid(np.arange(180), np.arange(256), indexing="ij")
    every = np.stack([h, s, np.full_like(h, 128)], axis=-1).astype(np.uint8)
    whole = debris._chroma(every).reshape(-1, 2)
    flat = every.reshape(-1, 3)
    for start, stop in ((0, len(flat)), (3, 1000), (17, 20), (5001, 46079)):
        assert np.array_equal(debris._chroma(flat[start:stop]), whole[start:stop])


def _reference_regions(grid, labels, score_img):
    out = []
    for lab in np.unique(labels[labels > 0]):
        mask = labels == lab
        xy = grid.xy[mask]
        xy = xy[np.isfinite(xy).all(axis=1)]
        tuv = grid.tof_uv[mask]
        tuv = tuv[(tuv >= 0).all(axis=1)]
        tof_box = None if len(tuv) == 0 else (int(tuv[:, 0].min()), int(tuv[:, 1].min()),
                                              int(tuv[:, 0].max()) + 1, int(tuv[:, 1].max()) + 1)
        out.append((TableModel._color_box(grid, mask), tof_box,
                    (float(xy[:, 0].min()), float(xy[:, 1].min()), float(xy[:, 0].max()), float(xy[:, 1].max())),
                    xy.mean(axis=0), float(np.nansum(grid.area[mask])), int(mask.sum()),
                    float(np.nanmean(score_img[mask])), mask))
    out.sort(key=lambda r: r[6])
    return out


def test_debris_regions_are_read_as_from_the_whole_grid(messy):
    grid, scored, _ = _scored_features(messy)
    rng = np.random.default_rng(2)
    seeds = np.zeros(grid.shape, np.uint8)
    on = np.flatnonzero(scored)
    seeds.ravel()[rng.choice(on, 12, replace=False)] = 1
    blobs = cv2.dilate(seeds, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9)))
    _, labels = cv2.connectedComponents(blobs)
    labels = np.where(labels > 0, 3 * labels + 1, 0)   # gaps in the numbering, as merges leave
    score_img = rng.normal(size=grid.shape)
    score_img[rng.uniform(size=grid.shape) < 0.2] = np.nan
    got = messy.model._regions(grid, labels, score_img)
    want = _reference_regions(grid, labels, score_img)
    assert len(got) == len(want) >= 5
    for r, w in zip(got, want):
        assert (r.color_box, r.tof_box, r.table_box) == w[:3]
        assert np.array_equal(r.centre, w[3]) and (r.area, r.pixels, r.score) == w[4:7]
        assert np.array_equal(r.mask, w[7])


def _reference_plane_maps(intr, color_pose, table, cloud, scale, gh, gw, step=8):
    cu = np.arange(0, gw + step, step, dtype=np.float64)
    cv = np.arange(0, gh + step, step, dtype=np.float64)
    u, v = np.meshgrid(cu, cv)
    rays = intr.rays((u + 0.5) * scale - 0.5, (v + 0.5) * scale - 0.5)
    d = rays @ color_pose[:3, :3].T
    o = color_pose[:3, 3]
    n = table.plane.normal
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (table.plane.offset - n @ o) / (d @ n)
    hit = np.where((t > 0)[..., None], o + d * t[..., None], np.nan)
    xy = table.to_table(hit)[..., :2]
    tof_xy, _ = project(transform(np.linalg.inv(cloud.pose), hit), cloud.intrinsics)
    dx = np.gradient(xy, axis=1) / step
    dy = np.gradient(xy, axis=0) / step
    area = np.abs(dx[..., 0] * dy[..., 1] - dx[..., 1] * dy[..., 0])

    def up(a):
        jx = np.arange(gw, dtype=np.float32) / step
        jy = np.arange(gh, dtype=np.float32) / step
        mx, my = np.meshgrid(jx, jy)
        return cv2.remap(a.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    return (np.stack([up(xy[..., 0]), up(xy[..., 1])], -1), np.stack([up(tof_xy[..., 0]), up(tof_xy[..., 1])], -1),
            up(area))


def test_plane_maps_are_the_reference(messy):
    f = messy.frame
    r = f.registration
    args = (r.intrinsics, r.color_pose, messy.table, f.cloud, 2, r.intrinsics.height // 2, r.intrinsics.width // 2)
    for got, want in zip(debris._plane_maps(*args), _reference_plane_maps(*args)):
        assert np.array_equal(got, want, equal_nan=True)


# -- shape, material, cloud --------------------------------------------------------------


def _reference_shape_distribution(points, bins=80, scale="metric", value_range=0.5, pairs=6000, seed=0):
    points = np.asarray(points, dtype=np.float64)
    n = len(points)
    if n < 2:
        return np.zeros(bins, np.float32)
    if n * (n - 1) // 2 <= pairs:
        i, j = np.triu_indices(n, k=1)
    else:
        rng = np.random.default_rng(seed)
        i = rng.integers(0, n, pairs)
        j = (i + rng.integers(1, n, pairs)) % n
    d = np.linalg.norm(points[i] - points[j], axis=1)
    if scale == "mean":
        d = d / max(d.mean(), 1e-9)
    hist, _ = np.histogram(np.minimum(d, value_range * (1 - 1e-9)), bins=bins, range=(0.0, value_range))
    total = float(hist.sum())
    return (hist / total).astype(np.float32) if total > 0 else hist.astype(np.float32)


def test_shape_distribution_is_the_reference(messy):
    clouds = [o.points for o in messy.objects] + [o.points[:40] for o in messy.objects[:3]]
    rng = np.random.default_rng(4)
    for points in clouds:
        i, j = rng.integers(0, len(points), (2, 6000))
        assert np.array_equal(_distances(points, i, j), np.linalg.norm(points[i] - points[j], axis=1))
    for points in clouds:
        for scale, value_range in (("metric", 0.5), ("mean", 3.0)):
            assert np.array_equal(shape_distribution(points, scale=scale, value_range=value_range),
                                  _reference_shape_distribution(points, scale=scale, value_range=value_range))


def _reference_pixel_features(cloud, nir, integration_time, mask, f):
    rho = reflectance(nir, cloud.ranges, cloud.incidence, integration_time, f.camera_constant, f.max_incidence)
    sel = mask & cloud.valid & np.isfinite(rho)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_rho = np.log(rho)
    cols = [log_rho[sel]]
    if f.contrast:
        cols.append(_local_spread(log_rho, sel, f.contrast_window)[sel])
    return PixelSamples(np.stack(cols, axis=1).astype(np.float32), cloud.ranges[sel].astype(np.float32),
                        cloud.incidence[sel].astype(np.float32))


@pytest.mark.parametrize("features", [MaterialFeatures(), MaterialFeatures(contrast=False)])
def test_material_pixel_features_from_the_masks_box(messy, features):
    f = messy.frame
    corner = np.zeros(f.cloud.shape, bool)
    corner[-6:, :5] = True                              # on the image's edge
    masks = [o.tof_mask for o in messy.objects] + [corner, np.zeros(f.cloud.shape, bool), f.cloud.valid]
    for mask in masks:
        got = pixel_features(f.cloud, f.nir, f.integration_time, mask, features)
        want = _reference_pixel_features(f.cloud, f.nir, f.integration_time, mask, features)
        for a, b in ((got.values, want.values), (got.distance, want.distance), (got.angle, want.angle)):
            assert a.dtype == b.dtype and np.array_equal(a, b)


def _reference_normals(world, valid, depth, radius, smoothing, max_jump):
    h, w = valid.shape
    smooth = cloud_module._box_mean(world, valid, smoothing)
    r = radius
    out = np.full((h, w, 3), np.nan, dtype=np.float32)
    du = smooth[r:-r, 2 * r:] - smooth[r:-r, :-2 * r]
    dv = smooth[2 * r:, r:-r] - smooth[:-2 * r, r:-r]
    zc = depth[r:-r, r:-r]
    with np.errstate(invalid="ignore", divide="ignore"):
        bend_u = np.abs(zc / depth[r:-r, 2 * r:] + zc / depth[r:-r, :-2 * r] - 2.0)
        bend_v = np.abs(zc / depth[2 * r:, r:-r] + zc / depth[:-2 * r, r:-r] - 2.0)
        n = np.cross(du, dv)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        ok = (valid[r:-r, r:-r] & (bend_u < max_jump) & (bend_v < max_jump) & np.isfinite(n).all(axis=-1))
    out[r:-r, r:-r] = np.where(ok[..., None], n, np.nan)
    return out


def test_cloud_norms_are_numpys(messy):
    c = messy.frame.cloud
    assert np.array_equal(c.ranges, np.linalg.norm(c.camera, axis=-1), equal_nan=True)
    assert c.ranges.dtype == np.float32
    depth = c.camera[..., 2]
    assert np.array_equal(cloud_module._normals(c.world, c.valid, depth, 2, 5, 0.03),
                          _reference_normals(c.world, c.valid, depth, 2, 5, 0.03), equal_nan=True)
    rng = np.random.default_rng(3)
    for dtype in (np.float32, np.float64):
        v = (rng.normal(size=(301, 7, 3)) * rng.uniform(0, 1e3, size=(301, 7, 3))).astype(dtype)
        v[rng.uniform(size=v.shape) < 0.05] = np.nan
        assert np.array_equal(cloud_module._norm(v), np.linalg.norm(v, axis=-1), equal_nan=True)
