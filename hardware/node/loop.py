"""The control loop: the one thread that owns the bus, and the safety rules it applies each cycle.

Every period (4 ms at 250 Hz) the loop reads every servo's state, checks
for faults, asks each joint group and the gripper for its command, clamps
it, writes all goals in one sync write and publishes the joint states.
Between cycles it sleeps on an event: a new streamed setpoint or an e-stop
wakes it, and it writes the affected goals at once instead of at the next
period, so a command reaches the bus in about the time the bus needs.

Safety, whatever clients send (they only ever talk to the group and gripper
controllers, under the loop's lock):

- **Limits**: commands are clamped into the position limits here, a last
  time, whatever mode produced them; velocity is capped by the shaping and,
  as a second bound, by each servo's Profile Velocity.
- **E-stop** (latching): every group freezes where it stands (goal = present
  position, and profile acceleration 0 makes the servos stop at once), or
  torque goes off (``estop_mode: torque_off``); the vacuum stops. Only
  :meth:`release_estop` ends it, and nothing moves until a new command.
- **Faults**: a latched hardware error (alert bit), a servo silent for
  ``servo_timeout_s`` or a current above its limit for ``overcurrent_s``
  stops every group smoothly and refuses motion until the cause is gone;
  each is reported with the servo id, the joint and the error.
- **Watchdog**: in each group (see :mod:`hardware.node.group`).

The loop knows nothing of Zenoh: it hands messages to a ``publish(kind,
message)`` callable and runs bus jobs (torque, reboot) queued by the node.
"""

from __future__ import annotations

import collections
import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hardware.dynamixel import controltable as ct
from hardware.dynamixel.bus import Bus, BusError
from hardware.dynamixel.configure import configure, ram_targets, torque_on
from hardware.dynamixel.servomap import ServoMap
from hardware.node.config import NodeConfig
from hardware.node.gripper import GripperController
from hardware.node.group import GroupController
from hardware.zenoh.messages import Event, Fault, JointState, LoopStats, NodeStatus

log = logging.getLogger("tablebot.hw")

Publish = Callable[[str, object], None]
_REFRESH = 50


class StartupError(RuntimeError):
    """The node cannot take the bus: missing servos, wrong models, configuration refused."""


@dataclass
class Present:
    position: float = 0.0
    velocity: float = 0.0
    effort: float = 0.0
    moving: bool = False
    fresh: bool = False
    alert: bool = False
    known: bool = False


class ControlLoop:
    def __init__(self, bus: Bus, servo_map: ServoMap, config: NodeConfig, publish: Publish,
                 on_estop: Callable[[], None] | None = None) -> None:
        self.bus, self.map, self.cfg, self.publish = bus, servo_map, config, publish
        self.on_estop = on_estop
        self.period = 1.0 / config.rate_hz
        self.servos = servo_map.servos
        self.ids = [s.id for s in self.servos]
        self.names = [s.joint for s in self.servos]
        grippers = [s for s in self.servos if s.is_gripper]
        self.gripper = GripperController(
            grippers[0], closed_margin=config.gripper_closed_margin,
            holding_fraction=config.gripper_holding_fraction, default_force=config.gripper_default_force,
        ) if grippers else None
        self.groups: dict[str, GroupController] = {}
        for name in servo_map.groups:
            servos = servo_map.group(name)
            if any(s.is_gripper for s in servos):
                continue
            self.groups[name] = GroupController(
                name, servos, watchdog_s=config.watchdog_s, start_tolerance=config.start_tolerance,
                acceleration_tolerance=config.acceleration_tolerance)
        self.group_of = {s.id: g for g in self.groups.values() for s in g.servos}
        self.present = {i: Present() for i in self.ids}
        self.torque = {i: False for i in self.ids}
        self.hardware_error = {i: 0 for i in self.ids}
        self.faults: dict[tuple[int | None, str], Fault] = {}
        self.estop: tuple[str, str, float] | None = None
        self.gone_clients: set[str] = set()      # client tokens seen and then vanished (dead sessions)
        self.lock = threading.RLock()
        self.wake = threading.Event()
        self._bus_lock = threading.Lock()        # held by whoever talks on the bus
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._estop_pending = False
        self._overcurrent_since: dict[int, float] = {}
        self._express_groups: set[str] = set()
        self._written: dict[int, int] = {}
        self._events: list[Event] = []
        self.command_latency: collections.deque[float] = collections.deque(maxlen=5000)
        self._read_stamp = 0.0
        self._starts = collections.deque(maxlen=2000)
        self._overruns = 0
        self._cycles = 0
        self._seq = 0
        self._last_status = 0.0
        self._diag_index = 0
        self.diagnostics: dict[int, tuple[float, float]] = {}
        self._running = False
        self._thread: threading.Thread | None = None

    # ------------------------------------------------------------ life cycle
    def start(self) -> None:
        """Take the bus (synchronously, so that errors reach the caller) and start cycling."""
        self._startup()
        self._running = True
        self._thread = threading.Thread(target=self._run, name="control loop", daemon=True)
        self._thread.start()

    def shutdown(self, timeout: float = 1.0) -> None:
        """Stop every motion smoothly (the servos keep holding with torque on), then release the bus."""
        if self._thread is None:
            return
        now = time.monotonic()
        with self.lock:
            for g in self.groups.values():
                g.stop("node shutting down", now)
        deadline = now + timeout
        while time.monotonic() < deadline and any(g.mode not in ("hold",) for g in self.groups.values()):
            time.sleep(self.period)
        self._running = False
        self.wake.set()
        self._thread.join(timeout=2.0)
        self._thread = None
        self.bus.close()

    def _startup(self) -> None:
        found = self.bus.scan(self.ids)
        missing = [i for i in self.ids if i not in found]
        if missing:
            joints = ", ".join(f"{i} ({self.map.by_id(i).joint})" for i in missing)
            raise StartupError(
                f"servos {joints} did not answer on {self.bus.port_name} at {self.bus.baud} bit/s; check power, "
                "wiring, ids and baud rate (an emulator needs the same ids and --baud)")
        wrong = [i for i, model in found.items() if model != ct.MODEL_NUMBER]
        if wrong:
            raise StartupError(f"servos {wrong} are not XM430-W350 (model numbers "
                               f"{[found[i] for i in wrong]}, expected {ct.MODEL_NUMBER}); fix the servo map")
        for s in self.servos:
            try:
                changed = configure(self.bus, s, self.map, self.cfg.shutdown_bits(), self.cfg.reconfigure)
            except Exception as exc:
                raise StartupError(str(exc)) from exc
            if changed:
                log.info("servo %d (%s): %s", s.id, s.joint, ", ".join(changed))
        read = self.bus.read_state(self.ids)
        if read.missing:
            raise StartupError(f"servos {read.missing} stopped answering during start-up on {self.bus.port_name}")
        self._take(read)
        for s in self.servos:
            error = self.bus.read(s.id, "hardware_error_status")
            self.hardware_error[s.id] = error
            if error:
                self._fault(s.id, "hardware_error", f"servo {s.id} ({s.joint}) has "
                            f"{', '.join(ct.HardwareError(error).names())} latched; reboot it", time.monotonic())
                continue
            self.torque[s.id] = bool(self.bus.read(s.id, "torque_enable"))
            if self.cfg.torque_on_start and not self.torque[s.id]:
                try:
                    torque_on(self.bus, s)
                except BusError as exc:
                    raise StartupError(str(exc)) from exc
                self.torque[s.id] = True
        now = time.monotonic()
        for g in self.groups.values():
            g.freeze(self._group_present(g), now)
        if self.gripper:
            self.gripper.goal_width = 2.0 * self.present[self.gripper.servo.id].position

    # --------------------------------------------------------- from the node
    def engage_estop(self, source: str, reason: str) -> None:
        with self.lock:
            if self.estop is None:
                self.estop = (source, reason, time.time())
                self._estop_pending = True
        self._now_or_soon()

    def release_estop(self, source: str, reason: str) -> bool:
        """Release a latched e-stop; torque comes back on (holding) if the e-stop switched it off."""
        with self.lock:
            if self.estop is None:
                return False
            was = self.estop
            self.estop = None
        if self.cfg.estop_mode == "torque_off":
            self.submit(lambda: self._torque(True, None), lambda _r, _e: None)
        self._event("info", "estop_released", f"e-stop released by {source or 'unknown'} ({reason or 'no reason'}); "
                    f"it was engaged by {was[0] or 'unknown'}: {was[1] or 'no reason'}")
        return True

    def refusal(self, group: str | None = None) -> str | None:
        """Why a motion command must be refused now, or None."""
        if self.estop:
            return (f"e-stop engaged by {self.estop[0] or 'unknown'} ({self.estop[1] or 'no reason'}); "
                    "release it explicitly (tablebot hw release) before commanding motion")
        if self.faults:
            f = next(iter(self.faults.values()))
            more = f" (+{len(self.faults) - 1} more)" if len(self.faults) > 1 else ""
            return f"node in fault: {f.message}{more}"
        if group is not None:
            ids = [s.id for s in self.map.group(group)]
            off = [i for i in ids if not self.torque[i]]
            if off:
                return f"torque is off on servos {off}; switch it on (tablebot hw torque on)"
        return None

    def submit(self, job: Callable[[], object], done: Callable[[object, BaseException | None], None]) -> None:
        """Run ``job`` on the loop thread (it may use the bus), then ``done(result, error)``."""
        self._jobs.put((job, done))
        self.wake.set()

    def express(self, group: str) -> None:
        """A new streamed setpoint for ``group``: write it at once, between cycles."""
        with self.lock:
            self._express_groups.add(group)
        self._now_or_soon()

    def _now_or_soon(self) -> None:
        """Write express commands from the caller's thread if the bus is free, else wake the loop.

        Writing here saves a thread hand-over (a scheduling delay of its own on a loaded machine);
        when a read is in progress the loop writes right after it.
        """
        if self._thread is not None and self._bus_lock.acquire(blocking=False):
            try:
                self._express()
            except BusError as exc:
                self._fault(None, "bus", f"servo bus {self.bus.port_name}: {exc}", time.monotonic())
            finally:
                self._bus_lock.release()
        else:
            self.wake.set()

    # ------------------------------------------------------------------- run
    def _run(self) -> None:
        next_t = time.monotonic()
        while self._running:
            try:
                with self._bus_lock:
                    self._cycle()
                    self._run_jobs()
            except BusError as exc:
                self._lost_cycle()
                self._fault(None, "bus", f"servo bus {self.bus.port_name}: {exc}", time.monotonic())
                time.sleep(0.05)
            except Exception:       # a bug must not leave the arm streaming blind: stop and say why
                log.exception("control loop error")
                self._lost_cycle()
                self._fault(None, "internal", "internal error in the control loop (see the node's log)",
                            time.monotonic())
                time.sleep(0.05)
            try:
                self._publish_cycle()              # outside the bus lock: express writes need not wait
            except Exception:
                log.exception("publishing failed")
            next_t += self.period
            now = time.monotonic()
            if now > next_t:
                self._overruns += 1
                next_t = now
            while self._running:
                remaining = next_t - time.monotonic()
                if remaining <= 0:
                    break
                if self.wake.wait(remaining):
                    self.wake.clear()
                    try:
                        with self._bus_lock:
                            self._express()
                            self._run_jobs()
                    except BusError as exc:
                        self._fault(None, "bus", f"servo bus {self.bus.port_name}: {exc}", time.monotonic())

    def _lost_cycle(self) -> None:
        """A cycle that read nothing: what clients see is marked stale."""
        with self.lock:
            for p in self.present.values():
                p.fresh = False

    def _cycle(self) -> None:
        self._starts.append(time.monotonic())
        self._cycles += 1
        read = self.bus.read_state(self.ids)
        now = time.monotonic()
        with self.lock:
            if read.readings and (None, "bus") in self.faults:
                self._clear_fault(None, "bus", "the bus answers again")
            self._read_stamp = read.stamp
            self._take(read)
            self._check(read, now)
            if self._estop_pending:
                self._apply_estop(now)
            for g in self.groups.values():
                g.watchdog(now, self.gone_clients)
            goals = self._goals(now)
            self._express_groups.clear()
        self._write(goals)
        self._latency_done()
        if self._cycles % self.cfg.diagnostics_every == 0:
            self._read_diagnostics()

    def _express(self) -> None:
        now = time.monotonic()
        with self.lock:
            if self._estop_pending:
                self._apply_estop(now)
                goals = self._goals(now)
            else:
                groups = [self.groups[g] for g in self._express_groups if g in self.groups]
                goals = self._goals(now, groups)
            self._express_groups.clear()
        if goals:
            self._write(goals)
        self._latency_done()

    def _run_jobs(self) -> None:
        while True:
            try:
                job, done = self._jobs.get_nowait()
            except queue.Empty:
                return
            try:
                result, error = job(), None
            except BaseException as exc:      # reported to the caller of submit()
                result, error = None, exc
            done(result, error)

    # ---------------------------------------------------------------- steps
    def _take(self, read) -> None:
        for p in self.present.values():
            p.fresh = False
        for dxl_id, r in read.readings.items():
            s = self.map.by_id(dxl_id)
            p = self.present[dxl_id]
            p.position = s.to_joint(r.position)
            p.velocity = s.velocity_to_joint(r.velocity)
            p.effort = s.current_to_amps(r.current)
            p.moving, p.alert, p.fresh, p.known = r.moving, r.alert, True, True
        if self.gripper:
            gid = self.gripper.servo.id
            p = self.present[gid]
            self.gripper.update(p.position, p.velocity, p.effort, p.moving)

    def _check(self, read, now: float) -> None:
        for dxl_id, r in read.readings.items():
            s = self.map.by_id(dxl_id)
            if r.alert and not self.hardware_error[dxl_id]:
                try:
                    error = self.bus.read(dxl_id, "hardware_error_status")
                    self.torque[dxl_id] = bool(self.bus.read(dxl_id, "torque_enable"))
                except BusError:
                    error = 0
                if error:
                    self.hardware_error[dxl_id] = error
                    names = ", ".join(ct.HardwareError(error).names())
                    off = "" if self.torque[dxl_id] else "; its torque is off"
                    self._fault(dxl_id, "hardware_error", f"servo {dxl_id} ({s.joint}): {names}{off}; "
                                f"reboot it (tablebot hw reboot {dxl_id})", now)
            if not s.is_gripper:
                over = abs(self.present[dxl_id].effort) > s.current_limit
                if over:
                    since = self._overcurrent_since.setdefault(dxl_id, now)
                    if now - since >= self.cfg.overcurrent_s and (dxl_id, "overcurrent") not in self.faults:
                        self._fault(dxl_id, "overcurrent", f"servo {dxl_id} ({s.joint}) draws "
                                    f"{self.present[dxl_id].effort:+.2f} A, above its limit {s.current_limit} A for "
                                    f"{self.cfg.overcurrent_s} s (collision or overload?)", now)
                else:
                    self._overcurrent_since.pop(dxl_id, None)
                    if abs(self.present[dxl_id].effort) < 0.9 * s.current_limit:
                        self._clear_fault(dxl_id, "overcurrent", "current back within its limit")
        for dxl_id in read.missing:
            since = self.bus.missing_since(dxl_id) or now
            if now - since >= self.cfg.servo_timeout_s and (dxl_id, "missing") not in self.faults:
                s = self.map.by_id(dxl_id)
                self._fault(dxl_id, "missing", f"servo {dxl_id} ({s.joint}) has not answered for "
                            f"{now - since:.2f} s; check its cable and power", now)
        for dxl_id in read.returned:
            if (dxl_id, "missing") in self.faults:
                self._recover(dxl_id, now)

    def _recover(self, dxl_id: int, now: float) -> None:
        """A silent servo answers again; if it lost power its RAM is reset: restore it, holding where it is."""
        s = self.map.by_id(dxl_id)
        try:
            torque = bool(self.bus.read(dxl_id, "torque_enable"))
            if not torque and self.torque[dxl_id]:
                for name, value in ram_targets(s).items():
                    self.bus.write(dxl_id, name, value)
                torque_on(self.bus, s)
                self._written.pop(dxl_id, None)
            if self.gripper and dxl_id == self.gripper.servo.id:
                self.gripper.current_dirty = True
        except BusError as exc:
            self._event("warning", "recover_failed", f"servo {dxl_id} ({s.joint}) answers again but could not be "
                        f"restored: {exc}", dxl_id)
            return
        group = self.group_of.get(dxl_id)
        if group:
            group.freeze(self._group_present(group), now)
        self._clear_fault(dxl_id, "missing", "answers again; holding its position")

    def _apply_estop(self, now: float) -> None:
        self._estop_pending = False
        source, reason, _ = self.estop
        for g in self.groups.values():
            # where the joints are now, not where they were at the last read: no step back to brake
            q = self._group_present(g) + self._group_velocity(g) * max(0.0, now - self._read_stamp)
            g.freeze(q, now, f"e-stop: {reason or source}")
        if self.gripper:
            self.gripper.freeze(2.0 * self.present[self.gripper.servo.id].position)
        if self.cfg.estop_mode == "torque_off":
            self.bus.write_group("torque_enable", {i: 0 for i in self.ids})
            for i in self.ids:
                self.torque[i] = False
        if self.on_estop:
            self.on_estop()
        self._event("error", "estop", f"e-stop engaged by {source or 'unknown'}: {reason or 'no reason'} "
                    f"({'holding position' if self.cfg.estop_mode == 'hold' else 'torque off'})")

    def _goals(self, now: float, groups=None) -> dict[int, int]:
        goals = {}
        for g in (self.groups.values() if groups is None else groups):
            q = g.command(now)
            for s, value in zip(g.servos, q):
                if self.torque[s.id]:
                    goals[s.id] = s.to_ticks(value)
        if self.gripper and groups is None:
            travel = self.gripper.goal_travel()
            gid = self.gripper.servo.id
            if travel is not None and self.torque[gid]:
                goals[gid] = self.gripper.servo.to_ticks(travel)
        return goals

    def _write(self, goals: dict[int, int]) -> None:
        """Write the goals that changed (all of them every ``_REFRESH`` cycles, in case a write was lost).

        A sync write has no reply, so a goal lost on the wire would never be
        noticed; rewriting unchanged goals every cycle would cost ~0.6 ms of
        bus time in each 4 ms period. Refreshing every 50 cycles costs little.
        """
        if self.gripper and self.gripper.current_dirty and self.torque[self.gripper.servo.id]:
            s = self.gripper.servo
            self.bus.write_group("goal_current", {s.id: s.amps_to_register(self.gripper.goal_current)})
            self.gripper.current_dirty = False
        refresh = self._cycles % _REFRESH == 0
        changed = {i: g for i, g in goals.items() if refresh or self._written.get(i) != g}
        if changed:
            self.bus.write_goals(changed)
            self._written.update(changed)

    def _latency_done(self) -> None:
        """Setpoints whose command just went to the bus: time since the client sent them.

        Uses the client's wall clock (``Setpoint.stamp``), so the figure is meaningful on one machine
        or with synchronised clocks; ``Diagnostics.command_latency`` reports it.
        """
        written = time.time()
        for g in self.groups.values():
            if g.sent_at:
                self.command_latency.append(written - g.sent_at)
                g.sent_at = None

    # -------------------------------------------------------------- faults
    def _fault(self, dxl_id: int | None, code: str, message: str, now: float) -> None:
        key = (dxl_id, code)
        with self.lock:
            if key in self.faults:
                return
            joint = self.map.by_id(dxl_id).joint if dxl_id is not None else None
            self.faults[key] = Fault(servo=dxl_id, joint=joint, code=code, message=message, since=time.time())
            for g in self.groups.values():
                g.stop(f"fault: {message}", now)
        log.error("%s", message)
        self._event("error", code, message, dxl_id)

    def _clear_fault(self, dxl_id: int | None, code: str, why: str) -> None:
        fault = self.faults.pop((dxl_id, code), None)
        if fault:
            self._event("info", f"{code}_cleared", f"{fault.message.split(':')[0]}: {why}", dxl_id)

    def _event(self, level: str, code: str, message: str, dxl_id: int | None = None) -> None:
        joint = self.map.by_id(dxl_id).joint if dxl_id is not None else None
        self.post(Event(stamp=time.time(), level=level, code=code, message=message, servo=dxl_id, joint=joint))

    def post(self, event: Event) -> None:
        """Queue an event; the loop thread publishes it after the cycle (never from a Zenoh callback,
        which can deadlock)."""
        with self.lock:
            self._events.append(event)

    # ---------------------------------------------------------------- jobs
    def _torque(self, on: bool, names: list[str] | None) -> list[str]:
        """Torque on (holding where each servo stands) or off, for joints ``names`` (all when None)."""
        servos = self.servos if names is None else [self.map.by_joint(n) for n in names]
        notes = []
        now = time.monotonic()
        for s in servos:
            if on:
                if self.hardware_error[s.id]:
                    notes.append(f"servo {s.id} ({s.joint}) has a hardware error latched: reboot it first")
                    continue
                if self.torque[s.id]:
                    continue
                for name, value in ram_targets(s).items():
                    self.bus.write(s.id, name, value)
                position = torque_on(self.bus, s)
                self.present[s.id].position = s.to_joint(position)
                self._written.pop(s.id, None)
            else:
                self.bus.write(s.id, "torque_enable", 0)
            self.torque[s.id] = on
        with self.lock:
            for g in self.groups.values():
                if any(s in g.servos for s in servos):
                    g.freeze(self._group_present(g), now, "torque changed")
            if self.gripper and self.gripper.servo in servos:
                self.gripper.freeze(2.0 * self.present[self.gripper.servo.id].position)
                self.gripper.current_dirty = True
        return notes

    def _reboot(self, dxl_id: int) -> None:
        s = self.map.by_id(dxl_id)
        self.bus.reboot(dxl_id)
        self.hardware_error[dxl_id] = 0
        self.torque[dxl_id] = False
        self._clear_fault(dxl_id, "hardware_error", "rebooted")
        self._clear_fault(dxl_id, "missing", "rebooted")
        for name, value in ram_targets(s).items():
            self.bus.write(dxl_id, name, value)
        position = torque_on(self.bus, s)
        self.torque[dxl_id] = True
        self._written.pop(dxl_id, None)
        self.present[dxl_id].position = s.to_joint(position)
        with self.lock:
            group = self.group_of.get(dxl_id)
            if group:
                group.freeze(self._group_present(group), time.monotonic())
            if self.gripper and dxl_id == self.gripper.servo.id:
                self.gripper.freeze(2.0 * self.present[dxl_id].position)
                self.gripper.current_dirty = True

    def torque_job(self, on: bool, names: list[str] | None):
        return lambda: self._torque(on, names)

    def reboot_job(self, dxl_id: int):
        return lambda: self._reboot(dxl_id)

    # ------------------------------------------------------------- outputs
    def _group_present(self, g: GroupController) -> np.ndarray:
        return np.array([self.present[s.id].position for s in g.servos])

    def _group_velocity(self, g: GroupController) -> np.ndarray:
        return np.array([self.present[s.id].velocity for s in g.servos])

    def _publish_cycle(self) -> None:
        self._seq += 1
        with self.lock:
            p = [self.present[i] for i in self.ids]
            state = JointState.model_construct(
                v=1, stamp=time.time(), seq=self._seq, names=self.names,
                position=[x.position for x in p], velocity=[x.velocity for x in p], effort=[x.effort for x in p],
                moving=[x.moving for x in p], torque=[self.torque[i] for i in self.ids],
                error=[self.hardware_error[i] for i in self.ids], fresh=[x.fresh for x in p])
            outbox = [m for g in self.groups.values() for m in g.outbox]
            for g in self.groups.values():
                g.outbox.clear()
            if self.gripper:
                outbox += self.gripper.outbox
                self.gripper.outbox.clear()
            events, self._events = self._events, []
        self.publish("joint_state", state)
        for event in events:
            self.publish("event", event)
        now = time.monotonic()
        periodic = now - self._last_status >= 1.0 / self.cfg.status_rate_hz
        # the gripper's state goes out every cycle while it moves, and before its motion's end
        if self.gripper and (periodic or self.gripper.moving or any(m.group == "gripper" for m in outbox)):
            self.publish("gripper", self.gripper.state())
        for m in outbox:
            self.publish("motion", m)
        if periodic:
            self._last_status = now
            self.publish("status", self.status())

    def loop_stats(self) -> LoopStats:
        starts = np.array(self._starts)
        if len(starts) > 2:
            periods = np.diff(starts) * 1000.0
            p50, p99 = float(np.percentile(periods, 50)), float(np.percentile(periods, 99))
            rate = (len(starts) - 1) / (starts[-1] - starts[0])
        else:
            p50 = p99 = rate = 0.0
        return LoopStats(rate_hz=rate, period_p50_ms=p50, period_p99_ms=p99, overruns=self._overruns,
                         cycles=self._cycles)

    def status(self) -> NodeStatus:
        with self.lock:
            state = "estop" if self.estop else "fault" if self.faults else "ok"
            groups = {}
            for name, g in self.groups.items():
                groups[name] = "torque_off" if not all(self.torque[s.id] for s in g.servos) else g.mode
            return NodeStatus(
                stamp=time.time(), state=state, estop=self.estop is not None,
                estop_source=self.estop[0] if self.estop else "", estop_reason=self.estop[1] if self.estop else "",
                estop_since=self.estop[2] if self.estop else None,
                faults=list(self.faults.values()), groups=groups, loop=self.loop_stats(), vacuum=None)

    def _read_diagnostics(self) -> None:
        s = self.servos[self._diag_index % len(self.servos)]
        self._diag_index += 1
        if self.bus.missing_since(s.id) is not None:
            return
        try:
            voltage = self.bus.read(s.id, "present_input_voltage", retries=0) / 10.0
            temperature = float(self.bus.read(s.id, "present_temperature", retries=0))
        except BusError:
            return
        self.diagnostics[s.id] = (temperature, voltage)
