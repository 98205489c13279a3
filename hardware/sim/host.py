"""The simulated robot as a whole stack in one process (``tablebot sim serve``).

A ``SimHost`` runs what a real robot would, with the world standing in for
the physical parts:

- the ``World`` (camera poses in the odometry frame, stamps in UNIX time),
  stepped in real time on a thread;
- its arm, head and gripper joints are the present positions of an
  in-process Dynamixel emulator (``hardware.emulator.Emulator`` is the
  world's joint source); the world's gripper obstruction goes into the
  emulator's finger servo (``set_joint_obstacle``), so the servo stalls on a
  held object and the hardware node reports ``holding`` from its current,
  and the held object's weight into the arm servos' loads (``set_load``,
  ``hardware.sim.load``), so the node reports it in the arm's effort;
- the hardware node as a child process on the emulator's pty
  (``NodeProcess``: the SDK must not share the emulator's process). It is
  the Zenoh hub, listening on ``listen``, and runs without a vacuum output:
  the world's nozzle is served instead (``docs/hardware.md``, Vacuum);
- ``DeviceServer``s for the camera, laser, base and vacuum, in a client
  session of that hub, and the liveliness token ``alive/sim``;
- for simulation tooling only, the stage and truth queryables
  (``hardware.sim.stage``; ``docs/zenoh.md``, "Simulation only").

The truth can also carry the goal positions the emulated servos received
(``goals_since``), so a test in another process can check what the node
commanded on the bus.

Start-up order matters: the endpoint is checked first (a taken port is an
error before anything starts), the camera renders once before the token is
declared (the first render compiles the shading kernels), and shutdown
stops the node while the emulator still answers, so its arm stops smoothly
on a live bus.
"""

from __future__ import annotations

import collections
import json
import logging
import math
import re
import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import zenoh

from hardware.dynamixel import controltable as ct
from hardware.dynamixel import servomap as servomap_module
from hardware.emulator import Emulator
from hardware.emulator.packet import Packet
from hardware.interfaces import LaserScan, Odometry, SensorFrame
from hardware.node.devices import DeviceServer
from hardware.node.process import NodeProcess
from hardware.zenoh.keys import Keys
from hardware.zenoh.session import DEFAULT_ENDPOINT, SessionError, open_session

from . import stage
from .load import arm_currents, current_noise
from .scene import Scene
from .world import HEAD, STOW, World

log = logging.getLogger("tablebot.sim.host")

GOAL_ADDRESS = ct.field("goal_position").address
FINGER = "gripper_finger_joint"
LOAD_PERIOD = 0.02           # s between arm load updates: fresh noise often enough to average, few emulator locks


class HostError(RuntimeError):
    """The simulated robot could not start; the message says what to change."""


def check_endpoint_free(endpoint: str) -> None:
    """Raise HostError if something already listens on a ``tcp/HOST:PORT`` endpoint."""
    match = re.fullmatch(r"tcp/([^:]+):(\d+)", endpoint)
    if match is None:
        return
    host, port = match.group(1), int(match.group(2))
    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # as Zenoh's listener: TIME_WAIT is fine
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise HostError(f"cannot listen on {endpoint}: {exc.strerror.lower()} (another `tablebot sim serve`, "
                            "hardware node or router runs there?); stop it or choose another --listen") from None


def start_ticks(servo_map: servomap_module.ServoMap, scene: Scene) -> dict[int, int]:
    """Where the emulated servos stand at power-on: the world's start pose (the arm stowed)."""
    start = {**STOW, **HEAD, **scene.joints}
    ticks = {}
    for s in servo_map.servos:
        if s.joint in start:
            lo, hi = s.position_limits
            ticks[s.id] = s.to_ticks(min(max(float(start[s.joint]), lo), hi))
    return ticks


class GoalLog:
    """The goal positions the emulated servos received, per joint, as (UNIX time, joint units)."""

    def __init__(self, servo_map: servomap_module.ServoMap, keep: int = 8192):
        self.map = servo_map
        self._lock = threading.Lock()
        self._log = {s.joint: collections.deque(maxlen=keep) for s in servo_map.servos}

    def on_packet(self, _t: float, packet: Packet) -> None:
        """An emulator listener (its thread): keep goal-position writes, single or sync."""
        if not packet.crc_ok:
            return
        p = packet.params
        if packet.instruction == ct.Instruction.SYNC_WRITE and len(p) >= 4:
            address, size = ct.unpack(p, 0, 2), ct.unpack(p, 2, 2)
            blocks = [(p[i], p[i + 1:i + 1 + size]) for i in range(4, len(p) - size, size + 1)]
        elif packet.instruction == ct.Instruction.WRITE and len(p) >= 2:
            address, size = ct.unpack(p, 0, 2), len(p) - 2
            blocks = [(packet.id, p[2:])]
        else:
            return
        if address != GOAL_ADDRESS or size != 4:
            return
        stamp = time.time()
        with self._lock:
            for dxl_id, data in blocks:
                if dxl_id in self.map.ids:
                    servo = self.map.by_id(dxl_id)
                    self._log[servo.joint].append((stamp, servo.to_joint(ct.unpack(data, 0, 4, signed=True))))

    def since(self, t: float) -> dict[str, list[list[float]]]:
        with self._lock:
            return {joint: [[round(s, 6), round(v, 6)] for s, v in entries if s >= t]
                    for joint, entries in self._log.items()}


# The served devices reach the current world through the host, so a restaged world is served at once.
class _Camera:
    def __init__(self, host: SimHost):
        self.host = host

    def capture(self) -> SensorFrame:
        return self.host.world.camera.capture()


class _Laser:
    def __init__(self, host: SimHost):
        self.host = host

    def scan(self) -> LaserScan:
        return self.host.world.laser.scan()


class _Base:
    def __init__(self, host: SimHost):
        self.host = host

    def command_velocity(self, vx: float, vy: float, wz: float) -> None:
        self.host.world.base.command_velocity(vx, vy, wz)

    def stop(self) -> None:
        self.host.world.base.stop()

    def odometry(self) -> Odometry:
        return self.host.world.base.odometry()


class _Vacuum:
    def __init__(self, host: SimHost):
        self.host = host

    def set_suction(self, on: bool) -> None:
        self.host.world.vacuum.set_suction(on)

    def suction(self) -> bool:
        return self.host.world.vacuum.suction()


class SimHost:
    """World + emulator + hardware node + device servers + stage hand (see the module doc)."""

    def __init__(self, scene: Scene, *, listen: str = DEFAULT_ENDPOINT, rate: float = 100.0, seed: int = 0,
                 slip_probability: float = 0.0, robot: str = "tablebot", node_timeout: float = 60.0):
        if not 1.0 <= rate <= 1000.0:
            raise HostError(f"the world's stepping rate must be within 1-1000 Hz, got {rate}")
        if not 0.0 <= slip_probability <= 1.0:
            raise HostError(f"slip probability must be within [0, 1], got {slip_probability}")
        self.scene, self.listen, self.rate, self.robot = scene, listen, float(rate), robot
        self.seed, self.slip_probability, self.node_timeout = int(seed), float(slip_probability), node_timeout
        self.keys = Keys(robot)
        self.map = servomap_module.for_robot(robot)
        self.lock = threading.RLock()        # held while the world steps or is replaced
        self.world: World | None = None
        self.emulator: Emulator | None = None
        self.node: NodeProcess | None = None
        self.session: zenoh.Session | None = None
        self.goals = GoalLog(self.map)
        self.stagehand = stage.Stagehand(self)
        self._servers: list[DeviceServer] = []
        self._entities: list = []
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sim stage")
        self._stepping = threading.Event()
        self._stepper: threading.Thread | None = None
        self._obstruction: float | None = None
        self._current_noise = current_noise(self.seed)
        self._load_at = -math.inf
        self._closed = False

    # ------------------------------------------------------------ life cycle
    def start(self) -> SimHost:
        """Bring the whole stack up; HostError (everything started so far stopped again) if it cannot."""
        check_endpoint_free(self.listen)
        try:
            self._start()
        except BaseException:
            self.close()
            raise
        return self

    def _start(self) -> None:
        self.emulator = Emulator(servo_map=self.map, positions=start_ticks(self.map, self.scene))
        self.emulator.add_listener(self.goals.on_packet)
        port = self.emulator.start()
        self.world = self.build_world(self.scene)
        self.world.time = time.time()
        self.world.camera.capture()                      # compiles the shading kernels on a fresh checkout
        self._stepping.set()
        self._stepper = threading.Thread(target=self._step_loop, name="sim world", daemon=True)
        self._stepper.start()
        try:
            self.node = NodeProcess(port, self.listen, robot=self.robot).start(timeout=self.node_timeout)
        except RuntimeError as exc:
            lines = [line for line in str(exc).splitlines() if line.startswith("error:")]
            raise HostError(f"the hardware node did not start: {lines[-1][7:] if lines else exc}") from None
        try:
            self.session = open_session("client", connect=[self.listen])
        except SessionError as exc:
            raise HostError(str(exc)) from None
        s = self.session
        self._servers = [DeviceServer(s, self.robot, "camera", _Camera(self), kinds=["camera"]),
                         DeviceServer(s, self.robot, "laser", _Laser(self), kinds=["laser"]),
                         DeviceServer(s, self.robot, "base", _Base(self), kinds=["base"]),
                         DeviceServer(s, self.robot, "vacuum", _Vacuum(self), kinds=["vacuum"])]
        self._entities = [
            s.declare_queryable(stage.stage_key(self.robot), lambda q: self._pool.submit(self._on_stage, q)),
            s.declare_queryable(stage.truth_key(self.robot), lambda q: self._pool.submit(self._on_truth, q)),
        ]
        self._entities.append(s.liveliness().declare_token(self.keys.alive("sim")))

    def close(self) -> None:
        """Stop everything started, newest first: token and servers, the node (on a live bus), the emulator."""
        if self._closed:
            return
        self._closed = True
        for entity in reversed(self._entities):
            try:
                entity.undeclare()
            except zenoh.ZError:
                pass
        for server in self._servers:
            server.close()
        self._pool.shutdown(wait=True)
        if self.session is not None:
            self.session.close()
        if self.node is not None:
            self.node.stop()
        self._stepping.clear()
        if self._stepper is not None:
            self._stepper.join(timeout=2.0)
        if self.emulator is not None:
            self.emulator.stop()

    def __enter__(self) -> SimHost:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------ the world
    def build_world(self, scene: Scene) -> World:
        """A world of ``scene`` whose joints are the emulated servos (also for the stage hand)."""
        return World(scene, joints=self.emulator, seed=self.seed, slip_probability=self.slip_probability,
                     camera_frame="odom")

    def replace_world(self, world: World) -> None:
        with self.lock:
            world.time = self.world.time
            self.world = world
            self._couple()

    def _step_loop(self) -> None:
        period = 1.0 / self.rate
        last = time.monotonic()
        complained = 0.0
        while self._stepping.is_set():
            time.sleep(period)
            now = time.monotonic()
            try:
                with self.lock:
                    self.world.step(now - last)
                    self._couple()
            except Exception:            # a bug must not freeze the world silently; say so once a second
                if now - complained > 1.0:
                    complained = now
                    log.exception("stepping the simulated world failed")
            last = now

    def _couple(self) -> None:
        """The world's held object is the finger servo's obstacle (it stalls there and squeezes) and
        the arm servos' load (a fresh noisy reading every ``LOAD_PERIOD`` of world time)."""
        obstruction = self.world.gripper_obstruction()
        if obstruction != self._obstruction:
            self.emulator.set_joint_obstacle(FINGER, lower=obstruction)
            self._obstruction = obstruction
        if self.world.time - self._load_at >= LOAD_PERIOD:
            self._load_at = self.world.time
            for joint, amps in arm_currents(self.world, self._current_noise).items():
                servo = self.map.by_joint(joint)   # the load is in tick direction, the node reports joint direction
                self.emulator.set_load(servo.id, math.copysign(1.0, servo.joint_per_tick) * amps)

    # ------------------------------------------------------------ stage and truth (worker thread)
    @staticmethod
    def _request(query: zenoh.Query) -> dict:
        raw = query.payload.to_bytes() if query.payload is not None else b""
        if not raw:
            return {}
        request = json.loads(raw)
        if not isinstance(request, dict):
            raise ValueError(f"expected a JSON object, got {type(request).__name__}")
        return request

    @staticmethod
    def _reply(query: zenoh.Query, answer: dict, schema: str) -> None:
        query.reply(query.key_expr, json.dumps(answer).encode(), encoding=stage.encoding(schema))
        query.drop()

    def _on_stage(self, query: zenoh.Query) -> None:
        try:
            answer = self.stagehand.handle(self._request(query))
        except Exception as exc:         # noqa: BLE001 - the caller gets the reason, the log the traceback
            log.exception("stage request failed")
            answer = {"v": stage.VERSION, "ok": False, "error": f"{type(exc).__name__}: {exc}"}
        self._reply(query, answer, stage.STAGE_SCHEMA)

    def _on_truth(self, query: zenoh.Query) -> None:
        try:
            request = self._request(query)
            answer = self.stagehand.truth()
            if request.get("goals_since") is not None:
                answer["servo_goals"] = self.goals.since(float(request["goals_since"]))
        except Exception as exc:         # noqa: BLE001
            log.exception("truth request failed")
            query.reply_err(f"sim truth: {type(exc).__name__}: {exc}".encode())
            query.drop()
            return
        self._reply(query, answer, stage.TRUTH_SCHEMA)
