"""The JSON messages tablebot sends over Zenoh, one schema per class, versioned.

Every message is a JSON object with a ``v`` field (its schema version) and
is sent with the Zenoh encoding ``application/json;tablebot.<Name>/v<N>``
(e.g. ``application/json;tablebot.JointState/v1``), so a monitor can decode
any sample without knowing its key. A receiver rejects an unknown version
with an error naming the key and both versions rather than guessing. Units
are SI: seconds, radians, metres, amperes, newtons; ``stamp`` is UNIX time
in seconds (comparable across machines with synchronised clocks).

Sensor frames and scans are binary: see :mod:`hardware.zenoh.frames`.
``docs/zenoh.md`` documents each field; a test keeps the two in step.
"""

from __future__ import annotations

import json
from typing import ClassVar, Literal

import zenoh
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator


class MessageError(ValueError):
    """A payload that is not the message it should be; names key, schema and the problem."""


class Message(BaseModel):
    model_config = ConfigDict(extra="forbid")
    VERSION: ClassVar[int] = 1
    v: int = 1

    @classmethod
    def schema_name(cls) -> str:
        return f"tablebot.{cls.__name__}/v{cls.VERSION}"

    @classmethod
    def encoding(cls) -> zenoh.Encoding:
        return zenoh.Encoding.APPLICATION_JSON.with_schema(cls.schema_name())

    def encode(self) -> bytes:
        return self.model_dump_json().encode()

    @classmethod
    def decode(cls, payload: bytes | zenoh.ZBytes | None, key: str = "?") -> Message:
        raw = payload.to_bytes() if isinstance(payload, zenoh.ZBytes) else (payload or b"")
        if not raw:
            raw = b"{}"
        try:
            data = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise MessageError(f"{key}: payload is not JSON ({exc}); expected {cls.schema_name()}") from exc
        if not isinstance(data, dict):
            raise MessageError(f"{key}: expected a JSON object ({cls.schema_name()}), got {type(data).__name__}")
        version = data.get("v", cls.VERSION)
        if version != cls.VERSION:
            raise MessageError(f"{key}: {cls.__name__} version {version} is not understood here (version {cls.VERSION})")
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or '(message)'}: {e['msg']}" for e in exc.errors())
            raise MessageError(f"{key}: invalid {cls.schema_name()}: {problems}") from exc


def _same_lengths(names, *columns) -> None:
    for column in columns:
        if column is not None and len(column) != len(names):
            raise ValueError(f"{len(names)} names but a column of {len(column)} values")


# ---------------------------------------------------------------- joints
class JointState(Message):
    """Every servo's state, published by the node each control cycle."""

    stamp: float
    seq: int
    names: list[str]
    position: list[float]          # rad (m of finger travel for the gripper)
    velocity: list[float]          # rad/s (m/s)
    effort: list[float]            # A, signed like velocity
    moving: list[bool]
    torque: list[bool]
    error: list[int]               # Hardware Error Status bits, 0 = none
    fresh: list[bool]              # read this cycle (False: last known value)

    @model_validator(mode="after")
    def _columns(self):
        _same_lengths(self.names, self.position, self.velocity, self.effort, self.moving, self.torque,
                      self.error, self.fresh)
        return self


class Setpoint(Message):
    """One streamed target for a joint group; the node's watchdog expects the next one soon."""

    names: list[str]
    position: list[float]
    velocity: list[float] | None = None
    client: str = ""               # the sender's Zenoh id: its liveliness token ends the stream when it dies
    seq: int = 0
    stamp: float = 0.0

    @model_validator(mode="after")
    def _columns(self):
        _same_lengths(self.names, self.position, self.velocity)
        return self


class Trajectory(Message):
    """A whole timed trajectory: per knot a time, positions and (optionally) velocities.

    Between knots the node interpolates with cubic Hermite segments, so a
    TOPP-RA result sampled at its grid points (``times``, ``q``, ``qd``)
    maps over directly. ``times`` start at 0 and increase strictly.
    """

    id: str = ""
    names: list[str]
    times: list[float]             # s from the start
    positions: list[list[float]]   # one row per knot, one column per joint
    velocities: list[list[float]] | None = None

    @model_validator(mode="after")
    def _shape(self):
        n = len(self.times)
        if n < 2:
            raise ValueError("a trajectory needs at least two knots")
        if len(self.positions) != n or (self.velocities is not None and len(self.velocities) != n):
            raise ValueError(f"{n} times but {len(self.positions)} position rows"
                             + ("" if self.velocities is None else f" and {len(self.velocities)} velocity rows"))
        for row in self.positions + (self.velocities or []):
            if len(row) != len(self.names):
                raise ValueError(f"a row has {len(row)} values for {len(self.names)} joints")
        if self.times[0] != 0.0 or any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("times must start at 0 and increase strictly")
        return self


class Stop(Message):
    """Bring a group to a smooth stop (within its stop deceleration), then hold."""

    reason: str = ""


class MotionStatus(Message):
    """Progress of the motion a group is executing, published on change and at 10 Hz while running."""

    stamp: float
    group: str
    id: str
    state: Literal["running", "succeeded", "stopped", "aborted"]
    reason: str = ""
    progress: float = 0.0          # 0..1 of the trajectory's duration


class Reply(Message):
    """The answer to every command query."""

    ok: bool
    id: str = ""
    error: str = ""
    warnings: list[str] = []


# ---------------------------------------------------------------- gripper
class GripperCommand(Message):
    action: Literal["open", "close", "move"]
    width: float | None = Field(default=None, ge=0.0)   # m between the fingers (move; open: default fully)
    force: float | None = Field(default=None, gt=0.0)   # N the fingers may squeeze with (close)


class GripperState(Message):
    stamp: float
    width: float                   # m between the fingers
    goal_width: float | None
    force: float                   # N, estimated from the servo current
    current: float                 # A
    moving: bool
    holding: bool                  # closed on something: stopped short of closed, squeezing


# ---------------------------------------------------------------- safety
class EStop(Message):
    """Put on ``estop`` to engage (any payload engages); query ``estop/release`` with it to release."""

    source: str = ""
    reason: str = ""


class Fault(Message):
    servo: int | None = None
    joint: str | None = None
    code: str                      # e.g. "hardware_error", "missing", "overcurrent", "bus"
    message: str
    since: float


class LoopStats(Message):
    rate_hz: float
    period_p50_ms: float
    period_p99_ms: float
    overruns: int
    cycles: int


class NodeStatus(Message):
    stamp: float
    state: Literal["ok", "estop", "fault"]
    estop: bool
    estop_source: str = ""
    estop_reason: str = ""
    estop_since: float | None = None   # when the node took the e-stop, on its clock
    faults: list[Fault] = []
    groups: dict[str, str] = {}    # group -> idle, hold, stream, trajectory, stopping, torque_off
    loop: LoopStats | None = None
    vacuum: bool | None = None


class Event(Message):
    stamp: float
    level: Literal["info", "warning", "error"]
    code: str
    message: str
    servo: int | None = None
    joint: str | None = None


class TorqueCommand(Message):
    on: bool
    names: list[str] | None = None     # joints; all when omitted


class RebootCommand(Message):
    """Reboot a servo in error (clears the latched hardware error; torque comes back on at its position)."""

    id: int | None = None
    joint: str | None = None


class JointLimits(Message):
    name: str
    id: int
    unit: Literal["rad", "m"]
    lower: float
    upper: float
    velocity: float
    acceleration: float
    stop_deceleration: float
    current: float


class Limits(Message):
    joints: list[JointLimits]
    groups: dict[str, list[str]]


class ServoInfo(Message):
    id: int
    joint: str
    model: str
    operating_mode: str
    present: bool
    torque: bool
    hardware_error: list[str]
    position: float | None


class ServoList(Message):
    servos: list[ServoInfo]


class ServoDiagnostics(Message):
    id: int
    joint: str
    temperature_c: float | None
    voltage_v: float | None
    hardware_error: list[str]
    missing_s: float               # seconds without a valid reply, 0 when answering


class Latency(Message):
    """From a client's send (its ``stamp``) to the bus write carrying it, over the last setpoints."""

    count: int
    p50_ms: float
    p99_ms: float
    max_ms: float


class Diagnostics(Message):
    stamp: float
    port: str
    baud: int
    read_method: str
    loop: LoopStats
    bus: dict[str, int]
    servos: list[ServoDiagnostics]
    command_latency: Latency | None = None


# ---------------------------------------------------------------- devices
class VelocityCommand(Message):
    """Base velocity in its own frame; the device server stops the base when commands stop coming."""

    vx: float                      # m/s
    vy: float                      # m/s
    wz: float                      # rad/s
    client: str = ""


class OdometryState(Message):
    stamp: float
    pose: tuple[float, float, float]       # x m, y m, yaw rad in the odometry frame
    velocity: tuple[float, float, float]   # vx m/s, vy m/s, wz rad/s


class SuctionCommand(Message):
    on: bool


class SuctionState(Message):
    on: bool


ALL: tuple[type[Message], ...] = (
    JointState, Setpoint, Trajectory, Stop, MotionStatus, Reply, GripperCommand, GripperState, EStop, Fault,
    LoopStats, NodeStatus, Event, TorqueCommand, RebootCommand, JointLimits, Limits, ServoInfo, ServoList,
    ServoDiagnostics, Latency, Diagnostics, VelocityCommand, OdometryState, SuctionCommand, SuctionState,
)
