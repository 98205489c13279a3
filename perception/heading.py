"""An object's heading in plan view, and the symmetry it is known modulo.

Whether the heading means anything is read off the whole footprint: one
nearly as wide as long that fills less of its minimum-area rectangle than
a box does is round (a can, a dish); a box's is a half turn, or a quarter
turn when it is square. The heading itself comes from the object's *top*
(``objects._top_points``), which the camera sees undistorted, while the
footprint of all visible points leans towards the camera and takes in the
TOF's mixed pixels behind the far edge. A round footprint has no heading,
unless a handle sticks out of the top's circle below the rim (a mug): the
direction of the points outside the circle at the handle's height gives
the heading over a whole turn (and, by looser rules, a *hint* of one: a
handle seen edge-on shows a few points in each view, too few to believe
alone, that views from several sides agree on; learning weighs the hints,
``skills.services.perception``). The circle's radius is a percentile of
the top's points' distances from its centre: their enclosing circle takes
in the rim's noisy outliers and came out 1-1.7 cm too wide, which left
only the outer few millimetres of a 2.8 cm handle beyond it (``handles``
in docs/benchmarks.md).

Surprises: the mixed pixels behind the far edge float at every height
between the top and the table, and there they look like a handle. Points
in the cone straight behind the object (seen from the camera) are not
taken for one, so a mug whose handle points away from the camera has no
heading in that view (another view may show it). And one view cannot
tell a tall square box (a 7 cm carton: its footprint comes out 10-12 cm
and round) from a can by the shape of its top either: over 18 views each
the tops' fill of their rectangles overlapped (0.68-0.92 against 0.73-0.80).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Heading:
    """Which way an object faces on the table."""

    yaw: float        # table frame (rad)
    period: float     # the yaw matters modulo this: pi / 2 square box, pi box, 2 pi mug, 0 round
    box_yaw: float    # the top's rectangle's long side (mod pi), whatever the period: the yaw of
                      # one known to be a box that this view sees round (a cube's smeared corner)
    top_fill: float   # the share of that rectangle the top's points fill (below DISC: a part of a top)
    hint: float | None = None   # where something sticks out of a roundish top, by looser rules than a
                                # handle's (HandleSearch.hint_*): too little for one view, enough when
                                # views from several sides agree on it (a handle seen edge-on)


@dataclass
class HandleSearch:
    """Where a round object's handle is looked for (see the module's docstring)."""

    rim: float | None = 60.0       # percentile of the top's points' distances from its centre: the rim's
                                   # radius (None: their enclosing circle, the rule before 2026-12-21)
    gap: float = 0.015             # m beyond the rim's radius a handle point starts
    reach: float = 0.045           # m beyond the rim's radius it may reach
    band: tuple[float, float] = (0.25, 0.95)   # its height, as shares of the object's height
    min_points: int = 4            # points that make a handle
    spread: float = math.radians(20.0)   # a handle's points lie within this of their direction
    behind: float = math.radians(50.0)   # half-angle of the cone behind the object that cannot show one
    share: float = 0.7             # of the points outside the circle (and not behind) that must be the handle's
    min_height: float = 0.06       # m: nothing lower has a handle (a tuna can's far rim looked like one)
    hint_points: int = 3           # points that make a hint (Heading.hint)
    hint_top: float = 0.45         # a top this nearly as wide as long may give one (a mug's seen with its
                                   # handle edge-on: 0.49-0.78)
    hint_fill: float = 0.9         # ... filling less of its rectangle than this (that mug's: 0.73-0.87)


ROUND = 0.85        # a footprint filling less of its rectangle than this, and nearly as wide as long, is round
NEARLY_ROUND = 0.8  # what "nearly as wide as long" means
SQUARE = 0.9        # a footprint this nearly as wide as long is square
BOX_TOP = 0.85      # a top filling this much of its rectangle is a box's, however round the whole footprint
ROUND_TOP = 0.65    # a top this nearly as wide as long, filling less than ROUND, may have a handle
DISC = 0.7          # ... and at least this much (a disc fills pi / 4; a carton's corner seen alone, 0.53)


def heading(top: np.ndarray, top_rect, points: np.ndarray, camera: np.ndarray,
            footprint: tuple[float, float, float], search: HandleSearch | None = None,
            box_top: float | None = BOX_TOP) -> Heading:
    """The heading of an object from its top's plan-view points and all its points.

    ``top``: (n, 2) table-frame x, y of the top, ``top_rect`` their
    ``cv2.minAreaRect``; ``points``: (m, 3) table-frame points of the whole
    object (z = height above the table); ``camera``: the camera's
    table-frame x, y; ``footprint``: the length and width of all the points'
    minimum-area rectangle and the share of it their convex hull fills;
    ``box_top``: a nearly square footprint whose top fills at least this
    share of its rectangle is a square box's (None: the footprint decides).
    """
    length, width, fill = footprint
    top32 = top.astype(np.float32)
    (cx, cy), (tw, th), angle = top_rect
    long_side = math.radians(angle) if tw >= th else math.radians(angle + 90.0)
    box_yaw = wrap_yaw(long_side, math.pi)
    top_fill = cv2.contourArea(cv2.convexHull(top32)) / max(tw * th, 1e-12)
    search = search or HandleSearch()
    aspect = min(tw, th) / max(tw, th, 1e-12)
    hint = None
    if aspect > search.hint_top and DISC <= top_fill < search.hint_fill:
        centre = np.array([cx, cy])
        radius = (float(np.percentile(np.hypot(*(top - centre).T), search.rim)) if search.rim is not None
                  else cv2.minEnclosingCircle(top32)[1])
        if aspect > ROUND_TOP and top_fill < ROUND:
            handle = _handle(centre, radius, points, camera, search, search.min_points)
            if handle is not None:
                return Heading(handle, 2 * math.pi, box_yaw, top_fill, handle)
        hint = _handle(centre, radius, points, camera, search, search.hint_points)
    if fill < ROUND and width > NEARLY_ROUND * length:
        if box_top is None or top_fill < box_top:
            return Heading(0.0, 0.0, box_yaw, top_fill, hint)
        return Heading(wrap_yaw(long_side, math.pi / 2), math.pi / 2, box_yaw, top_fill, hint)   # a cube's corner smeared round
    period = math.pi / 2 if width > SQUARE * length else math.pi
    return Heading(wrap_yaw(long_side, period), period, box_yaw, top_fill, hint)


def wrap_yaw(yaw: float, period: float) -> float:
    """``yaw`` modulo ``period``, in [-period / 2, period / 2)."""
    return float((yaw + period / 2) % period - period / 2)


def _handle(centre: np.ndarray, radius: float, points: np.ndarray, camera: np.ndarray,
            s: HandleSearch, min_points: int) -> float | None:
    """The direction of the handle sticking out of a round top of ``radius``, or None if fewer than
    ``min_points`` stick out together."""
    offset = points[:, :2] - centre
    r = np.hypot(offset[:, 0], offset[:, 1])
    top = float(np.percentile(points[:, 2], 95))
    if top < s.min_height:
        return None
    outside = ((r > radius + s.gap) & (r < radius + s.reach)
               & (points[:, 2] > s.band[0] * top) & (points[:, 2] < s.band[1] * top))
    away = math.atan2(*(centre - camera)[::-1])
    angles = np.arctan2(offset[outside, 1], offset[outside, 0])
    angles = angles[np.abs(_wrap(angles - away)) > s.behind]
    if len(angles) < min_points:
        return None
    direction = math.atan2(np.sin(angles).sum(), np.cos(angles).sum())
    near = np.abs(_wrap(angles - direction)) <= s.spread
    if near.sum() < min_points or near.mean() < s.share:
        return None      # scattered: no one thing sticks out
    return float(math.atan2(np.sin(angles[near]).sum(), np.cos(angles[near]).sum()))


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi
