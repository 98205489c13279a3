"""Object extraction: clusters of points standing on the table.

Which points stand on the table is decided on their height above the
plane, by hysteresis, as edges are in Canny's detector: clusters are
*seeded* where the local median height (``height_smoothing`` pixels)
exceeds ``min_height`` (at ``min_seeds`` pixels at least) and take in the points whose local median exceeds
``grow_height`` that touch them (image neighbours closer than
``cluster_distance`` in 3D). The median keeps single noisy pixels from
seeding or bridging anything (raw heights would: a bare table's noise puts
a few per cent of its pixels above 2 mm, enough to join two objects), and
unlike a mean it does not smear an object's height onto the table pixels
beside its silhouette; the growth takes in the low edges of flat things. The defaults separate the
flattest rubbish (a 4 mm scrap of denim) from the highest debris (2.5 mm
crumbs, which the debris stage handles) above the depth noise of a
median-filtered TOF image (local 3x3 statistics of a bare simulated table
stay below ~3 mm). Given the NIR amplitude, the thresholds also rise with
each pixel's depth noise (:func:`depth_noise`): a dark walnut top returns a
fifth of a white top's light and is three times noisier, and there only
things taller than the noise can be told from the table.

The kept points form image components (neighbours closer than
``cluster_distance`` in 3D), and components of at least ``min_points``
pixels are merged into objects in **plan view**, on the table plane
(rasterised at ``footprint_cell``): two parts are one object when their
convex hulls, grown by ``footprint_link`` cells, overlap, or when a part
at most ``shadow_share`` the size of another, and as tall as it (within
``shadow_tolerance``), lies in the other's *shadow* (the table area hidden
behind it from the camera), no farther from it than ``shadow_reach`` times
the wider one's width across the line of sight. The shadow rule joins a cup's near wall to the
far inner wall seen over its rim, and a plate's near rim to its far rim and
floor: the image splits them at a depth step (and at the rim's sides, seen
edge-on, the TOF returns nothing), and their visible hulls can be
centimetres apart, yet the far part lies where the near part hides the
table, and both end at the rim's height; and the gap between the two is
well under the rim's diameter (the parts meet at the rim's sides). Its
price: a much smaller object of the same height, mostly hidden right behind
another and less than half the other's width behind it, joins it. Without
the reach a can 27 cm behind a tall cup of its height joined it in three of
four views of a tidy table (and the robot learned one red box between the
two); ``benchmarks/extraction.py`` chose 0.5: over 256 views of the
cleaning scenes it leaves 4 of 48 merged sightings and splits nothing more
(0.3 starts splitting cups).
Specks below ``min_points`` take
no part (they would chain neighbours together). ``clustering="image"``
keeps the image components as they are (PCL's organised segmentation).
Holes enclosed by an object's pixels are filled.

Each object carries its 3D points, its TOF pixels, its pixels in the
colour image (through :class:`~perception.registration.Registration`) and
bounding boxes in both images, plus its footprint on the table: centre,
size, how round it is, and its heading with the symmetry the heading is
known modulo (:mod:`perception.heading`: a can has none, a mug's comes
from its handle).

Surprises: the footprint's size is that of the *visible* points, the
TOF's mixed pixels at the silhouette included, so it may be a centimetre
or more too big; its centre and heading come from the object's top only
(:func:`_top_points`), which sits over its axis. Where a nearer object
hides part of a farther one in the colour image, the nearer one keeps the
pixels: colour masks are carved in order of range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from perception.camera import bounding_box
from perception.heading import BOX_TOP, HandleSearch, heading
from perception.cloud import Cloud
from perception.registration import Registration
from perception.table import Table


@dataclass
class TableObject:
    """One object standing on the table."""

    points: np.ndarray              # (n, 3) world frame
    tof_mask: np.ndarray            # (h, w) bool
    tof_box: tuple[int, int, int, int]      # x0, y0, x1, y1 (exclusive) in the TOF image
    color_mask: np.ndarray | None   # (H, W) bool, None without a registration
    color_box: tuple[int, int, int, int] | None
    position: np.ndarray            # (x, y) centre of the visible footprint, table frame
    yaw: float                      # heading (perception.heading), table frame
    size: tuple[float, float, float]  # footprint length, width and height (m)
    roundness: float                # footprint area / its min-area rectangle (pi/4 = disc, 1 = box)
    range: float                    # median distance from the camera (m)
    yaw_period: float               # the yaw matters modulo this (0 = not at all: a can, a dish)
    meta: dict = field(default_factory=dict)
    box_yaw: float = 0.0            # its yaw should it be a box, whatever its period (perception.heading)
    sight: float = 0.0              # table-frame direction from the camera to it (rad): a round top's
                                    # rectangle lines up with it, a box's with the box
    top_fill: float = 1.0           # the share of the top's rectangle its points fill (perception.heading)
    handle_hint: float | None = None  # table-frame direction of what may be a handle (perception.heading)

    @property
    def centroid(self) -> np.ndarray:
        return self.points.mean(axis=0)


@dataclass
class Extraction:
    """Parameters of :func:`extract_objects`."""

    min_height: float = 0.0035      # clusters start where the local median height exceeds this (m)
    grow_height: float = 0.0025     # and take in touching points down to this local median (m)
    height_smoothing: int = 3       # window (pixels) of the local median height
    max_height: float = 0.45
    edge_margin: float = 0.03       # how far beyond the visible top a point may stand (m)
    clustering: str = "footprint"   # "footprint" (on the table plane) or "image" (grid neighbours)
    footprint_cell: float = 0.005   # footprint grid cell (m)
    footprint_link: int = 1         # cells a footprint's hull is grown by before overlap tests
    shadow_merge: bool = True       # join a small part lying in another's shadow, as tall as it
    shadow_tolerance: float = 0.005  # what "as tall" means for shadow_merge (m)
    shadow_share: float = 0.5       # what "small" means: at most this share of the other's pixels
    shadow_reach: float = 0.5       # how far apart the two may be, in the wider one's widths across the view
    shadow_top: float = 95.0        # percentile of a part's heights that is its top, for "as tall"
    cluster_distance: float = 0.015  # neighbours closer than this touch (m)
    min_points: int = 12
    min_seeds: int = 4              # seed pixels a part needs (table noise seeds alone)
    seed_sigmas: float = 2.0        # with NIR: seed threshold at least this many noise sigmas
    grow_sigmas: float = 1.5        # with NIR: growth threshold at least this many noise sigmas
    fill_holes: bool = True         # a plate's floor, ringed by its rim, is part of it
    color_margin: int = 1           # colour-mask erosion (pixels)
    top_band: tuple[float, float] = (0.008, 0.15)  # the top, for the centre and yaw: m or share of the height
    handle: HandleSearch = field(default_factory=HandleSearch)   # a round top's heading from its handle
    box_top: float | None = BOX_TOP  # a nearly square footprint with a top this boxy is a square box's


def extract_objects(cloud: Cloud, table: Table, registration: Registration | None = None,
                    params: Extraction | None = None, nir: np.ndarray | None = None) -> list[TableObject]:
    """Objects standing on ``table``, nearest first.

    With the ``nir`` amplitude image the height thresholds follow each pixel's
    depth noise (see :func:`depth_noise`); without it they are fixed.
    """
    p = params or Extraction()
    height = table.plane.distance(cloud.world.astype(np.float64))
    local = _local_median(height, cloud.valid, p.height_smoothing)
    seed_at, grow_at = p.min_height, min(p.grow_height, p.min_height)
    if nir is not None:
        sigma = depth_noise(height, nir, table.mask)
        seed_at = np.maximum(seed_at, p.seed_sigmas * sigma)
        grow_at = np.maximum(grow_at, p.grow_sigmas * sigma)
    with np.errstate(invalid="ignore"):
        candidate = cloud.valid & (local > grow_at) & (height < p.max_height)
        seeds = candidate & (local > seed_at)
    if candidate.any():
        xy = table.to_table(cloud.world[candidate].astype(np.float64))[:, :2]
        candidate[candidate] = table.contains(xy, p.edge_margin)
    # Hysteresis: low points count only where they touch (in the image, in 3D) high ones.
    grown = _components(cloud.world, candidate, p.cluster_distance)
    seed_count = np.bincount(grown[candidate & seeds], minlength=int(grown.max()) + 1)
    seeded = np.flatnonzero(seed_count >= p.min_seeds)
    sizes = np.bincount(grown.ravel())
    # Only parts big enough to be objects on their own may join in plan view: specks
    # (noise, debris grains) between two objects would otherwise chain them together.
    keep = seeded[(seeded > 0) & (sizes[seeded] >= p.min_points)]
    candidate &= np.isin(grown, keep)
    parts = np.where(candidate, grown, 0)
    if p.clustering == "footprint":
        camera = table.to_table(cloud.origin[None])[0]
        labels = _footprints(table.to_table(cloud.world.astype(np.float64)), parts, camera,
                             p.footprint_cell, p.footprint_link, p.shadow_tolerance,
                             p.shadow_merge, p.shadow_share, p.shadow_reach, p.shadow_top)
    elif p.clustering == "image":
        labels = parts
    else:
        raise ValueError(f"clustering must be 'footprint' or 'image', not {p.clustering!r}")
    objects = []
    sizes = np.bincount(labels.ravel())
    for lab in np.unique(labels[labels > 0]):
        if sizes[lab] < p.min_points:
            continue
        mask = labels == lab
        if p.fill_holes:
            mask = _holes_filled(mask, cloud, p.cluster_distance)
        objects.append(_describe(cloud, table, mask, height, registration, p))
    objects.sort(key=lambda o: o.range)
    if registration is not None:
        taken = np.zeros((registration.intrinsics.height, registration.intrinsics.width), bool)
        for obj in objects:                 # nearer objects hide farther ones: within each one's box
            if obj.color_box is None:
                continue
            x0, y0, x1, y1 = obj.color_box
            mine, others = obj.color_mask[y0:y1, x0:x1], taken[y0:y1, x0:x1]
            mine &= ~others
            others |= mine
            box = _box(mine)
            obj.color_box = None if box is None else (x0 + box[0], y0 + box[1], x0 + box[2], y0 + box[3])
    return objects


def _footprints(local: np.ndarray, parts: np.ndarray, camera: np.ndarray, cell: float,
                link: int, height_tolerance: float, use_shadows: bool,
                shadow_share: float, shadow_reach: float, top_percentile: float = 100.0) -> np.ndarray:
    """Merge image components (``parts``, 0 = none) that are one thing in plan view.

    ``local`` holds every pixel's table-frame point, ``camera`` the camera
    centre in the table frame. Two parts merge when the hull of one (grown by
    ``link`` cells of ``cell`` metres) overlaps the other's hull, or, being
    much smaller (``shadow_share``) and as tall, its *shadow* (the table area
    hidden behind it from the camera), the two no farther apart than
    ``shadow_reach`` times the wider one's width across the line of sight: what is seen
    of a cup's far inner wall over its rim lies in the shadow of its near
    side, less than a diameter behind it. A part's top is the
    ``top_percentile`` of its heights: the TOF's mixed pixels between a jar's
    rim and a taller can behind it float above the jar's top, and made the
    two as tall.
    """
    ids = [int(i) for i in np.unique(parts[parts > 0])]
    if len(ids) <= 1:
        return parts.copy()
    pts = _part_points(local, parts, ids)
    cam = np.asarray(camera, dtype=np.float64)
    shade = {}
    for i in ids:
        p = pts[i]
        # Where the ray from the camera through each point reaches the table (z = 0).
        scale = cam[2] / np.maximum(cam[2] - p[:, 2], 1e-6)
        hits = cam[:2] + (p[:, :2] - cam[:2]) * scale[:, None]
        shade[i] = np.vstack([p[:, :2], hits])
    origin, size = _grid(shade.values(), cell, link)
    if size[0] * size[1] > 4_000_000:      # a shadow reaching the horizon: ignore shadows
        shade = {i: pts[i][:, :2] for i in ids}
        origin, size = _grid(shade.values(), cell, link)
    hull = {i: _Cells.of_hull(np.floor((pts[i][:, :2] - origin) / cell).astype(np.int32), link) for i in ids}
    shadow = {i: _Cells.of_hull(np.floor((shade[i] - origin) / cell).astype(np.int32)) for i in ids}
    tops: dict[int, float] = {}

    def top(i):                 # a percentile is dear, and pairs far apart never ask
        if i not in tops:
            tops[i] = float(np.percentile(pts[i][:, 2], top_percentile))
        return tops[i]

    parent = {i: i for i in ids}

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in _meeting_pairs(ids, hull, shadow if use_shadows else hull):
        joined = hull[a].overlaps(hull[b])
        small, large = sorted((len(pts[a]), len(pts[b])))
        if not joined and use_shadows and small <= shadow_share * large:
            joined = ((hull[b].overlaps(shadow[a]) or hull[a].overlaps(shadow[b]))
                      and abs(top(b) - top(a)) <= height_tolerance
                      and hull[a].gap(hull[b], size) <= shadow_reach * max(
                          _width(pts[a], cam), _width(pts[b], cam)) / cell)
        if joined:
            parent[find(b)] = find(a)
    lut = np.zeros(max(ids) + 1, np.int32)
    for i in ids:
        lut[i] = find(i)
    return lut[parts]


def _meeting_pairs(ids: list[int], hull: dict, shadow: dict) -> list[tuple[int, int]]:
    """The pairs (a < b, in the order of two nested loops) whose hulls' boxes meet, or one's hull box
    the other's shadow box: the only pairs that can join, found for all at once. The joins, and so
    the labels they leave, are those of testing every pair."""
    hulls, shadows = (np.array([r[i].box for i in ids]) for r in (hull, shadow))
    near = _meet(hulls, hulls) | _meet(hulls, shadows)
    return [(ids[i], ids[j]) for i, j in zip(*np.nonzero(np.triu(near | near.T, 1)))]


def _meet(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Whether box ``p[i]`` meets box ``q[j]`` (boxes x0, y0, x1, y1, exclusive), for every i, j."""
    return ((p[:, None, 0] < q[None, :, 2]) & (q[None, :, 0] < p[:, None, 2])
            & (p[:, None, 1] < q[None, :, 3]) & (q[None, :, 1] < p[:, None, 3]))


def _grid(xy, cell: float, link: int) -> tuple[np.ndarray, np.ndarray]:
    """The plan-view grid's origin (m) and size (cells) over arrays of points, ``link`` + 1 cells to spare."""
    lo, hi = _extent(xy)
    origin = lo - (link + 1) * cell
    return origin, np.ceil((hi - origin) / cell).astype(int) + link + 2


def _extent(xy) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest x and y over arrays of points (n, 2), a column at a time: NumPy reduces
    rows of two slowly."""
    cols = [(c[:, 0], c[:, 1]) for c in xy]
    lo = np.array([min(float(c[j].min()) for c in cols) for j in (0, 1)])
    hi = np.array([max(float(c[j].max()) for c in cols) for j in (0, 1)])
    return lo, hi


def _part_points(local: np.ndarray, parts: np.ndarray, ids: list[int]) -> dict[int, np.ndarray]:
    """``{i: local[parts == i]}``, from one stable sort of the labelled pixels instead of a pass of
    the whole grid per part: each part's points in the same (row-major) order."""
    flat = np.flatnonzero(parts)
    order = flat[np.argsort(parts.ravel()[flat], kind="stable")]
    counts = np.bincount(parts.ravel()[flat])[ids]
    return dict(zip(ids, np.split(local.reshape(-1, 3)[order], np.cumsum(counts)[:-1])))


@dataclass
class _Cells:
    """A plan-view raster of one part (a filled convex hull), stored within its own box.

    The rasters share one grid (integer cell coordinates); each keeps only
    the cells around its hull, ``x0, y0`` being where they start: a frame's
    thirty-odd parts each over the whole table's grid cost more to fill,
    grow and compare than all the tests on them.
    """

    cells: np.ndarray       # uint8
    x0: int
    y0: int

    @classmethod
    def of_hull(cls, ij: np.ndarray, grow: int = 0) -> "_Cells":
        """The convex hull of integer cells ``ij`` (n, 2: x, y), dilated by a disc of radius ``grow``."""
        hull = cv2.convexHull(ij)[:, 0]          # its corners hold the extremes: a shorter scan
        lo = hull.min(axis=0) - grow
        hi = hull.max(axis=0) + grow + 1
        cells = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
        cv2.fillConvexPoly(cells, hull - lo, 1)
        if grow > 0:
            disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1))
            cells = cv2.dilate(cells, disc)
        return cls(cells, int(lo[0]), int(lo[1]))

    @property
    def x1(self) -> int:
        return self.x0 + self.cells.shape[1]

    @property
    def y1(self) -> int:
        return self.y0 + self.cells.shape[0]

    @property
    def box(self) -> tuple[int, int, int, int]:
        return self.x0, self.y0, self.x1, self.y1

    def window(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        """The cells of the grid's window [x0, x1) x [y0, y1) (zeros outside this raster)."""
        out = np.zeros((y1 - y0, x1 - x0), np.uint8)
        ax0, ay0, ax1, ay1 = max(x0, self.x0), max(y0, self.y0), min(x1, self.x1), min(y1, self.y1)
        if ax0 < ax1 and ay0 < ay1:
            out[ay0 - y0:ay1 - y0, ax0 - x0:ax1 - x0] = \
                self.cells[ay0 - self.y0:ay1 - self.y0, ax0 - self.x0:ax1 - self.x0]
        return out

    def overlaps(self, other: "_Cells") -> bool:
        """Do the two share a cell? Compared only where their boxes meet."""
        x0, y0 = max(self.x0, other.x0), max(self.y0, other.y0)
        x1, y1 = min(self.x1, other.x1), min(self.y1, other.y1)
        return x0 < x1 and y0 < y1 and bool(np.any(
            self.cells[y0 - self.y0:y1 - self.y0, x0 - self.x0:x1 - self.x0]
            & other.cells[y0 - other.y0:y1 - other.y0, x0 - other.x0:x1 - other.x0]))

    def gap(self, other: "_Cells", size: tuple[int, int]) -> float:
        """Cells from ``other``'s nearest cell to this raster (0 where they touch), over the whole
        grid of ``size`` (width, height): OpenCV's chamfer distances are sums of floats, and a smaller
        window can sum a path in another order (7.64 became 7.6400003)."""
        mine, theirs = self.window(0, 0, *size), other.window(0, 0, *size)
        outside = cv2.distanceTransform((mine == 0).astype(np.uint8), cv2.DIST_L2, 3)
        return float(outside[theirs > 0].min())


def _width(points: np.ndarray, camera: np.ndarray) -> float:
    """Plan-view extent of ``points`` across the line of sight from ``camera`` to their centre."""
    xy = points[:, :2]
    sight = xy.mean(axis=0) - camera[:2]
    across = np.array([-sight[1], sight[0]]) / max(float(np.hypot(*sight)), 1e-9)
    d = xy @ across
    return float(d.max() - d.min())


def _components(world: np.ndarray, mask: np.ndarray, max_distance: float) -> np.ndarray:
    """Connected components of ``mask`` on the image grid, cut where 3D steps exceed ``max_distance``.

    Neighbours are one and two pixels away: the second ring bridges the
    one-pixel seams of invalid (grazing) pixels along a rim seen edge-on.
    """
    h, w = mask.shape
    labels = np.zeros((h, w), dtype=np.int32)
    box = bounding_box(mask)
    if box is None:
        return labels
    x0, y0, x1, y1 = box
    m = mask[y0:y1, x0:x1]
    p = world[y0:y1, x0:x1].astype(np.float32, copy=False)
    hh, ww = m.shape
    n = int(m.sum())
    index = np.full((hh, ww), -1, dtype=np.int64)
    index[m] = np.arange(n)
    limit = max_distance * max_distance
    rows, cols = [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1), (0, 2), (2, 0), (2, 2), (2, -2)):
        a = (slice(0, hh - dy), slice(max(0, -dx), ww - max(0, dx)))
        b = (slice(dy, hh), slice(max(0, dx), ww - max(0, -dx)))
        with np.errstate(invalid="ignore"):
            close = m[a] & m[b] & (_squared_step(p[a], p[b]) < limit)
        rows.append(index[a][close])
        cols.append(index[b][close])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), dtype=np.int8), (r, c)), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    labels[y0:y1, x0:x1][m] = comp + 1
    return labels


def _squared_step(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``((p - q) ** 2).sum(axis=-1)`` over (..., 3) grids, a coordinate at a time: the same squares
    summed in the same order, but NumPy reduces rows of three values slowly."""
    d = p[..., 0] - q[..., 0]
    sq = d * d
    for j in (1, 2):
        d = p[..., j] - q[..., j]
        sq = sq + d * d
    return sq


def _describe(cloud, table, mask, height, registration, p) -> TableObject:
    tof_box = _box(mask)
    x0, y0, x1, y1 = tof_box
    crop = (slice(y0, y1), slice(x0, x1))     # the same pixels, in the same order, as the whole frame's
    inside, heights = mask[crop], height[crop]
    points = cloud.world[crop][inside].astype(np.float64)
    in_table = table.to_table(points)
    xy = in_table[:, :2].astype(np.float32)
    _, (w, h), _ = cv2.minAreaRect(xy)
    roundness = float(cv2.contourArea(cv2.convexHull(xy)) / max(w * h, 1e-12))
    top = _top_points(cloud.world[crop], table, inside, heights, p.top_band)
    top_rect = cv2.minAreaRect(top)
    (cx, cy), _, _ = top_rect
    camera = table.to_table(cloud.origin[None])[0, :2]
    facing = heading(top, top_rect, in_table, camera, (max(w, h), min(w, h), roundness), p.handle, p.box_top)
    color_mask = color_box = None
    if registration is not None:
        color_mask, color_box = registration.color_region(mask, p.color_margin, tof_box)
    return TableObject(
        points=points, tof_mask=mask, tof_box=tof_box, color_mask=color_mask,
        color_box=color_box, position=np.array([cx, cy]), yaw=facing.yaw,
        size=(float(max(w, h)), float(min(w, h)), float(np.nanmax(heights[inside]))),
        roundness=roundness, range=float(np.median(cloud.ranges[crop][inside])),
        yaw_period=facing.period, box_yaw=facing.box_yaw,
        sight=float(math.atan2(cy - camera[1], cx - camera[0])), top_fill=float(facing.top_fill),
        handle_hint=facing.hint)


def _top_points(world, table, mask, height, band: tuple[float, float]) -> np.ndarray:
    """Plan-view points of the object's top: within ``band`` (m, share of the height) of its top.

    The top is what a camera above the table sees whole and undistorted:
    all visible points also hold the near sides (the footprint leans
    towards the camera) and the TOF's mixed pixels across the far edge,
    which float up to centimetres behind the object (they stretched a 6 cm
    cube's footprint to 10 cm and moved its centre 1.8 cm: a grasp then
    closed on the cube's top). The mixed pixels are lower than the top,
    so the top's centre is the object's axis (measured on rendered cubes:
    within 8 mm, against 18 mm from all points).
    """
    heights = height[mask]
    # An object's pixels are valid (finite heights): then NumPy's plain percentile, the same
    # arithmetic as its NaN-aware one at a third of the cost, does.
    top = float(np.percentile(heights, 95) if np.isfinite(heights).all() else np.nanpercentile(heights, 95))
    near_top = mask & (height >= top - max(band[0], band[1] * top))
    chosen = near_top if near_top.sum() >= 5 else mask
    return table.to_table(world[chosen].astype(np.float64))[:, :2].astype(np.float32)


def depth_noise(height: np.ndarray, nir: np.ndarray, table_mask: np.ndarray) -> np.ndarray:
    """Per-pixel depth noise (m), from the TOF law sigma = c / sqrt(amplitude).

    A TOF pixel's phase noise, hence its depth noise, falls with the square
    root of the light it gets back. ``c`` is calibrated on the frame itself,
    from the table-top pixels' heights above the plane (their spread is all
    noise): ``c^2 = median(h^2 * amplitude) / 0.455`` (0.455 is the median of a
    chi-square with one degree of freedom).
    """
    amp = np.where(np.isfinite(nir) & (nir > 0), nir, np.nan)
    sel = table_mask & np.isfinite(amp) & np.isfinite(height)
    if sel.sum() < 50:
        return np.zeros(height.shape, np.float32)
    c = np.sqrt(np.median(height[sel] ** 2 * amp[sel]) / 0.455)
    with np.errstate(invalid="ignore", divide="ignore"):
        sigma = c / np.sqrt(np.fmax(amp, 1.0))
    return np.nan_to_num(sigma, nan=0.0).astype(np.float32)


def _local_median(values: np.ndarray, valid: np.ndarray, size: int) -> np.ndarray:
    """Median of a size x size window (invalid pixels count as 0, the table's height)."""
    if size <= 1:
        return np.where(valid, values, np.nan)
    return cv2.medianBlur(np.where(valid, values, 0.0).astype(np.float32), size)


def _holes_filled(mask: np.ndarray, cloud: Cloud, reach: float) -> np.ndarray:
    """``mask`` with the valid pixels it encloses that lie no farther from the camera than its own
    farthest (plus ``reach``): a plate's floor, not the table seen far behind through a mug's handle
    (those pixels stretched a mug's footprint to 67 cm). Holes lie within the mask's box: only it is read."""
    x0, y0, x1, y1 = bounding_box(mask)
    crop = (slice(y0, y1), slice(x0, x1))
    inside = mask[crop]
    hole = _filled(inside) & ~inside & cloud.valid[crop]
    if not hole.any():
        return mask
    ranges = cloud.ranges[crop]
    with np.errstate(invalid="ignore"):
        hole &= ranges <= float(np.max(ranges[inside])) + reach
    out = mask.copy()
    out[crop] |= hole
    return out


def _filled(mask: np.ndarray) -> np.ndarray:
    """``mask`` with its enclosed holes filled (flood the outside from the crop's border)."""
    x0, y0, x1, y1 = bounding_box(mask)
    crop = np.zeros((y1 - y0 + 2, x1 - x0 + 2), np.uint8)
    crop[1:-1, 1:-1] = mask[y0:y1, x0:x1]
    outside = crop.copy()
    flood = np.zeros((crop.shape[0] + 2, crop.shape[1] + 2), np.uint8)
    cv2.floodFill(outside, flood, (0, 0), 1)
    out = mask.copy()
    out[y0:y1, x0:x1] |= (outside[1:-1, 1:-1] == 0)
    return out


def _box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    return bounding_box(mask)
