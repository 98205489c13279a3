"""Lockstep: the simulated robot's devices in process, driven in virtual time.

``Lockstep(scene)`` builds a ``World`` (camera poses in the odometry frame)
and devices that implement the Protocols of ``hardware.interfaces`` on it:
``arm`` and ``head`` (JointGroup), ``gripper``, ``vacuum``, ``base``,
``camera``, ``laser``, ``estop``, and a ``clock`` (``now()``, ``sleep(s)``).
They answer like the Zenoh clients of the full stack (same methods, same
``CommandRefused`` reasons, same motion states), because the joint groups
and the gripper are the hardware node's own controllers
(``hardware.node.group``, ``hardware.node.gripper``) evaluated on the
virtual clock: trajectories are checked against ``servos.yaml`` and followed
on the node's Hermite interpolation, streams are clamped and shaped,
``stop()`` brakes smoothly, the stream watchdog (0.1 s) and the base
watchdog (0.5 s) act in robot time, the e-stop refuses motion until
released.

**Time.** One clock, ``world.time``, advances three ways:

- *racing*: while an open-loop motion is under way (a trajectory or a
  smooth stop, a gripper motion) or someone waits on the clock
  (``clock.sleep``, ``Motion.wait``), a stepper thread advances the world in
  ``step`` (5 ms) increments as fast as the CPU allows: a 4 s arm motion
  takes milliseconds of wall time. Sleeps end exactly at their deadline, a
  ``Motion.wait`` at the step its motion ended: time stands still until the
  waiting thread has resumed.
- *live*: while only closed-loop motion is commanded (a held base velocity,
  a streamed arm setpoint), time follows the wall clock, in ``step``
  increments, because the outcome depends on when the software sends its
  next command: a navigation loop paced by ``clock.sleep`` races through
  its sleeps and runs at real speed while it computes, as on the robot.
- *idle*: nothing physical pending: time follows the wall clock (the robot
  stands while software thinks), in one jump.

That is ``timing="wall"``. The default, ``timing="repeatable"``, takes
software to think in no time: outside racing the clock stands still (the
wall time is still accounted as idle), so a closed-loop controller's
commands land on the same robot times under any load, and a run repeats
exactly (with the planners' budgets counted in work, ``planning.budget``).

``clock.robot_time()`` is the sum of ``clock.motion_time()`` (racing and
live) and ``clock.idle_time()`` (idle), its parts (``clock.accounting()``
reads all three at one instant): the benchmark's honest robot time. Devices
stamp with ``world.time``, so stamps and ``clock.now()`` agree.

**Surprises.** Servos are ideal (the measured position is the command: no
lag; no current but the gripper's squeeze and the held object's weight,
which the arm servos feel as the torque it costs each joint, with a
reading's noise, ``hardware.sim.load``; the arm's own weight is not felt,
the head's effort is zero); a held base velocity races
with everything else while a trajectory runs; several threads sleeping at
once are served in deadline order, so only one control loop at a time is
deterministic. There are no bus faults.

The executive's runner ticks on wall time: pass ``Runner(...,
clock=lockstep.clock.runner_clock())``, whose ``now()`` is this clock and
whose ``sleep`` is a wall sleep.
"""

from __future__ import annotations

import itertools
import logging
import math
import threading
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from hardware.clients.link import CommandRefused
from hardware.clients.joints import HeadClient
from hardware.dynamixel import servomap as servomap_module
from hardware.interfaces import JointState, LaserScan, Odometry, SensorFrame, Trajectory
from hardware.node.config import NodeConfig
from hardware.node.gripper import GripperController
from hardware.node.group import GroupController
from hardware.zenoh import messages as m

from .load import arm_currents, current_noise
from .scene import Scene
from .world import World

log = logging.getLogger("tablebot.sim.lockstep")

STEP = 0.005                 # s of robot time per stepper increment
TIMINGS = ("repeatable", "wall")
BASE_WATCHDOG = 0.5          # s, as hardware.node.devices.DeviceServer
FINAL = ("succeeded", "stopped", "aborted")
_FRICTION_A = 0.03           # the gripper servo's current while it moves (as the emulator's)
_CLIENT = "lockstep"


class Lockstep:
    """A world and the robot's controllers under one lock, on a virtual clock (see the module doc)."""

    def __init__(self, scene: Scene, *, seed: int = 0, slip_probability: float = 0.0,
                 servo_map: servomap_module.ServoMap | None = None, node_config: NodeConfig | None = None,
                 step: float = STEP, color_size: tuple[int, int] = (640, 480), timing: str = "repeatable"):
        if not 0.0 < step <= 0.05:
            raise ValueError(f"the lockstep step must be within (0, 0.05] s, got {step}")
        if timing not in TIMINGS:
            raise ValueError(f"lockstep timing must be one of {', '.join(TIMINGS)}, got {timing!r}")
        self.repeatable = timing == "repeatable"
        self.map = servo_map or servomap_module.for_robot()
        self.cfg = node_config or NodeConfig()
        self.step = float(step)
        self._world_options = {"seed": seed, "slip_probability": slip_probability, "color_size": color_size,
                               "camera_frame": "odom"}
        self.lock = threading.RLock()
        self.cond = threading.Condition(self.lock)
        self.world = World(scene, **self._world_options)
        self.current_noise = current_noise(seed)
        self.joints = self.world.joints            # DirectJoints, kept across restaged worlds
        self.groups: dict[str, GroupController] = {}
        for name in self.map.groups:
            servos = self.map.group(name)
            if any(s.is_gripper for s in servos):
                continue
            self.groups[name] = GroupController(name, servos, watchdog_s=self.cfg.watchdog_s,
                                                start_tolerance=self.cfg.start_tolerance,
                                                acceleration_tolerance=self.cfg.acceleration_tolerance)
        finger = next(s for s in self.map.servos if s.is_gripper)
        self.gripper = GripperController(finger, closed_margin=self.cfg.gripper_closed_margin,
                                         holding_fraction=self.cfg.gripper_holding_fraction,
                                         default_force=self.cfg.gripper_default_force)
        self.finger = _FingerServo(finger, self.world.joint_positions()[finger.joint])
        q = self.world.joint_positions()
        for g in self.groups.values():
            g.freeze(np.array([q[s.joint] for s in g.servos]), self.world.time)
        self.gripper.goal_width = 2.0 * self.finger.travel
        self.estop: tuple[str, str] | None = None
        self.on_estop: list[Callable[[str], None]] = []
        self.motions: dict[str, m.MotionStatus] = {}      # latest status of every motion id
        self.gripper_motion = ""
        self.base_command = np.zeros(3)
        self._base_command_at = 0.0
        self._waiters: list[tuple[float, Callable[[], bool]]] = []     # (deadline, done) of each wait
        self.motion_time = 0.0
        self.idle_time = 0.0
        self._wall_mark = time.monotonic()
        self._running = True
        self._thread = threading.Thread(target=self._run, name="lockstep stepper", daemon=True)
        self._thread.start()
        self.clock = LockstepClock(self)
        self.devices = {
            "arm": LockstepJoints(self, "arm"), "head": LockstepHead(self, "head"),
            "gripper": LockstepGripper(self), "vacuum": LockstepVacuum(self), "base": LockstepBase(self),
            "camera": LockstepCamera(self), "laser": LockstepLaser(self), "estop": LockstepEStop(self),
            "clock": self.clock,
        }

    def close(self) -> None:
        with self.cond:
            self._running = False
            self.cond.notify_all()
        self._thread.join(timeout=5.0)

    # ------------------------------------------------------------- staging
    def build_world(self, scene: Scene) -> World:
        """A world of ``scene`` with this robot's options and joints (for the stage hand)."""
        return World(scene, joints=self.joints, **self._world_options)

    def replace_world(self, world: World) -> None:
        """Continue with ``world`` (a restaged scene): the clock goes on, the arm stays where it is."""
        with self.cond:
            self.catch_up()
            world.time = self.world.time
            self.world = world
            self.cond.notify_all()

    # --------------------------------------------------------------- clock
    def catch_up(self) -> None:
        """Account the wall time since the last step: live motion in steps, idle time in one jump
        (repeatable timing: all of it idle, the clock standing).

        While the stepper races, it alone advances time (wall time spent racing is not robot time).
        """
        now = time.monotonic()
        elapsed, self._wall_mark = now - self._wall_mark, now
        if elapsed <= 0.0 or self._held() or self._racing():
            return
        if self.repeatable:
            self.idle_time += elapsed
        elif self._live():
            self.motion_time += elapsed
            while elapsed > 1e-9:
                dt = min(self.step, elapsed)
                self._advance(dt)
                elapsed -= dt
        else:
            self.idle_time += elapsed
            self._advance(elapsed)

    def now(self) -> float:
        with self.cond:
            self.catch_up()
            return self.world.time

    def wait_until(self, done: Callable[[], bool], timeout: float | None) -> bool:
        """Race the clock until ``done()`` or ``timeout`` s of robot time passed; returns ``done()``."""
        with self.cond:
            self.catch_up()
            if done():
                return True
            waiter = (math.inf if timeout is None else self.world.time + max(0.0, timeout), done)
            self._waiters.append(waiter)
            self.cond.notify_all()
            try:
                while self._running and not done() and self.world.time < waiter[0] - 1e-9:
                    self.cond.wait()
            finally:
                self._waiters.remove(waiter)
            self._wall_mark = time.monotonic()      # the wait ended at its robot time: waking up took none
            return done()

    def _waiting(self) -> list[float]:
        """Deadlines of the waits still pending."""
        return [deadline for deadline, done in self._waiters if self.world.time < deadline - 1e-9 and not done()]

    def _held(self) -> bool:
        """A wait has ended (its deadline or its condition) but its thread has not taken the lock yet:
        time stands still until it has, so that it returns at exactly the robot time it ended."""
        return len(self._waiting()) < len(self._waiters)

    def _racing(self) -> bool:
        if self._waiting():
            return True
        open_loop = any(g.mode in ("trajectory", "stopping") for g in self.groups.values()) \
            or self.finger.moving or self._gripper_running()
        # repeatable: a closed-loop command held meanwhile would move by however long the software
        # takes to look again, so the clock waits for it to
        return open_loop and not (self.repeatable and self._live())

    def _live(self) -> bool:
        return bool(self.base_command.any()) or any(g.mode == "stream" for g in self.groups.values())

    def _gripper_running(self) -> bool:
        last = self.motions.get(self.gripper_motion) if self.gripper_motion else None
        return last is not None and last.state not in FINAL

    def _run(self) -> None:
        """The stepper: races while something open-loop is pending, otherwise sleeps until it is."""
        while True:
            with self.cond:
                if not self._running:
                    return
                self.catch_up()
                if self._held():
                    self.cond.wait(0.001)
                    continue
                if not self._racing():
                    self.cond.wait(self.step if self._live() and not self.repeatable else None)
                    continue
                deadlines = self._waiting()
                dt = min([self.step, *(d - self.world.time for d in deadlines)])
                if dt > 1e-9:
                    self._advance(dt)
                    self.motion_time += dt
                self._wall_mark = time.monotonic()      # wall time spent racing is not robot time
                self.cond.notify_all()
            time.sleep(0)                               # let the woken threads take the lock

    def _advance(self, dt: float) -> None:
        """One step of robot time: controllers at t + dt, joints set, the world stepped."""
        world = self.world
        t = world.time + dt
        for g in self.groups.values():
            g.watchdog(t, set())
            q = g.command(t)
            self.joints.set_positions({s.joint: float(v) for s, v in zip(g.servos, q)})
        self.finger.advance(dt, self.gripper.goal_travel(), self.gripper.goal_current, world.gripper_obstruction())
        self.joints.set_positions({self.finger.servo.joint: self.finger.travel})
        if self.base_command.any() and t - self._base_command_at > BASE_WATCHDOG:
            self._set_base(np.zeros(3))
        world.step(dt)
        measured = world.joint_positions()[self.finger.servo.joint]
        self.gripper.update(measured, self.finger.velocity, self.finger.current, self.finger.moving)
        self._drain()

    def _drain(self) -> None:
        """Motion statuses from the controllers' outboxes (what the node would publish), newest kept."""
        for source in (*self.groups.values(), self.gripper):
            for status in source.outbox:
                old = self.motions.get(status.id)
                if old is None or old.state not in FINAL or status.state in FINAL:
                    self.motions[status.id] = status
            source.outbox.clear()
        if len(self.motions) > 256:                  # forget the oldest finished motions, as the clients do
            for key in [k for k, v in self.motions.items() if v.state in FINAL][:128]:
                del self.motions[key]

    # ---------------------------------------------------------- commands
    def refusal(self) -> str | None:
        if self.estop:
            return (f"e-stop engaged by {self.estop[0] or 'unknown'} ({self.estop[1] or 'no reason'}); "
                    "release it explicitly (tablebot hw release) before commanding motion")
        return None

    def _set_base(self, command: np.ndarray) -> None:
        self.base_command = np.asarray(command, float)
        self.world.base.command_velocity(*self.base_command)

    def engage(self, source: str, reason: str) -> None:
        with self.cond:
            self.catch_up()
            if self.estop is not None:
                return
            self.estop = (source, reason)
            now = self.world.time
            q = self.world.joint_positions()
            for g in self.groups.values():
                g.freeze(np.array([q[s.joint] for s in g.servos]), now, f"e-stop: {reason or source}")
            self.gripper.freeze(2.0 * self.finger.travel)
            self._set_base(np.zeros(3))
            self.world.vacuum.set_suction(False)
            self._drain()
            self.cond.notify_all()
            callbacks = list(self.on_estop)
        for callback in callbacks:
            callback(f"e-stop engaged by {source or 'unknown'}: {reason or 'no reason'}")

    def release(self) -> bool:
        with self.cond:
            self.catch_up()
            was, self.estop = self.estop, None
            return was is not None


class _FingerServo:
    """The gripper servo, ideal but for its speed: it moves at its velocity limit and stalls on an object.

    Stalled against the world's obstruction (the held object) it squeezes with the goal current, so
    the node's gripper controller judges ``holding`` exactly as it does from the real servo.
    """

    def __init__(self, servo, travel: float):
        self.servo = servo
        self.travel = float(travel)
        self.velocity = 0.0
        self.current = 0.0
        self.moving = False

    def advance(self, dt: float, goal: float | None, goal_current: float, obstruction: float | None) -> None:
        start = self.travel
        if goal is not None:
            lo, hi = self.servo.position_limits
            goal = min(max(goal, lo), hi)
            reach = self.servo.velocity_limit * dt
            self.travel = start + max(-reach, min(reach, goal - start))
        blocked = obstruction is not None and goal is not None and goal < obstruction and self.travel <= obstruction
        if blocked:
            self.travel = obstruction
        self.velocity = (self.travel - start) / dt if dt > 0 else 0.0
        self.moving = not blocked and goal is not None and abs(goal - self.travel) > 1e-9
        self.current = -goal_current if blocked else (
            math.copysign(_FRICTION_A, self.velocity) if abs(self.velocity) > 1e-9 else 0.0)


# --------------------------------------------------------------------- devices
class LockstepMotion:
    """Implements ``hardware.interfaces.Motion`` like ``hardware.clients.MotionHandle``, in robot time."""

    def __init__(self, ls: Lockstep, motion_id: str, stop: Callable[[str], None] | None = None,
                 warnings: list[str] | None = None):
        self._ls, self.id, self._stop = ls, motion_id, stop
        self.warnings = warnings or []

    def _status(self) -> m.MotionStatus | None:
        return self._ls.motions.get(self.id)

    @property
    def state(self) -> str:
        status = self._status()
        return status.state if status else "running"

    @property
    def reason(self) -> str:
        status = self._status()
        return status.reason if status else ""

    @property
    def progress(self) -> float:
        status = self._status()
        return status.progress if status else 0.0

    def done(self) -> bool:
        self._ls.now()
        return self.state in FINAL

    def wait(self, timeout: float | None = None) -> str:
        """The final state; TimeoutError if still running after ``timeout`` s of robot time."""
        if not self._ls.wait_until(lambda: self.state in FINAL, timeout):
            raise TimeoutError(f"motion {self.id} still {self.state} after {timeout} s")
        return self.state

    def stop(self, reason: str = "") -> None:
        if self._stop is not None:
            self._stop(reason)

    def __repr__(self) -> str:
        return f"LockstepMotion({self.id!r}, {self.state}{', ' + self.reason if self.reason else ''})"


class LockstepJoints:
    """A joint group (``JointGroup``), with the extras of ``hardware.clients.JointGroupClient``."""

    def __init__(self, ls: Lockstep, group: str):
        self._ls, self.group = ls, group
        self._g = ls.groups[group]
        self._seq = itertools.count(1)
        self._clamp_logged = 0.0

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(s.joint for s in self._g.servos)

    def limits(self) -> list[m.JointLimits]:
        return [m.JointLimits(name=s.joint, id=s.id, unit="rad", lower=s.position_limits[0],
                              upper=s.position_limits[1], velocity=s.velocity_limit,
                              acceleration=s.acceleration_limit, stop_deceleration=s.stop_deceleration,
                              current=s.current_limit) for s in self._g.servos]

    def state(self) -> JointState:
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            q = ls.world.joint_positions()
            v = self._g.v.copy()
            load = arm_currents(ls.world, ls.current_noise) if self.group == "arm" else {}
            return JointState(stamp=ls.world.time, names=self.joint_names,
                              position=np.array([q[n] for n in self.joint_names]), velocity=v,
                              effort=np.array([load.get(n, 0.0) for n in self.joint_names]),
                              moving=np.abs(v) > 1e-4)

    def moving(self) -> bool:
        return bool(self.state().moving.any())

    def stream(self, positions, velocities=None) -> None:
        """One setpoint of a stream; ignored while the e-stop is engaged (as by the node)."""
        names = list(self.joint_names)
        positions = [float(x) for x in positions]
        if len(positions) != len(names) or (velocities is not None and len(velocities) != len(names)):
            raise ValueError(f"{self.group}: give {len(names)} positions (and velocities): {', '.join(names)}")
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            if ls.refusal():
                return
            msg = m.Setpoint(names=names, position=positions,
                             velocity=None if velocities is None else [float(x) for x in velocities],
                             client=_CLIENT, seq=next(self._seq), stamp=ls.world.time)
            notes = self._g.setpoint(msg, ls.world.time)
            ls._drain()
            ls.cond.notify_all()
        if notes and time.monotonic() - self._clamp_logged > 1.0:
            self._clamp_logged = time.monotonic()
            log.warning("%s setpoint clamped: %s", self.group, "; ".join(notes))

    def follow(self, trajectory: Trajectory, timeout: float | None = None) -> LockstepMotion:
        """Start a trajectory, checked whole like the node does; CommandRefused with its reasons."""
        motion_id = trajectory.id or f"{self.group}-{next(self._seq)}"
        msg = m.Trajectory(
            id=motion_id, names=list(trajectory.names), times=[float(t) for t in trajectory.times],
            positions=np.asarray(trajectory.positions, float).tolist(),
            velocities=None if trajectory.velocities is None else np.asarray(trajectory.velocities, float).tolist())
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            refusal = ls.refusal()
            if refusal:
                raise CommandRefused(refusal)
            errors, warnings = self._g.trajectory(msg, ls.world.time)
            if errors:
                raise CommandRefused(f"trajectory {msg.id or '(no id)'} refused: " + "; ".join(errors))
            ls._drain()
            ls.cond.notify_all()
        return LockstepMotion(ls, motion_id, stop=self.stop, warnings=warnings)

    def stop(self, reason: str = "") -> None:
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            self._g.stop(reason or "stop requested", ls.world.time)
            ls.cond.notify_all()


class LockstepHead(LockstepJoints):
    # the Zenoh head client's own path (a cubic in time), so both profiles turn the head alike
    look = HeadClient.look


class LockstepGripper:
    """The gripper (``Gripper``), with the extras of ``hardware.clients.GripperClient``."""

    def __init__(self, ls: Lockstep):
        self._ls = ls

    def _command(self, action: str, width: float | None = None, force: float | None = None) -> LockstepMotion:
        msg = m.GripperCommand(action=action, width=width, force=force)
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            refusal = ls.refusal()
            if refusal:
                raise CommandRefused(refusal)
            try:
                motion_id, warnings = ls.gripper.command(msg)
            except ValueError as exc:
                raise CommandRefused(str(exc)) from exc
            ls.gripper_motion = motion_id
            ls._drain()
            ls.cond.notify_all()
        return LockstepMotion(ls, motion_id, warnings=warnings)

    def open(self, width: float | None = None) -> LockstepMotion:
        return self._command("open", width=width)

    def close(self, force: float | None = None) -> LockstepMotion:
        return self._command("close", force=force)

    def move(self, width: float) -> LockstepMotion:
        return self._command("move", width=width)

    def state(self) -> m.GripperState:
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            state = ls.gripper.state()
            state.stamp = ls.world.time
            return state

    def width(self) -> float:
        return self.state().width

    def holding(self) -> bool:
        return self.state().holding


class LockstepBase:
    """The base (``Base``): held velocity commands, stopped by a 0.5 s watchdog and by the e-stop."""

    def __init__(self, ls: Lockstep):
        self._ls = ls

    def command_velocity(self, vx: float, vy: float, wz: float) -> None:
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            if ls.refusal():
                return                                  # dropped, as the device server drops it
            ls._set_base(np.array([vx, vy, wz], float))
            ls._base_command_at = ls.world.time
            ls.cond.notify_all()

    def stop(self) -> None:
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            ls._set_base(np.zeros(3))

    def odometry(self) -> Odometry:
        with self._ls.cond:
            self._ls.catch_up()
            return self._ls.world.base.odometry()


class LockstepVacuum:
    def __init__(self, ls: Lockstep):
        self._ls = ls

    def set_suction(self, on: bool) -> None:
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            if on and ls.refusal():
                raise CommandRefused("vacuum: e-stop engaged; release it through the hardware node "
                                     "(tablebot hw release)")
            ls.world.vacuum.set_suction(on)

    def suction(self) -> bool:
        with self._ls.cond:
            return self._ls.world.vacuum.suction()


class LockstepCamera:
    def __init__(self, ls: Lockstep):
        self._ls = ls

    def capture(self) -> SensorFrame:
        with self._ls.cond:
            self._ls.catch_up()
            return self._ls.world.camera.capture()


class LockstepLaser:
    def __init__(self, ls: Lockstep):
        self._ls = ls

    def scan(self) -> LaserScan:
        with self._ls.cond:
            self._ls.catch_up()
            return self._ls.world.laser.scan()


class LockstepEStop:
    """The latching e-stop (``EmergencyStop``): engaging halts every motion and reaches ``on_estop``."""

    def __init__(self, ls: Lockstep, source: str = "lockstep"):
        self._ls, self.source = ls, source
        self.warnings: list[str] = []

    def engage(self, reason: str = "") -> None:
        self._ls.engage(self.source, reason)

    def release(self, reason: str = "") -> None:
        self.warnings = [] if self._ls.release() else ["the e-stop was not engaged"]

    def engaged(self) -> bool:
        return self._ls.estop is not None


class RobotTime(NamedTuple):
    robot: float              # s since the start: motion + idle
    motion: float             # s with something physical pending
    idle: float               # s of wall time with nothing pending


class LockstepClock:
    """Robot time: ``now()``, ``sleep(s)`` (races the world through it), and the robot-time accounting."""

    def __init__(self, ls: Lockstep):
        self._ls = ls

    def now(self) -> float:
        return self._ls.now()

    def sleep(self, seconds: float) -> None:
        self._ls.wait_until(lambda: False, max(0.0, float(seconds)))

    def robot_time(self) -> float:
        """Seconds of robot time since the start: ``motion_time() + idle_time()``."""
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            return ls.motion_time + ls.idle_time

    def motion_time(self) -> float:
        """Robot time spent with something physical pending (a motion, a held command, a sleep)."""
        with self._ls.cond:
            self._ls.catch_up()
            return self._ls.motion_time

    def idle_time(self) -> float:
        """Wall time in which nothing physical was pending (the robot standing while software thinks)."""
        with self._ls.cond:
            self._ls.catch_up()
            return self._ls.idle_time

    def accounting(self) -> RobotTime:
        """The three figures at one instant (separate calls each account the wall time in between)."""
        ls = self._ls
        with ls.cond:
            ls.catch_up()
            return RobotTime(ls.motion_time + ls.idle_time, ls.motion_time, ls.idle_time)

    def runner_clock(self) -> RunnerClock:
        """The clock to give ``executive.Runner(..., clock=...)``: this time, wall-clock tick sleeps."""
        return RunnerClock(self)


class RunnerClock:
    """The runner's clock protocol (``now()``, ``sleep(seconds, wake_event)``) on lockstep time.

    Ticks are spaced in wall time (a wall sleep, woken early by a control), so a tree does not spin
    through virtual time; what the run records is robot time, motion and idle (the world's clock
    stands while software thinks in repeatable timing, this one does not: ticks and a tree's waits come
    due). While a motion races, one tick period of wall time spans more robot time: the runner counts
    those ticks as overruns.
    """

    def __init__(self, clock: LockstepClock):
        self._clock = clock

    def now(self) -> float:
        return self._clock.robot_time()

    def sleep(self, seconds: float, wake: threading.Event) -> None:
        if seconds > 0:
            wake.wait(seconds)

