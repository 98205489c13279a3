"""Grasping, placing, throwing and vacuuming: kinematic rules whose failures come from geometry.

**Grasp.** When the gripper closes, each finger casts a small grid of rays
from its pad towards the other finger. If both fingers touch the same
object before the commanded opening is reached, the object is held: it
follows the tool frame rigidly and the fingers stop at its width (so a
skill that reads the finger position sees a grasp; an empty grasp closes
fully). Nothing is held if one finger meets the table or another object
first, if only one finger touches, or if the object is wider than the
fingers' opening. An object off the middle between the fingers is pushed
along by the finger that reaches it first, until the other one touches it
too (the fingers close symmetrically round the tool point, as the servo
closes them step by step). An optional ``slip_probability`` adds random
failures on top of the geometric ones.

**Release.** Opening the fingers ``RELEASE_MARGIN`` past the object's width
lets go, or opening them fully past it (a grip near the full opening has
no margin left, and fingers at their stop squeeze nothing). The
object flies from where it was with the tool's velocity (zero for a gentle
place) and gravity; the first surface its centre crosses decides where it
ends: inside a bin's opening (less the object's own radius) it is in the
bin; over the rim it bounces off onto the floor; over a table top it
stands there, upright, at the yaw it had, on whatever is under its centre
(the top, or an object: a cup let go over a plate stands on the plate);
otherwise it lies on the floor. A held object follows the tool rigidly,
also into a table top: one let go with its bottom below the top, but not
all of it, stands on the top (a real one would have slid up between the
fingers as they pressed it down).

**Vacuum.** With suction on, the nozzle's mouth sweeps a capsule (its path
since the last step, radius ``VACUUM_RADIUS``); debris particles inside it
are removed if the mouth is at working height (within ``VACUUM_HEIGHT``
above the table) and points down.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import MISS
from .poses import yaw_of

GRAVITY = 9.81
FINGER_BAND = (-0.05, 0.01)     # finger pads along the tool z axis, relative to the TCP (from the URDF)
FINGER_WIDTH = 0.016
RELEASE_MARGIN = 0.002          # the fingers must open this much past the object to let go (1 mm a side)
THROW_SPEED = 0.05              # slower than this is a place, not a throw
SETTLE = 0.002                  # m: an object let go this little below a surface is on it (rounding)
VACUUM_RADIUS = 0.02            # nozzle mouth radius plus suction reach, metres
VACUUM_HEIGHT = 0.02            # mouth at most this high above the table surface


class Hand:
    """Gripper state in the world: what is held, and the tool's previous pose for its velocity."""

    def __init__(self, full_opening: float):
        self.full_opening = full_opening        # m between the fingers at their stop
        self.held: str | None = None
        self.grip: np.ndarray | None = None     # object pose in the TCP frame
        self.width: float | None = None         # held object's width between the fingers
        self._opening_prev: float | None = None
        self._tcp_prev: np.ndarray | None = None
        self.velocity = np.zeros(3)

    def update(self, world, tcp: np.ndarray, finger: float, dt: float) -> None:
        opening = 2.0 * finger
        if self._tcp_prev is not None and dt > 0:
            self.velocity = (tcp[:3, 3] - self._tcp_prev[:3, 3]) / dt
        self._tcp_prev = tcp.copy()
        if self.held is not None:
            world.set_pose(self.held, tcp @ self.grip, held=True)
            if opening > min(self.width + RELEASE_MARGIN, max(self.width, self.full_opening - 1e-4)):
                name = self.held
                self.held, self.grip, self.width = None, None, None
                world.release(name, self.velocity)
        elif self._opening_prev is not None and opening < self._opening_prev - 1e-6:
            self._try_grasp(world, tcp, self._opening_prev, opening)
        self._opening_prev = opening if self.held is None else self.width

    def _finger_rays(self, tcp: np.ndarray, opening: float) -> tuple[np.ndarray, int]:
        xs = np.linspace(-FINGER_WIDTH / 2, FINGER_WIDTH / 2, 3)
        zs = np.linspace(FINGER_BAND[0], FINGER_BAND[1], 6)
        grid = np.array([(x, z) for x in xs for z in zs])
        rays = []
        for side in (1.0, -1.0):   # left finger (+y) casts towards -y, right towards +y
            o = np.stack([grid[:, 0], np.full(len(grid), side * (opening / 2 - 1e-4)), grid[:, 1]], 1)
            d = np.tile([0.0, -side, 0.0], (len(grid), 1))
            rays.append(np.concatenate([o @ tcp[:3, :3].T + tcp[:3, 3], d @ tcp[:3, :3].T], 1))
        return np.concatenate(rays).astype(np.float32), len(grid)

    def _try_grasp(self, world, tcp, opening_before, opening_now) -> None:
        rays, n = self._finger_rays(tcp, opening_before)
        geometry = world.contact_geometry()
        hit = geometry.cast(rays)
        ents = world.entities
        sides = []
        for k in range(2):
            t = hit["t_hit"][k * n:(k + 1) * n]
            g = hit["geometry_ids"][k * n:(k + 1) * n]
            contacts = {}
            for ti, gi in zip(t, g):
                if gi == MISS or ti >= opening_before:
                    continue
                e = ents[int(geometry.part_instance[gi])]
                contacts.setdefault(e.name if e.kind == "object" else f"<{e.kind}>", []).append(float(ti))
            sides.append(contacts)
        common = [name for name in sides[0] if name in sides[1] and not name.startswith("<")]
        if not common:
            return
        name = max(common, key=lambda nm: len(sides[0][nm]) + len(sides[1][nm]))
        left, right = min(sides[0][name]), min(sides[1][name])
        # something else between a finger and the object stops that finger first
        for side, contact in ((sides[0], left), (sides[1], right)):
            if any(min(ts) < contact - 1e-4 for other, ts in side.items() if other != name):
                return
        width = opening_before - left - right
        if opening_now > width:                     # the fingers have not both reached it yet
            if min(left, right) - 1e-4 <= (opening_before - opening_now) / 2:
                # one finger reaches it in this step (the rays start 0.1 mm inside the pads): it pushes
                # the object towards the middle, or the next step's rays would start inside it and the
                # grasp of anything not centred to within a step of the fingers (0.5 mm) would miss
                o = world.objects[name]
                push = tcp[:3, :3] @ np.array([0.0, (left - right) / 2, 0.0])
                pose = o.pose.copy()
                pose[:2, 3] += push[:2]                 # along the table
                world.set_pose(name, pose, table=o.table, bin=o.bin)
            return
        if world.rng.random() < world.slip_probability:
            return
        self.held = name
        self.width = width
        self.grip = np.linalg.inv(tcp) @ world.object_pose(name)
        world.set_pose(name, world.object_pose(name), held=True)


def landing(world, start: np.ndarray, velocity: np.ndarray, radius: float, height: float = 0.0):
    """Where a released object ends: ('bin', name, xy) | ('table', name, xy) | ('floor', None, xy).

    ``start`` is the object's bottom centre, ``height`` how tall it is.
    """
    events = []

    def crossing(z_level, sunk: float = SETTLE):
        # solve start_z + vz t - g t^2 / 2 = z_level for the descending root
        a, b, c = -GRAVITY / 2, velocity[2], start[2] - z_level
        if -sunk <= c < 0:
            c = 0.0         # let go standing on that surface, or pressed into it: not under it
        disc = b * b - 4 * a * c
        if disc < 0:
            return None
        t = (-b - math.sqrt(disc)) / (2 * a)
        return t if t >= 0 else None

    def at(t):
        return start[:2] + velocity[:2] * t

    for b in world.scene.bins:
        spec = b.spec
        t = crossing(spec.height)
        if t is None:
            continue
        xy = at(t)
        r = float(np.hypot(*(xy - np.asarray(b.position))))
        if r <= spec.opening_radius - radius:
            events.append((t, "bin", b.name, xy))
        elif r < spec.radius + radius:
            away = (xy - np.asarray(b.position)) / max(r, 1e-6)
            events.append((t, "floor", None, np.asarray(b.position) + away * (spec.radius + radius + 0.01)))
    for tp in world.scene.tables:
        spec = tp.spec
        t = crossing(spec.height, max(SETTLE, height))
        if t is None:
            continue
        xy = at(t)
        local = world.table_frame(tp.name)
        inv = np.linalg.inv(local)
        p = inv[:2, :2] @ xy + inv[:2, 3]
        if abs(p[0]) <= spec.size[0] / 2 and abs(p[1]) <= spec.size[1] / 2:
            events.append((t, "table", tp.name, xy))
    t = crossing(0.0)
    events.append((t if t is not None else 0.0, "floor", None, at(t if t is not None else 0.0)))
    events.sort(key=lambda e: e[0])
    _, kind, name, xy = events[0]
    return kind, name, np.asarray(xy, float)


def upright(pose: np.ndarray, xy, z: float) -> np.ndarray:
    yaw = yaw_of(pose)
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.array([[c, -s, 0, xy[0]], [s, c, 0, xy[1]], [0, 0, 1, z], [0, 0, 0, 1.0]])
    return out


def vacuum_sweep(world, mouth_prev: np.ndarray | None, mouth: np.ndarray) -> int:
    """Remove debris under the nozzle's path; returns how many particles were removed."""
    axis = mouth[:3, 2]
    if axis[2] > -0.7:               # the nozzle must point down (its z axis comes out of the mouth)
        return 0
    p1 = mouth[:3, 3]
    p0 = mouth_prev[:3, 3] if mouth_prev is not None else p1
    removed = 0
    for spill in world.spills.values():
        table = world.table_frame(spill.table)
        h1 = p1[2] - table[2, 3]
        h0 = p0[2] - table[2, 3]
        if min(h0, h1) > VACUUM_HEIGHT or max(h0, h1) < -0.005:
            continue
        xy = spill.world_xy(table)
        seg = p1[:2] - p0[:2]
        L2 = float(seg @ seg)
        t = np.clip(((xy - p0[:2]) @ seg) / L2, 0, 1) if L2 > 1e-12 else np.zeros(len(xy))
        closest = p0[:2] + t[:, None] * seg
        hit = (np.linalg.norm(xy - closest, axis=1) <= VACUUM_RADIUS) & spill.alive
        if hit.any():
            spill.alive &= ~hit
            removed += int(hit.sum())
    return removed
