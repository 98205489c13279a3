"""Localisation by matching laser scans to the map with ICP (Open3D).

Wheel odometry drifts; walls do not. :class:`Localiser` keeps the
correction between the odometry frame and the map frame (``map_T_odom``)
and refreshes it whenever a scan arrives: the scan's points, placed where
the corrected odometry says the base is, are aligned with the map's
surfaces by iterative closest points, and the alignment becomes the new
correction.

Surprises handled here:

- Open3D's ICP is 3-D. Point-to-point ICP slides along corridors and
  stalls 10 cm off (measured), so this is point-to-plane, with each map
  surface point's normal from a 2-D fit of its neighbours. A planar
  problem leaves height, roll and pitch unconstrained in 3-D, so both
  clouds get a patch of "floor" points with an upward normal, which pins
  those three at zero; the answer is projected back onto SE(2). The patch
  lies a metre below the walls: at wall height, floor points beside a wall
  paired with the wall and dragged the pose 35 cm (measured).
- ICP converges only from nearby: the search radius shrinks over three
  rounds (``max_distance`` down to a quarter of it). And it cannot tell the
  two faces of a thin wall apart: from a guess 10 cm off it happily puts
  the scan on the wall's far side. So ICP starts from the guess and from
  four guesses ``spread`` around it, and the winner is the pose whose
  predicted ranges (ray cast in the map) best match the measured ones.
  When the answer from the guess itself already explains the ranges to
  within ``confident_residual`` (median), the four others are skipped: a
  wrong face that fits that well is a wall thinner than that, so the pose
  is off by no more (each skipped ICP costs ~20-90 ms, and a driving base
  matches a scan every second).
- A match is accepted only if enough of the scan lands on the map
  (``min_fitness``), the median range error is small (``max_residual``)
  and it moves the pose by less than ``max_correction`` (m and rad) from
  the odometry guess: a room is full of look-alikes (a cabinet's face 45
  cm from where a wall used to be fitted with 92 % of the points, and a
  rectangular room fits a scan turned by half a turn). A rejected match
  leaves the correction as it was and says why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from planning.base.grid import OccupancyGrid
from planning.failure import PlanningError, Reason, Result

# Open3D's parallel reductions sum in an order that varies from run to run: the same scan's ICP pose
# differed in its last bits, enough to flip a match near a threshold and a whole run after it. One
# thread makes matches repeat, for 5 % more time on a 540-point scan (16.0 -> 16.8 ms). Process-wide.
o3d.utility.set_max_threads(1)

_FLOOR = 0.1  # m between the map's floor points (a constraint on height, roll and pitch only)
_BASE_FLOOR = 0.25  # m between the floor points under the base (81 of them pin the same three)
_FLOOR_Z = -1.0  # the floor patch sits a metre below the walls, so the two never pair up


def se2_matrix(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def se2_pose(m: np.ndarray) -> np.ndarray:
    return np.array([m[0, 2], m[1, 2], np.arctan2(m[1, 0], m[0, 0])])


def scan_points(ranges, angle_min: float, angle_increment: float, range_min: float = 0.0,
                range_max: float = np.inf) -> np.ndarray:
    """A planar scan's valid returns as points (N, 2) in the laser frame."""
    ranges = np.asarray(ranges, float)
    angles = angle_min + angle_increment * np.arange(len(ranges))
    ok = np.isfinite(ranges) & (ranges >= range_min) & (ranges <= range_max)
    return np.column_stack([ranges[ok] * np.cos(angles[ok]), ranges[ok] * np.sin(angles[ok])])


@dataclass(kw_only=True)
class Match(Result):
    """The base pose in the map (x, y, yaw) a scan supports, and how well it fits."""

    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    fitness: float = 0.0        # fraction of scan points with a map surface within reach
    rmse: float = float("inf")  # m, over those points
    residual: float = float("inf")  # m, median gap between measured and predicted ranges


class Localiser:
    """Scan-to-map localisation over ``grid`` (a *laser* map; see :mod:`planning.base.grid`).

    ``laser`` is the scanner's pose (x, y, yaw) in the base frame.
    """

    def __init__(self, grid: OccupancyGrid, *, laser=(0.0, 0.0, 0.0), max_distance: float = 0.4,
                 min_fitness: float = 0.6, max_residual: float = 0.05, max_correction: float = 0.3,
                 iterations: int = 30, spread: float = 0.1, confident_residual: float = 0.025):
        pts = grid.occupied_points()
        if len(pts) < 10:
            raise PlanningError("the map has almost no occupied cells: nothing to localise against")
        self.grid = grid
        self.laser = se2_matrix(*laser)
        self.max_distance = max_distance
        self.min_fitness = min_fitness
        self.max_residual = max_residual
        self.max_correction = max_correction
        self.iterations = iterations
        self.confident_residual = confident_residual
        # ICP runs from the guess and from guesses ``spread`` away, the best explanation wins
        self._hypotheses = [np.zeros(3)] + [np.array([dx, dy, 0.0]) * spread
                                            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        self._surfaces = cKDTree(pts)
        normals = _normals_2d(pts, self._surfaces, radius=3 * grid.resolution)
        xmin, ymin, xmax, ymax = grid.bounds
        fx, fy = np.meshgrid(np.arange(xmin, xmax, _FLOOR), np.arange(ymin, ymax, _FLOOR))
        floor = np.column_stack([fx.ravel(), fy.ravel(), np.full(fx.size, _FLOOR_Z)])
        target = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
            np.vstack([np.column_stack([pts, np.zeros(len(pts))]), floor])))
        target.normals = o3d.utility.Vector3dVector(np.vstack([
            np.column_stack([normals, np.zeros(len(normals))]), np.tile([0.0, 0.0, 1.0], (len(floor), 1))]))
        self._target = target
        r = np.arange(-1.0, 1.0 + 1e-9, _BASE_FLOOR)
        gx, gy = np.meshgrid(r, r)
        self._floor = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, _FLOOR_Z)])  # under the base
        self.map_T_odom = np.eye(3)

    def match(self, points, guess) -> Match:
        """Align scan ``points`` (N, 2, laser frame) with the map, starting from base pose ``guess``."""
        points = np.asarray(points, float).reshape(-1, 2)
        guess = np.asarray(guess, float)
        if len(points) < 10:
            return Match(reason=Reason.NOT_FOUND, pose=guess,
                         message=f"only {len(points)} valid laser returns: too few to localise")
        base = np.column_stack([points, np.ones(len(points))]) @ self.laser.T  # into the base frame
        src = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
            np.vstack([np.column_stack([base[:, :2], np.zeros(len(base))]), self._floor])))
        best = None
        for offset in self._hypotheses:
            pose = self._icp(src, guess + offset)
            if best is not None and np.linalg.norm(pose[:2] - best[0][:2]) < 0.01:
                continue
            residual = self._residual(points, pose)
            if best is None or residual < best[1]:
                best = (pose, residual)
            if best[1] <= self.confident_residual:
                break
        pose, residual = best
        fitness, rmse = self._fit(base[:, :2], se2_matrix(*pose))
        jump = float(np.linalg.norm(pose[:2] - guess[:2]))
        turn = float(abs((pose[2] - guess[2] + np.pi) % (2 * np.pi) - np.pi))
        if jump > self.max_correction or turn > self.max_correction:
            return Match(reason=Reason.NOT_FOUND, pose=pose, fitness=fitness, rmse=rmse, residual=residual,
                         message=f"the scan fits the map only {jump:.2f} m / {np.degrees(turn):.0f} deg away from "
                                 f"the odometry guess (at most {self.max_correction} allowed): an ambiguous "
                                 f"place or a changed room; keep the odometry and relocalise elsewhere")
        if fitness < self.min_fitness or residual > self.max_residual:
            return Match(reason=Reason.NOT_FOUND, pose=pose, fitness=fitness, rmse=rmse, residual=residual,
                         message=f"the scan does not fit the map: {fitness:.0%} of points within "
                                 f"{self.max_distance / 4:.2f} m of a surface (need {self.min_fitness:.0%}), "
                                 f"median range error {residual:.3f} m; the odometry guess may be too far off "
                                 f"or the map out of date")
        return Match(reason=Reason.OK, message="ok", pose=pose, fitness=fitness, rmse=rmse, residual=residual)

    def _icp(self, src, guess) -> np.ndarray:
        g = se2_matrix(*guess)
        init = np.eye(4)
        init[:2, :2], init[:2, 3] = g[:2, :2], g[:2, 2]
        estimation = o3d.pipelines.registration.TransformationEstimationPointToPlane()
        criteria = o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=self.iterations)
        for radius in (self.max_distance, self.max_distance / 2, self.max_distance / 4):
            result = o3d.pipelines.registration.registration_icp(src, self._target, radius, init, estimation,
                                                                 criteria)
            init = _planar(result.transformation)
        return se2_pose(np.array([[init[0, 0], init[0, 1], init[0, 3]], [init[1, 0], init[1, 1], init[1, 3]],
                                  [0.0, 0.0, 1.0]]))

    def _residual(self, points: np.ndarray, pose: np.ndarray) -> float:
        """Median gap between measured ranges and those the map predicts from ``pose``.

        ICP alone cannot tell the two faces of a thin wall apart (both fit
        a shifted scan); the ranges can: seen from the wrong side, the map
        puts the wall where the laser could not have seen it.
        """
        laser = se2_pose(se2_matrix(*pose) @ self.laser)
        rng = np.linalg.norm(points, axis=1)
        predicted = self.grid.raycast(laser, np.arctan2(points[:, 1], points[:, 0]), max_range=float(rng.max()) + 1.0)
        gap = np.abs(np.where(np.isfinite(predicted), predicted, 1e3) - rng)
        return float(np.median(gap))

    def _fit(self, points: np.ndarray, m: np.ndarray) -> tuple[float, float]:
        """Fitness and RMSE of the scan alone (the floor patch always fits) against the map surfaces."""
        world = points @ m[:2, :2].T + m[:2, 2]
        d, _ = self._surfaces.query(world, distance_upper_bound=self.max_distance / 4)
        hit = np.isfinite(d)
        return float(np.mean(hit)), float(np.sqrt(np.mean(d[hit] ** 2))) if hit.any() else float("inf")

    def pose(self, odom_pose) -> np.ndarray:
        """The base pose in the map, from an odometry pose and the current correction."""
        return se2_pose(self.map_T_odom @ se2_matrix(*odom_pose))

    def update(self, odom_pose, points) -> Match:
        """Correct odometry drift with one scan; on a failed match the old correction stays."""
        result = self.match(points, self.pose(odom_pose))
        if result.ok:
            self.map_T_odom = se2_matrix(*result.pose) @ np.linalg.inv(se2_matrix(*odom_pose))
        return result


def _planar(t: np.ndarray) -> np.ndarray:
    """The SE(2) part of a 3-D transform (yaw about z and the x, y translation)."""
    yaw = np.arctan2(t[1, 0], t[0, 0])
    out = np.eye(4)
    out[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    out[:2, 3] = t[:2, 3]
    return out


def _normals_2d(points: np.ndarray, tree: cKDTree, radius: float) -> np.ndarray:
    """Unit normals of 2-D surface points from the spread of their neighbours (PCA)."""
    normals = np.zeros_like(points)
    for i, nbrs in enumerate(tree.query_ball_point(points, radius)):
        p = points[nbrs] - points[nbrs].mean(0)
        if len(p) < 2:
            normals[i] = (1.0, 0.0)
            continue
        _, vecs = np.linalg.eigh(p.T @ p)
        normals[i] = vecs[:, 0]  # the direction of least spread
    return normals
