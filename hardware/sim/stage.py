"""The stage hand: setting scenes up and reading the truth of a running simulated robot (tooling only).

Benchmarks, the demo and tests need to do what an experimenter does between
trials, and to score what the robot did, without stopping the robot:

- **stage**: ``load(scene)`` starts a fresh episode in another scene (the
  robot is carried to the scene's start pose and its odometry restarts; the
  arm stays where its servos are); ``mess(seed)`` applies
  ``generate.mess(scene, seed)`` to the world *as it is now* (objects that
  the mess leaves alone keep their exact poses, spills keep what the vacuum
  left, the robot stays where it is and its odometry goes on); ``move(name,
  at=(x, y), yaw, table)`` or ``move(name, pose=4x4)`` stands an object
  somewhere. Each returns the truth afterwards.
- **truth**: the ground truth as a JSON-able dict (below): objects with their
  poses, tables and bins, debris remaining, the true and the odometry base
  pose, the joint positions.

Skills must never use either: a skill that does passes in simulation and
fails on the robot.

Two implementations with the same methods and results: :class:`Stagehand`
works in process on anything holding a world (``hardware.sim.lockstep.Lockstep``,
``hardware.sim.host.SimHost``); :class:`StageClient` calls the two
queryables a ``tablebot sim serve`` process declares (``docs/zenoh.md``,
"Simulation only")::

    stage = StageClient(link)                 # a hardware.clients.Link to the sim
    stage.mess(seed=3)
    truth = stage.truth()
    [o["bin"] for o in truth["objects"] if o["kind"] == "rubbish"]

Truth, version 1: ``stamp`` (s, the world's clock), ``scene``, ``location``,
``base_pose`` (true x, y, yaw in the world), ``odometry`` (x, y, yaw in the
odometry frame), ``joints`` ({joint: rad or m}), ``held`` (object name or
null), ``tables`` ([{name, kind, pose: [x, y, yaw], size: [x, y], height}]),
``bins`` ([{name, kind, position: [x, y], accepts: burnable or unburnable}]), ``objects``
([{name, item, kind, category, material, burnable, position: [x, y, z],
orientation: [qx, qy, qz, qw], table, table_pose: [x, y, yaw] or null,
held, bin}]), ``debris`` ([{name, kind, table, particles, initial, area,
initial_area (m^2 the particles cover), box_table: [x0, y0, x1, y1] or null}]),
``debris_remaining`` (the area left / the area spilt, over all spills; 0
without debris) and ``debris_particles_remaining`` (the same counted in
particles, which weighs a fine powder's many grains over a few flakes). A served truth may add
``servo_goals`` when asked (``SimHost``).
"""

from __future__ import annotations

import copy
import json
import logging
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import zenoh

from . import generate
from .catalogue import BinKind, item
from .kinematics import MIMIC
from .poses import inverse, to_pos_quat, yaw_of
from .scene import ObjectPlacement, Scene, SceneError
from .world import World

log = logging.getLogger("tablebot.sim.stage")

VERSION = 1
STAGE_SCHEMA = "tablebot.SimStage"
TRUTH_SCHEMA = "tablebot.SimTruth"


def stage_key(robot: str = "tablebot") -> str:
    return f"tablebot/{robot}/sim/stage"


def truth_key(robot: str = "tablebot") -> str:
    return f"tablebot/{robot}/sim/truth"


def encoding(schema: str) -> zenoh.Encoding:
    return zenoh.Encoding.APPLICATION_JSON.with_schema(f"{schema}/v{VERSION}")


class StageError(RuntimeError):
    """A stage request that could not be done; the message says why."""


class WorldHolder(Protocol):
    """What the stage hand works on: a running world it may replace (Lockstep, SimHost)."""

    world: World
    lock: Any

    def build_world(self, scene: Scene) -> World: ...
    def replace_world(self, world: World) -> None: ...


# ------------------------------------------------------------------ truth
def _r(values, nd: int = 6) -> list[float]:
    return [round(float(v), nd) for v in values]


def truth_dict(world: World) -> dict:
    """The ground truth of ``world`` as plain JSON-able data (the module doc lists the fields)."""
    with world.lock:
        truth = world.ground_truth()
        objects = []
        for o in truth.objects:
            position, quaternion = to_pos_quat(o.pose)
            objects.append({"name": o.name, "item": o.item, "kind": o.kind, "category": o.category,
                            "material": o.material, "burnable": bool(o.burnable), "position": _r(position),
                            "orientation": _r(quaternion), "table": o.table,
                            "table_pose": None if o.table_pose is None else _r(o.table_pose),
                            "held": bool(o.held), "bin": o.bin})
        debris = [{"name": d.name, "kind": d.kind, "table": d.table, "particles": int(d.particles),
                   "initial": int(d.initial), "area": round(d.area, 8), "initial_area": round(d.initial_area, 8),
                   "box_table": None if d.box_table is None else _r(d.box_table)}
                  for d in truth.debris]
        spilt = sum(d.initial_area for d in truth.debris)
        grains = sum(d["initial"] for d in debris)
        return {
            "v": VERSION, "stamp": float(world.time), "scene": world.scene.name,
            "location": int(world.lighting.location),
            "base_pose": _r(truth.base_pose), "odometry": _r(world.base.odom),
            "joints": {k: round(float(v), 6) for k, v in world.joint_positions().items() if k not in MIMIC},
            "held": world.hand.held,
            "tables": [{"name": t.name, "kind": t.kind, "pose": _r(t.pose), "size": _r(t.spec.size),
                        "height": float(t.spec.height)} for t in world.scene.tables],
            "bins": [{"name": b.name, "kind": b.kind, "position": _r(b.position),
                      "accepts": item(b.kind, BinKind).accepts} for b in world.scene.bins],
            "objects": objects, "debris": debris,
            "debris_remaining": sum(d.area for d in truth.debris) / spilt if spilt else 0.0,
            "debris_particles_remaining": sum(d["particles"] for d in debris) / grains if grains else 0.0,
        }


# ------------------------------------------------------------------ staging
def current_scene(world: World) -> Scene:
    """The world as it stands now, as a scene: objects where they are, the robot at its true pose."""
    objects = []
    for o in world.objects.values():
        if o.table is not None and o.bin is None:
            local = inverse(world.table_frame(o.table)) @ o.pose
            objects.append(ObjectPlacement(o.name, o.item.name, table=o.table,
                                           pose=(float(local[0, 3]), float(local[1, 3]), yaw_of(local))))
        else:
            position, quaternion = to_pos_quat(o.pose)
            objects.append(ObjectPlacement(o.name, o.item.name, position=tuple(map(float, position)),
                                           orientation=tuple(map(float, quaternion))))
    s = world.scene
    return Scene(name=s.name, location=int(world.lighting.location), room=s.room,
                 base=tuple(float(v) for v in world.base.pose), tables=copy.deepcopy(s.tables),
                 bins=copy.deepcopy(s.bins), objects=objects, debris=copy.deepcopy(s.debris), seed=s.seed)


def _carry_robot_state(old: World, new: World) -> None:
    """What belongs to the robot, not the scene: suction, camera exposure."""
    new.vacuum.set_suction(old.vacuum.suction())
    new.camera.integration_time = old.camera.integration_time


class Stagehand:
    """Stage operations on a running world, in process (the module doc says what each does)."""

    def __init__(self, holder: WorldHolder):
        self.holder = holder

    @staticmethod
    def _not_holding(world: World) -> None:
        if world.hand.held is not None:
            raise StageError(f"{world.hand.held!r} is in the gripper; open the gripper before staging a scene")

    def load(self, scene: Scene | str | Path) -> dict:
        """A fresh episode in ``scene`` (a Scene, a shipped scene's name or a YAML file)."""
        scene = scene if isinstance(scene, Scene) else Scene.load(scene)
        h = self.holder
        with h.lock:
            old = h.world
            self._not_holding(old)
            new = h.build_world(scene)
            _carry_robot_state(old, new)
            h.replace_world(new)
            return truth_dict(new)

    def mess(self, seed: int, graspable: bool = False) -> dict:
        """``generate.mess`` applied to the world as it is now; the robot stays where it is."""
        h = self.holder
        with h.lock:
            old = h.world
            self._not_holding(old)
            before = current_scene(old)
            messed = generate.mess(before, int(seed), graspable=bool(graspable))
            placed = {o.name: o for o in before.objects}
            moved = {o.name for o in messed.objects if o.name in placed and o.pose != placed[o.name].pose}
            new = h.build_world(messed)
            for name, o in old.objects.items():          # untouched objects keep their exact state
                if name not in moved:
                    new.set_pose(name, o.pose, table=o.table, bin=o.bin)
            for name, spill in old.spills.items():       # what the vacuum took stays taken
                new.spills[name].alive = spill.alive.copy()
            new.base = old.base                          # the same base: pose, odometry and its drift go on
            new.base.world = new
            _carry_robot_state(old, new)
            h.replace_world(new)
            return truth_dict(new)

    def move(self, name: str, at=None, yaw: float = 0.0, table: str | None = None,
             pose: np.ndarray | None = None) -> dict:
        """Stand ``name`` at ``at`` = (x, y) on a table (its frame) at ``yaw``, or at a world ``pose`` (4x4)."""
        if at is None and pose is None:
            raise StageError(f"say where to move {name!r}: at=(x, y) on a table, or pose=4x4 in the world")
        h = self.holder
        with h.lock:
            world = h.world
            try:
                world.move_object(name, at=at, yaw=yaw, table=table,
                                  pose=None if pose is None else np.asarray(pose, float))
            except (KeyError, ValueError) as exc:
                raise StageError(exc.args[0] if exc.args else str(exc)) from exc
            return truth_dict(world)

    def truth(self) -> dict:
        with self.holder.lock:
            return truth_dict(self.holder.world)

    def handle(self, request: dict) -> dict:
        """Answer one request of the stage protocol (what the stage queryable receives)."""
        try:
            if request.get("v", VERSION) != VERSION:
                raise StageError(f"stage request version {request.get('v')} is not understood (version {VERSION})")
            action = request.get("action")
            if action == "load":
                truth = self.load(Scene.from_yaml(str(request.get("scene", "")), source="<stage load>"))
            elif action == "mess":
                truth = self.mess(int(request["seed"]), bool(request.get("graspable", False)))
            elif action == "move":
                pose = request.get("pose")
                truth = self.move(str(request["object"]), at=request.get("at"), yaw=float(request.get("yaw", 0.0)),
                                  table=request.get("table"), pose=None if pose is None else np.array(pose, float))
            else:
                raise StageError(f"unknown stage action {action!r}; actions: load, mess, move")
        except (StageError, SceneError) as exc:
            return {"v": VERSION, "ok": False, "error": str(exc)}
        except (KeyError, TypeError, ValueError) as exc:
            return {"v": VERSION, "ok": False, "error": f"malformed {request.get('action')} request: "
                    f"{type(exc).__name__}: {exc}"}
        return {"v": VERSION, "ok": True, "error": "", "truth": truth}


class StageClient:
    """The stage hand of a ``tablebot sim serve`` process, over Zenoh (the same methods as :class:`Stagehand`).

    ``link`` is a ``hardware.clients.Link`` to the simulated robot (``hardware.clients.connect(...).link``).
    Raises :class:`StageError` with the server's reason, ``hardware.clients.NodeAbsent`` when no sim serves.
    """

    def __init__(self, link, timeout: float = 30.0):
        self.link, self.timeout = link, timeout
        robot = link.keys.robot
        self._stage, self._truth = stage_key(robot), truth_key(robot)

    def _get(self, key: str, request: dict) -> dict:
        session = self.link.require_session()
        if not self.link.alive("sim"):
            self.link.wait_alive("sim", min(self.timeout, 2.0))
        replies = list(session.get(key, payload=json.dumps(request).encode(), timeout=self.timeout,
                                   encoding=encoding(STAGE_SCHEMA if key == self._stage else TRUTH_SCHEMA)))
        for reply in replies:
            if reply.ok is None:
                raise StageError(f"{key}: {reply.err.payload.to_string()}")
            answer = json.loads(reply.ok.payload.to_bytes())
            if answer.get("v") != VERSION:
                raise StageError(f"{key}: answer version {answer.get('v')} is not understood (version {VERSION})")
            return answer
        raise StageError(f"{key}: no answer within {self.timeout} s (is `tablebot sim serve` running?)")

    def _stage_request(self, request: dict) -> dict:
        answer = self._get(self._stage, {"v": VERSION, **request})
        if not answer.get("ok"):
            raise StageError(answer.get("error") or "stage request refused")
        return answer["truth"]

    def load(self, scene: Scene | str | Path) -> dict:
        scene = scene if isinstance(scene, Scene) else Scene.load(scene)     # file errors surface here
        return self._stage_request({"action": "load", "scene": scene.to_yaml()})

    def mess(self, seed: int, graspable: bool = False) -> dict:
        return self._stage_request({"action": "mess", "seed": int(seed), "graspable": bool(graspable)})

    def move(self, name: str, at=None, yaw: float = 0.0, table: str | None = None, pose=None) -> dict:
        request = {"action": "move", "object": name, "yaw": float(yaw), "table": table,
                   "at": None if at is None else [float(v) for v in at],
                   "pose": None if pose is None else np.asarray(pose, float).tolist()}
        return self._stage_request(request)

    def truth(self, goals_since: float | None = None) -> dict:
        """The truth; with ``goals_since`` (a truth ``stamp``) also the servo goals written since then."""
        request = {"v": VERSION} if goals_since is None else {"v": VERSION, "goals_since": float(goals_since)}
        return self._get(self._truth, request)
