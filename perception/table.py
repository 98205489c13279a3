"""The table: its plane, its visible extent, and a table frame.

:func:`detect_table` runs a plane detector (:mod:`perception.plane`) on the
cloud, keeps the largest connected region of plane inliers in the image
(the table top, not a distant patch of the same height) and fits a
minimum-area rectangle to it in the plane. The **table frame** has its
origin at that rectangle's centre on the plane, z along the plane normal
(up) and x along the long side; of the two directions along the long side,
x is the one closest to the world x axis, so the frame does not flip with
the viewpoint.

Surprise: the camera usually sees only part of the table, so the
rectangle is the *visible* extent, and its centre moves with the view.
Coordinates that must be comparable across views (the tidy layout) need a
fixed frame: pass the memorised table pose as ``reference`` and the frame
keeps that pose's origin and heading, only re-levelled onto the plane seen
now.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import cv2
import numpy as np

from perception.cloud import Cloud
from perception.plane import Constraint, Plane, PlaneFit, detect_plane


@dataclass
class Table:
    """A detected table top."""

    plane: Plane
    pose: np.ndarray          # 4x4 table frame -> world
    size: tuple[float, float]  # visible extent (length along x, width along y), metres
    polygon: np.ndarray       # (k, 2) convex hull of the visible top, table-frame x, y
    mask: np.ndarray          # (h, w) bool: TOF pixels of the table top
    fit: PlaneFit
    _rasters: dict = field(default_factory=dict, repr=False, compare=False)

    @cached_property
    def _from_world(self) -> np.ndarray:
        return np.linalg.inv(self.pose)

    def to_table(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) in the table frame."""
        inv = self._from_world
        return points @ inv[:3, :3].T + inv[:3, 3]

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """Table-frame points (..., 3) in the world frame."""
        return points @ self.pose[:3, :3].T + self.pose[:3, 3]

    def contains(self, xy: np.ndarray, margin: float = 0.0, cell: float = 0.0025) -> np.ndarray:
        """Whether table-frame points (n, 2) lie inside the visible top grown by ``margin``.

        The grown hull is rasterised once per margin at ``cell`` metres and
        looked up, so a whole image of points costs one indexing pass.
        """
        xy = np.asarray(xy, dtype=np.float64)
        key = (round(margin, 6), cell)
        if key not in self._rasters:
            self._rasters[key] = _raster(self.polygon, margin, cell)
        grid, origin = self._rasters[key]
        ij = np.floor((xy - origin) / cell)
        ok = np.isfinite(ij).all(axis=1) & (ij[:, 0] >= 0) & (ij[:, 1] >= 0) & \
            (ij[:, 0] < grid.shape[1]) & (ij[:, 1] < grid.shape[0])
        out = np.zeros(len(xy), dtype=bool)
        idx = ij[ok].astype(np.int64)
        out[ok] = grid[idx[:, 1], idx[:, 0]]
        return out

    def extended(self, size: tuple[float, float], margin: float) -> "Table":
        """This top with its extent grown to cover a known rectangle of ``size`` about the frame's origin,
        ``margin`` in from its edges: the top the robot memorised is there where the TOF camera
        returns nothing (a dark top, far away), and the colour camera still sees it."""
        hx, hy = size[0] / 2 - margin, size[1] / 2 - margin
        if hx <= 0 or hy <= 0:
            return self
        rect = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        hull = cv2.convexHull(np.vstack([self.polygon, rect]).astype(np.float32))[:, 0].astype(np.float64)
        return replace(self, polygon=hull, _rasters={})

    def near_part(self, viewpoint: np.ndarray, share: float, trim: float = 0.0) -> "Table":
        """This top cut to ``share`` of its depth, measured from its edge nearest ``viewpoint`` (world),
        and ``trim`` metres in from that edge.

        The depth runs along the table axis the viewpoint lies furthest out on.
        Seen from beside the table, the far half lies at a grazing angle, where
        a centimetre of error in the plane or the frame carries pixels of the
        far rim and beyond onto the top; a view trusted only for its near part
        leaves the rest to a view from the other side. The near edge, seen from
        just above it, shows its rounded rim and side face among the top's pixels.
        """
        if share >= 1.0 and trim <= 0.0:
            return self
        p = self.to_table(np.asarray(viewpoint, dtype=np.float64))[:2]
        lo, hi = self.polygon.min(axis=0), self.polygon.max(axis=0)
        centre, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 1e-9)
        axis = int(np.argmax(np.abs(p - centre) / half))
        sign = 1.0 if p[axis] >= centre[axis] else -1.0
        near = hi[axis] if sign > 0 else lo[axis]
        polygon = _clipped(self.polygon, axis, near - sign * share * (hi[axis] - lo[axis]), sign)
        polygon = _clipped(polygon, axis, near - sign * trim, -sign)
        return replace(self, polygon=polygon, _rasters={})

    def yaw_of(self, world_yaw: float) -> float:
        """A world-frame heading about z expressed as a table-frame yaw."""
        x_axis = self.pose[:3, 0]
        return float(_wrap(world_yaw - np.arctan2(x_axis[1], x_axis[0])))


def detect_table(cloud: Cloud, method: str = "rht", constraint: Constraint | None = None, *,
                 max_points: int = 6000, min_pixels: int = 200, closing: int = 2,
                 reference: np.ndarray | None = None, seed: int = 0, **params) -> Table | None:
    """The table top seen in ``cloud``, or None if no acceptable plane is found.

    ``max_points`` valid pixels (a random subset) feed the detector, whose
    inliers are then taken among all pixels, whose holes up to ``closing``
    pixels are closed before the largest region is kept; ``params`` go to the detector;
    ``reference`` is a 4x4 table pose whose origin and heading the frame keeps.
    """
    flat = np.flatnonzero(cloud.valid)
    if flat.size < 3:
        return None
    rng = np.random.default_rng(seed)
    sub = flat if flat.size <= max_points else rng.choice(flat, max_points, replace=False)
    world = cloud.world.reshape(-1, 3)
    fit = detect_plane(world[sub].astype(np.float64), method, constraint, seed=seed, **params)
    if fit is None:
        return None
    distance = params.get("distance", 0.01)
    dist = fit.plane.distance(cloud.world.astype(np.float64))
    inliers = cloud.valid & (np.abs(np.nan_to_num(dist, nan=np.inf)) < distance)
    # A dark top drops pixels (too little light comes back): close those holes first,
    # or the "largest region" is only the near part of the table.
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * closing + 1, 2 * closing + 1))
    joined = cv2.morphologyEx(inliers.astype(np.uint8), cv2.MORPH_CLOSE, kernel) if closing else \
        inliers.astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(joined, connectivity=8)
    if count < 2:
        return None
    biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[biggest, cv2.CC_STAT_AREA] < min_pixels:
        return None
    mask = (labels == biggest) & inliers
    plane = fit.plane
    pts = cloud.world[mask].astype(np.float64)
    pose = _frame(plane, pts, reference)
    local = (pts - pose[:3, 3]) @ pose[:3, :3]
    xy = local[:, :2].astype(np.float32)
    (cx, cy), (w, h), angle = cv2.minAreaRect(xy)
    if reference is None:
        # Re-centre on the rectangle and align x with its long side.
        theta = np.radians(angle) if w >= h else np.radians(angle + 90.0)
        pose = pose @ _planar(cx, cy, theta)
        x_world = pose[:3, 0]
        if x_world[0] < -1e-9 or (abs(x_world[0]) <= 1e-9 and x_world[1] < 0):
            pose = pose @ _planar(0.0, 0.0, np.pi)
        local = (pts - pose[:3, 3]) @ pose[:3, :3]
        xy = local[:, :2].astype(np.float32)
    hull = cv2.convexHull(xy).reshape(-1, 2).astype(np.float64)
    size = (float(max(w, h)), float(min(w, h)))
    return Table(plane, pose, size, hull, mask, fit)


def _frame(plane: Plane, pts: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
    """A frame on the plane: z = normal; x from the reference or any in-plane direction."""
    z = plane.normal / np.linalg.norm(plane.normal)
    if reference is not None:
        reference = np.asarray(reference, dtype=np.float64)
        hint, origin = reference[:3, 0], reference[:3, 3]
    else:
        hint = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        origin = pts.mean(axis=0)
    x = hint - (hint @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    origin = origin - (origin @ z - plane.offset) * z
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, origin
    return pose


def _planar(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 3] = [x, y]
    return m


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _clipped(polygon: np.ndarray, axis: int, bound: float, sign: float) -> np.ndarray:
    """The convex ``polygon`` where ``sign * (coordinate[axis] - bound) >= 0`` (one Sutherland-Hodgman pass)."""
    side = sign * (polygon[:, axis] - bound)
    out = []
    for k in range(len(polygon)):
        a, b, sa, sb = polygon[k - 1], polygon[k], side[k - 1], side[k]
        if (sa >= 0) != (sb >= 0):
            out.append(a + (b - a) * (sa / (sa - sb)))
        if sb >= 0:
            out.append(b)
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def _raster(polygon: np.ndarray, margin: float, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The convex ``polygon`` grown (or shrunk) by ``margin``, rasterised at ``cell`` metres."""
    if len(polygon) < 3:
        return np.zeros((1, 1), bool), np.zeros(2)
    pad = max(margin, 0.0) + 2 * cell
    lo = polygon.min(axis=0) - pad
    size = np.ceil((polygon.max(axis=0) + pad - lo) / cell).astype(int) + 1
    grid = np.zeros((size[1], size[0]), np.uint8)
    cv2.fillConvexPoly(grid, np.round((polygon - lo) / cell - 0.5).astype(np.int32), 1)
    r = int(round(abs(margin) / cell))
    if r > 0:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        grid = cv2.dilate(grid, k) if margin > 0 else cv2.erode(grid, k)
    return grid.astype(bool), lo
