"""The simulated world: a scene made live, with the robot's devices and ground truth.

``World(scene)`` builds the room, tables, bins, objects and debris of a
``Scene`` and puts the robot at its start pose. Its devices implement the
Protocols of ``hardware.interfaces`` in process:

- ``world.camera`` (``Camera``): the registered TOF + colour head;
- ``world.laser`` (``Laser``): the base's 2D scanner;
- ``world.base`` (``Base``): velocity commands, drifting odometry;
- ``world.vacuum`` (``Vacuum``): suction on / off;
- joints: ``world.joints`` is the ``JointSource`` (``DirectJoints`` by
  default: ``world.joints.set_positions({...})``); read the measured state
  with ``world.joint_positions()``; ``world.holding_torques()`` is what the
  held object's weight costs each arm joint (the back ends turn it into
  the arm servos' current).

Time advances only in ``step(dt)`` (deterministic, for tests) or, for an
executive that expects the world to run by itself, in a background thread
(``start(rate)`` / ``stop()``). Every public method takes ``world.lock``.

``ground_truth()`` is for tests and benchmarks only; skills must never read
it. Stage-hand methods (``move_object``, ``set_location``) change the world
from outside, as an experimenter would between trials.
"""

from __future__ import annotations

import threading
import time as _time
import uuid
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from . import catalogue
from .base import SimBase
from .camera import SimCamera
from .catalogue import Item
from .geometry import Part, SceneGeometry, texel_sizes
from .atlas import TextureAtlas
from .joints import DirectJoints, JointSource
from .kinematics import ARM, robot_model
from .laser import SimLaser
from .lighting import Lighting, lighting
from .manipulation import GRAVITY, THROW_SPEED, Hand, landing, upright, vacuum_sweep
from .mass import mass
from .materials import MATERIALS, Material
from .meshes import Mesh, box, flakes, lathe
from .poses import from_pos_quat, inverse, se2, yaw_of
from .scene import Scene, SceneError, check_on_top, spill_particles
from .shadows import LightMaps
from .truth import DebrisTruth, Entity, GroundTruth, ObjectTruth, TruthRecorder

# The arm hanging at the robot's right side, out of the head camera's view
# (at the URDF's zero the arm points straight up just in front of the camera).
STOW = {"shoulder_pan_joint": -1.57, "shoulder_lift_joint": 1.85, "elbow_joint": 1.25,
        "forearm_roll_joint": 0.0, "wrist_pitch_joint": 0.0, "wrist_roll_joint": 0.0,
        "gripper_finger_joint": 0.04}
HEAD = {"head_pan_joint": 0.0, "head_tilt_joint": 0.45}
# Links no sensor can see (the head camera sits in front of them, the laser far below): left out of the
# ray-cast scene, so turning the head does not rebuild it.
UNSEEN_LINKS = ("head_pan_link", "head_tilt_link")
HEAD_JOINTS = ("head_pan_joint", "head_tilt_joint")


@dataclass
class _Object:
    name: str
    item: Item
    instance: int
    pose: np.ndarray
    table: str | None
    held: bool = False
    bin: str | None = None


class _SpillState:
    def __init__(self, spill, instance: int, table_half):
        self.name, self.kind, self.table, self.instance = spill.name, spill.kind, spill.table, instance
        p = spill_particles(spill)
        on_top = (np.abs(p["centres"][:, 0]) < table_half[0]) & (np.abs(p["centres"][:, 1]) < table_half[1])
        self.p = {k: v[on_top] for k, v in p.items()}
        self.alive = np.ones(int(on_top.sum()), bool)
        self.initial = len(self.alive)
        self.footprints = 0.65 * self.p["sizes"] ** 2          # m^2 each (a hexagon of its diameter)

    def world_xy(self, table_frame: np.ndarray) -> np.ndarray:
        c = self.p["centres"]
        return c @ table_frame[:2, :2].T + table_frame[:2, 3]


class SimVacuum:
    """Implements ``hardware.interfaces.Vacuum``: suction that the world applies at the nozzle."""

    def __init__(self, world):
        self.world = world
        self._on = False

    def set_suction(self, on: bool) -> None:
        with self.world.lock:
            self._on = bool(on)

    def suction(self) -> bool:
        return self._on


class World:
    def __init__(self, scene: Scene, joints: JointSource | None = None, seed: int = 0,
                 slip_probability: float = 0.0, color_size: tuple[int, int] = (640, 480),
                 color_visibility: str = "raster", camera_frame: str = "world"):
        if not 0.0 <= slip_probability <= 1.0:
            raise ValueError(f"slip_probability must be within [0, 1], got {slip_probability}")
        if not scene.tables:
            raise SceneError(f"scene {scene.name!r} has no table; add one (Scene.add_table) before building a world")
        if camera_frame not in ("world", "odom"):
            raise ValueError(f"camera_frame must be 'world' or 'odom', got {camera_frame!r}")
        self.camera_frame = camera_frame
        self.scene = scene
        self.seed = int(seed)
        self.token = uuid.uuid4().hex        # marks this world's frames, so truth is never matched to another's
        self.rng = np.random.default_rng([self.seed, 99])
        self.slip_probability = float(slip_probability)
        self.lock = threading.RLock()
        self.time = 0.0
        self.robot = robot_model()
        start = {**STOW, **HEAD, **scene.joints}
        self.joints = joints if joints is not None else DirectJoints(self.robot.lower, self.robot.upper, {
            k: v for k, v in start.items() if k in self.robot.lower})
        self.lighting: Lighting = lighting(scene.location)
        self.atlas = TextureAtlas()
        self.truth_recorder = TruthRecorder()
        self.entities: dict[int, Entity] = {}
        self._static: list[Part] = []
        self._build_static()
        for part in self._static:
            part.texel = texel_sizes(part.mesh, self.atlas.size(self.atlas.add(part.texture)))
        self.objects: dict[str, _Object] = {}
        for o in scene.objects:
            self._add_object(o)
        self.spills: dict[str, _SpillState] = {}
        for s in scene.debris:
            half = np.asarray(self.scene.table(s.table).spec.size) / 2
            self.spills[s.name] = _SpillState(s, self._entity(s.name, "debris", s.kind, "debris"), half)
        self._robot_ids = {shape.link: self._entity(shape.link, "robot", None, "robot")
                           for shape in self.robot.shapes if shape.link not in UNSEEN_LINKS}
        self.base = SimBase(self, scene.base)
        self.hand = Hand(2.0 * self.robot.upper["gripper_finger_joint"])
        self.vacuum = SimVacuum(self)
        self.camera = SimCamera(self, color_size, color_visibility=color_visibility)
        self.laser = SimLaser(self)
        self._nozzle_prev: np.ndarray | None = None
        self._texels: dict[tuple[int, object], np.ndarray] = {}
        self._robot_meshes = [self._link_mesh(shape) for shape in self.robot.shapes]
        self._spill_parts: dict[str, tuple[int, Part]] = {}
        self._casters = 0            # bumped whenever something that casts a shadow on a table moves
        self._light_maps: tuple[tuple, LightMaps] | None = None
        self._geometry: SceneGeometry | None = None
        self._geometry_key = None
        self._dirty = True
        self._changes = 0            # bumped whenever something but the robot moved (objects, debris)
        self._contact: tuple[int, SceneGeometry] | None = None
        self._thread: threading.Thread | None = None
        self._running = threading.Event()
        self.step(0.0)

    # ---------------------------------------------------------------- building
    def _entity(self, name, kind, item, material) -> int:
        i = len(self.entities) + 1
        self.entities[i] = Entity(i, name, kind, item, material)
        return i

    def table_frame(self, name: str) -> np.ndarray:
        """Pose (4x4) of a table's top surface centre: x along its length, z up."""
        t = self.scene.table(name)
        return se2(*t.pose, z=t.spec.height)

    def _build_static(self) -> None:
        sx, sy, h = self.scene.room
        floor_id = self._entity("floor", "room", None, "floor")
        floor_tex = catalogue.Texture("speckle", ((150, 130, 110), (120, 100, 85), (175, 160, 140)), seed=3,
                                      size=(512, 512), extra=(("density", 0.08),))
        self._static.append(Part(floor_id, box((sx, sy, 0.02), "top").transformed(se2(0, 0, 0, -0.02)),
                                 MATERIALS["floor"], floor_tex))
        wall_id = self._entity("walls", "room", None, "wall")
        wall_tex = catalogue.Texture("plain", ((225, 222, 212),), seed=4, size=(64, 64), extra=(("grain", 0.03),))
        t = 0.05
        for cx, cy, wx, wy in ((sx / 2 + t / 2, 0, t, sy + 2 * t), (-sx / 2 - t / 2, 0, t, sy + 2 * t),
                               (0, sy / 2 + t / 2, sx, t), (0, -sy / 2 - t / 2, sx, t)):
            self._static.append(Part(wall_id, box((wx, wy, h)).transformed(se2(cx, cy, 0)), MATERIALS["wall"], wall_tex))
        for k, tp in enumerate(self.scene.tables):
            spec = tp.spec
            tid = self._entity(tp.name, "table", tp.kind, spec.material)
            frame = self.table_frame(tp.name)
            top = box((spec.size[0], spec.size[1], spec.thickness), "top")
            self._static.append(Part(tid, top.transformed(frame @ se2(0, 0, 0, -spec.thickness)),
                                     MATERIALS[spec.material], spec.texture, support=k))
            lx, ly = spec.size[0] / 2 - 0.04 - spec.leg / 2, spec.size[1] / 2 - 0.04 - spec.leg / 2
            legs = Mesh.concat([box((spec.leg, spec.leg, spec.height - spec.thickness)).transformed(se2(x, y, 0))
                                for x in (-lx, lx) for y in (-ly, ly)])
            self._static.append(Part(tid, legs.transformed(se2(*tp.pose)), MATERIALS["robot_metal"], (70, 70, 75)))
        for b in self.scene.bins:
            spec = b.spec
            bid = self._entity(b.name, "bin", b.kind, "plastic")
            self._static.append(Part(bid, spec.mesh().transformed(se2(*b.position, 0)), MATERIALS["plastic"], spec.color))

    def _add_object(self, placement) -> None:
        item = placement.spec
        iid = self._entity(placement.name, "object", item.name, item.material)
        if placement.table is not None:
            pose = self.table_frame(placement.table) @ se2(*placement.pose)
        else:
            pose = from_pos_quat(placement.position, placement.orientation)
        self.objects[placement.name] = _Object(placement.name, item, iid, pose, placement.table)

    # ---------------------------------------------------------------- robot
    def joint_positions(self) -> dict[str, float]:
        """The measured joint positions: the source's, with the fingers stopped by a held object."""
        with self.lock:
            q = dict(self.joints.joint_positions())
            if self.hand.held is not None:
                q["gripper_finger_joint"] = self.hand.width / 2
            return q

    def gripper_obstruction(self) -> float | None:
        """How far the finger joint can close (m), or None when nothing is between the fingers."""
        return None if self.hand.held is None else self.hand.width / 2

    def holding_torques(self) -> dict[str, float]:
        """Torque (N m, in the joint's positive direction) each arm joint exerts to hold the held object still.

        The object's weight (``mass``) acts at its centre, carried by the tool; nothing held, no torque.
        Only the held object weighs: the arm's own links are weightless, as if its servos were ideal (the
        URDF's arm stretched out needs ~10 N m at the shoulder, over an XM430's 4.1 N m stall torque, so
        its own weight is not simulated).
        """
        with self.lock:
            if self.hand.held is None:
                return dict.fromkeys(ARM, 0.0)
            o = self.objects[self.hand.held]
            v = o.item.mesh().vertices
            centre = inverse(self.base_pose_matrix()) @ o.pose @ np.r_[(v.min(0) + v.max(0)) / 2, 1.0]
            tau = self.robot.balancing_torques(self.joint_positions(), "gripper_tcp", centre[:3],
                                               (0.0, 0.0, -mass(o.item) * GRAVITY))
            return dict(zip(ARM, tau.tolist()))

    def base_pose_matrix(self) -> np.ndarray:
        return se2(*self.base.pose)

    def robot_frames(self) -> dict[str, np.ndarray]:
        return self.robot.frames(self.joint_positions())

    def camera_frames(self, head_link_pose: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """World poses of the two optical frames: from the robot, or from a free head-link pose."""
        f = self.robot_frames()
        if head_link_pose is None:
            wb = self.base_pose_matrix()
            return {k: wb @ f[k] for k in ("tof_optical_frame", "color_optical_frame")}
        head_inv = inverse(f["head_camera_link"])
        return {k: np.asarray(head_link_pose, float) @ head_inv @ f[k] for k in ("tof_optical_frame", "color_optical_frame")}

    def odom_base_matrix(self) -> np.ndarray:
        """Where odometry says the base is (4x4 in the odometry frame): the frame the laser reports in."""
        return se2(*self.base.odom)

    def reported_pose(self, world_pose: np.ndarray) -> np.ndarray:
        """A world pose as the camera reports it: unchanged, or in the odometry frame (``camera_frame="odom"``).

        A robot knows where its camera is only through its odometry; reporting world poses would hand a
        skill the true robot pose, which a real robot never has.
        """
        if self.camera_frame == "world":
            return np.asarray(world_pose, float)
        return self.odom_base_matrix() @ inverse(self.base_pose_matrix()) @ world_pose

    def lamps(self) -> tuple[np.ndarray, np.ndarray]:
        """Lamp positions (world) and powers of the lighting preset, hung relative to the first table."""
        t = self.scene.tables[0]
        centre = np.array([t.pose[0], t.pose[1], t.spec.height])
        pos = np.array([centre + np.asarray(off) for off in self.lighting.lamps], np.float64)
        h2 = np.array([np.dot(off, off) for off in self.lighting.lamps], np.float64)
        return pos, h2 / len(pos)

    def set_location(self, location: int) -> None:
        """Switch the room lighting to paper location 1-5 (colour images only)."""
        with self.lock:
            self.lighting = lighting(location)

    # ---------------------------------------------------------------- objects
    def object_pose(self, name: str) -> np.ndarray:
        return self.objects[name].pose.copy()

    def set_pose(self, name: str, pose: np.ndarray, held: bool = False, table: str | None = None,
                 bin: str | None = None) -> None:
        o = self.objects[name]
        if not (held and o.held):    # a carried object casts no shadow: carrying must not recompute light maps
            self._casters += 1
        o.pose, o.held, o.table, o.bin = np.asarray(pose, float), held, table, bin
        self._dirty = True
        self._changes += 1

    def move_object(self, name: str, at=None, yaw: float = 0.0, table: str | None = None,
                    pose: np.ndarray | None = None) -> None:
        """Stage hand: stand ``name`` at ``at`` = (x, y) on a table, or at a world ``pose`` (4x4)."""
        with self.lock:
            if name not in self.objects:
                raise KeyError(f"no object {name!r}; objects: {', '.join(self.objects)}")
            if self.hand.held == name:
                raise ValueError(f"{name!r} is in the gripper; open it first")
            if pose is not None:
                self.set_pose(name, pose)
                return
            tp = self.scene.table(table)
            check_on_top(tp, at, f"object {name!r}")
            self.set_pose(name, self.table_frame(tp.name) @ se2(at[0], at[1], yaw), table=tp.name)

    def release(self, name: str, velocity: np.ndarray) -> None:
        """Let go of ``name`` with the tool's ``velocity``: it lands where geometry says (``manipulation``)."""
        o = self.objects[name]
        speed = float(np.linalg.norm(velocity))
        v = velocity if speed >= THROW_SPEED else np.zeros(3)
        size = o.item.size
        kind, where, xy = landing(self, o.pose[:3, 3], v, float(min(size[0], size[1]) / 2), float(size[2]))
        if kind == "bin":
            self.set_pose(name, upright(o.pose, xy, 0.005), bin=where)
        elif kind == "table":
            self.set_pose(name, upright(o.pose, xy, self._support_height(xy, o.pose[2, 3], where)), table=where)
        else:
            self.set_pose(name, upright(o.pose, xy, 0.0))

    def _support_height(self, xy, above: float, table: str) -> float:
        """Height of what is under ``xy`` on a table: the top, or an object standing there (a cup put
        on a plate stands on the plate; one let go over a box stands on the box)."""
        ray = np.array([[xy[0], xy[1], above - 1e-3, 0.0, 0.0, -1.0]], np.float32)
        hit = self.geometry().cast(ray)
        top = self.scene.table(table).spec.height
        g = int(hit["geometry_ids"][0])
        if g != 0xFFFFFFFF and self.entities[int(self.geometry().part_instance[g])].kind == "object":
            return max(top, float(above - 1e-3 - hit["t_hit"][0]))
        return top

    # ---------------------------------------------------------------- stepping
    def step(self, dt: float) -> None:
        """Advance the world by ``dt`` seconds: base motion, gripper and vacuum rules."""
        with self.lock:
            self.time += dt
            self.base.advance(dt)
            q = self.joints.joint_positions()
            frames = self.robot.frames(q)
            wb = self.base_pose_matrix()
            self.hand.update(self, wb @ frames["gripper_tcp"], float(q.get("gripper_finger_joint", 0.0)), dt)
            nozzle = wb @ frames["vacuum_nozzle"]
            if self.vacuum.suction() and vacuum_sweep(self, self._nozzle_prev, nozzle):
                self._dirty = True
                self._changes += 1
            self._nozzle_prev = nozzle

    def start(self, rate: float = 50.0) -> None:
        """Step the world in real time in a background thread until ``stop()``."""
        if self._thread is not None:
            return
        self._running.set()

        def run():
            period, last = 1.0 / rate, _time.monotonic()
            while self._running.is_set():
                _time.sleep(period)
                now = _time.monotonic()
                self.step(now - last)
                last = now

        self._thread = threading.Thread(target=run, name="sim-world", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running.clear()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    # ---------------------------------------------------------------- rendering
    def floor_obstacles(self):
        """2D obstacles for the base: ('low', polygon) legs and walls, ('high', polygon) table tops, ('circle', (c, r)) bins."""
        out = []
        sx, sy, _ = self.scene.room
        for cx, cy, hx, hy in ((sx / 2 + 0.5, 0, 0.5, sy), (-sx / 2 - 0.5, 0, 0.5, sy),
                               (0, sy / 2 + 0.5, sx, 0.5), (0, -sy / 2 - 0.5, sx, 0.5)):
            out.append(("low", np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])))
        for tp in self.scene.tables:
            spec = tp.spec
            f = se2(*tp.pose)

            def rect(cx, cy, hx, hy):
                pts = np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])
                return pts @ f[:2, :2].T + f[:2, 3]

            out.append(("high", rect(0, 0, spec.size[0] / 2, spec.size[1] / 2)))
            lx, ly = spec.size[0] / 2 - 0.04 - spec.leg / 2, spec.size[1] / 2 - 0.04 - spec.leg / 2
            for x in (-lx, lx):
                for y in (-ly, ly):
                    out.append(("low", rect(x, y, spec.leg / 2, spec.leg / 2)))
        for b in self.scene.bins:
            out.append(("circle", (b.position, b.spec.radius)))
        return out

    def _part(self, instance: int, local: Mesh, pose: np.ndarray, optics, texture, shade=None) -> Part:
        """A part from a mesh in its own frame; texel sizes are cached per (mesh, texture): rigid moves keep them."""
        key = (id(local), texture)
        if key not in self._texels:
            self._texels[key] = texel_sizes(local, self.atlas.size(self.atlas.add(texture)))
        return Part(instance, local.transformed(pose), optics, texture, shade, self._texels[key])

    @staticmethod
    def _link_mesh(shape) -> Mesh:
        if shape.shape == "box":
            return box(shape.dims).transformed(se2(0, 0, 0, -shape.dims[2] / 2))
        r, length = shape.dims
        return lathe([(0, 0), (r, 0), (r, length), (0, length)], 20).transformed(se2(0, 0, 0, -length / 2))

    def _robot_parts(self, q) -> list[Part]:
        wb = self.base_pose_matrix()
        parts = []
        for shape, local, pose in zip(self.robot.shapes, self._robot_meshes, self.robot.shape_poses(q)):
            if shape.link in UNSEEN_LINKS:
                continue
            color = tuple(int(255 * c) for c in shape.color)
            optics = MATERIALS["robot_metal" if max(shape.color) > 0.6 else "robot_plastic"]
            parts.append(self._part(self._robot_ids[shape.link], local, wb @ pose, optics, color))
        return parts

    def _spill_part(self, s: _SpillState) -> Part | None:
        """The spill's remaining particles as one part (cached until the vacuum takes some)."""
        keep = s.alive
        if not keep.any():
            return None
        left = int(keep.sum())
        if s.name in self._spill_parts and self._spill_parts[s.name][0] == left:
            return self._spill_parts[s.name][1]
        p = {k: v[keep] for k, v in s.p.items()}
        spec = catalogue.item(s.kind, catalogue.DebrisKind)
        sides = 6
        mesh = flakes(np.c_[p["centres"], np.zeros(len(p["sizes"]))], p["sizes"], p["heights"], p["yaws"], sides)
        optics = Material(s.kind, nir=spec.nir, ink_nir=0.0)
        support = [t.name for t in self.scene.tables].index(s.table)
        part = Part(s.instance, mesh.transformed(self.table_frame(s.table)), optics, spec.color,
                    shade=np.repeat(p["shades"], sides).astype(np.float32), support=support)
        part.texel = texel_sizes(part.mesh, self.atlas.size(self.atlas.add(part.texture)))
        self._spill_parts[s.name] = (left, part)
        return part

    def geometry(self) -> SceneGeometry:
        """The ray-cast scene of the world as it is now (rebuilt only when something visible moved)."""
        with self.lock:
            q = self.joint_positions()
            key = (tuple(np.round(self.base.pose, 9)),
                   tuple(sorted((k, round(v, 9)) for k, v in q.items() if k not in HEAD_JOINTS)))
            if self._dirty or key != self._geometry_key or self._geometry is None:
                parts = list(self._static)
                for o in self.objects.values():
                    parts.append(self._part(o.instance, o.item.mesh(), o.pose, o.item.optics, o.item.texture))
                for s in self.spills.values():
                    part = self._spill_part(s)
                    if part is not None:
                        parts.append(part)
                parts.extend(self._robot_parts(q))
                self._geometry = SceneGeometry(parts, self.atlas)
                self._geometry_key, self._dirty = key, False
            return self._geometry

    def contact_geometry(self) -> SceneGeometry:
        """The ray-cast scene without the robot: what closing fingers can touch.

        Rebuilt only when an object or debris changed, not when the robot moves, so that checking a
        grasp at every step while the fingers close costs a ray cast, not a scene rebuild.
        """
        with self.lock:
            if self._contact is None or self._contact[0] != self._changes:
                parts = list(self._static)
                for o in self.objects.values():
                    parts.append(self._part(o.instance, o.item.mesh(), o.pose, o.item.optics, o.item.texture))
                for s in self.spills.values():
                    part = self._spill_part(s)
                    if part is not None:
                        parts.append(part)
                self._contact = (self._changes, SceneGeometry(parts, self.atlas))
            return self._contact[1]

    def light_maps(self) -> LightMaps:
        """Shadow light maps of the tables (``shadows``), recomputed when a caster or the lighting changed."""
        with self.lock:
            key = (self._casters, self.lighting.location)
            if self._light_maps is None or self._light_maps[0] != key:
                scene = o3d.t.geometry.RaycastingScene()
                casters = [p.mesh for p in self._static] + [
                    o.item.mesh().transformed(o.pose) for o in self.objects.values() if not o.held and not o.bin]
                for mesh in casters:
                    tm = o3d.t.geometry.TriangleMesh()
                    tm.vertex.positions = o3d.core.Tensor(mesh.vertices)
                    tm.triangle.indices = o3d.core.Tensor(mesh.triangles)
                    scene.add_triangles(tm)
                tables = [(self.table_frame(t.name), t.spec.size) for t in self.scene.tables]
                self._light_maps = (key, LightMaps(scene, tables, self.lamps()[0]))
            return self._light_maps[1]

    # ---------------------------------------------------------------- truth
    def ground_truth(self) -> GroundTruth:
        """The true state of the world, for tests and benchmarks only: skills must never read it."""
        with self.lock:
            objs = []
            for o in self.objects.values():
                table_pose = None
                if o.table is not None:
                    local = inverse(self.table_frame(o.table)) @ o.pose
                    table_pose = (float(local[0, 3]), float(local[1, 3]), yaw_of(local))
                it = o.item
                objs.append(ObjectTruth(o.name, it.name, it.kind, it.category, it.material, it.burnable, o.instance,
                                        o.pose.copy(), o.table, table_pose, o.held, o.bin))
            debris = []
            for s in self.spills.values():
                c = s.p["centres"][s.alive]
                if len(c):
                    bt = (float(c[:, 0].min()), float(c[:, 1].min()), float(c[:, 0].max()), float(c[:, 1].max()))
                    w = s.world_xy(self.table_frame(s.table))[s.alive]
                    bw = (float(w[:, 0].min()), float(w[:, 1].min()), float(w[:, 0].max()), float(w[:, 1].max()))
                else:
                    bt = bw = None
                debris.append(DebrisTruth(s.name, s.kind, s.table, s.instance, int(s.alive.sum()), s.initial,
                                          float(s.footprints[s.alive].sum()), float(s.footprints.sum()), bt, bw))
            return GroundTruth(self.time, tuple(float(v) for v in self.base.pose), tuple(objs), tuple(debris),
                               dict(self.entities), self.truth_recorder, self.token)
