"""The simulated robot's profiles: ``sim`` (the whole stack, real time) and ``sim_lockstep`` (virtual time).

Entry points of the group ``tablebot.robots``::

    sim = "skills.robots.sim:full_stack"
    sim_lockstep = "skills.robots.sim:lockstep"

Both return a :class:`SimServices`: the devices skills use (``arm``,
``head``, ``gripper``, ``vacuum``, ``base``, ``camera``, ``laser``,
``estop``, ``clock``) plus the services built on them
(``skills.services``), so a skill cannot tell them apart. ``sim`` talks
Zenoh to a ``tablebot sim serve`` process (spawned on a free loopback port,
or the one at ``connect``): world, emulated servo bus and hardware node, in
real time. ``sim_lockstep`` runs the same world in process with devices in
virtual time (``hardware.sim.lockstep``): motions take milliseconds of wall
time, for fast end-to-end tests and the cleaning benchmark.

Configuration (``tablebot run --robot-config FILE``), checked before
anything starts:

| key | meaning |
|---|---|
| ``scene`` | a scene file or a shipped scene's name (``table``, ``tidy``, ``mess``) |
| ``seed`` | generate the scene from this seed (default 0; not with ``scene``); in repeatable timing it seeds the planners too (0 for a scene file) |
| ``state`` | ``tidy`` or ``mess`` (default ``mess``), for a generated scene |
| ``location`` | lighting, paper location 1-5 (default: the scene's) |
| ``slip_probability`` | chance that a grasp geometry allows slips anyway (default 0) |
| ``knowledge`` | the site's database file, for the knowledge service (passed on) |
| ``connect`` | ``sim`` only: a running ``sim serve`` endpoint instead of spawning one (the world keys then do not apply) |
| ``timing`` | ``sim_lockstep`` only: ``repeatable`` (default: software thinks in no robot time and plan budgets count work, so a run repeats exactly under any load) or ``wall`` (robot time follows the wall clock while software thinks, as on the robot) |

``services.sim`` is the stage hand (``hardware.sim.stage``: ``load``,
``mess``, ``move``, ``truth``) for the demo, tests and benchmarks. It is not a
service (``dir(services)`` does not list it): skills must never use it.

Clocks: ``services.clock.now()`` is robot time (UNIX time in ``sim``, the
virtual clock in ``sim_lockstep``, where ``robot_time()``, ``motion_time()``
and ``idle_time()`` account it for the benchmark). A caller that runs a
tree on lockstep services builds them itself and passes the runner clock::

    services = lockstep({"seed": 3, "state": "tidy"})
    Runner(tree, services=services, clock=services.clock.runner_clock()).run()
    services.close()                       # services handed to a Runner are the caller's to close

An e-stop (any ``estop.engage``, ``tablebot hw estop``, or a hardware fault
in ``sim``) reaches the runner through ``bind_estop``.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from planning.seeding import seed_ompl
from skills.services import NAMES, Services

ROBOT = "tablebot"
START_TIMEOUT = 120.0        # s for a spawned `sim serve` (imports, world, hardware node; a fresh checkout compiles)
CONNECT_TIMEOUT = 5.0        # s for a running one to be seen
STOP_TIMEOUT = 15.0          # s for a spawned `sim serve` to stop its hardware node and exit
FAULT_CODES = ("hardware_error", "missing", "overcurrent", "bus", "internal")
KEYS = ("scene", "seed", "state", "location", "knowledge", "connect", "slip_probability", "timing")
ONLY = {"connect": "sim", "timing": "sim_lockstep"}       # keys of one profile alone
WORLD_KEYS = ("scene", "seed", "state", "location", "slip_probability")


class ProfileError(ValueError):
    """A robot configuration that cannot be used, or a simulated robot that did not come up."""


class SimServices(Services):
    """``skills.services.Services`` plus ``sim``, the stage hand (tooling only, not a service)."""

    def __init__(self, devices: Mapping[str, Any], config: Mapping[str, Any], on_close: Callable[[], None],
                 sim: Any, endpoint: str | None = None):
        super().__init__(devices, config, on_close=on_close)
        self.sim = sim
        self.endpoint = endpoint             # the sim's Zenoh endpoint (``tablebot hw status --connect``), or None


# ------------------------------------------------------------------ configuration
def check_config(config: Mapping[str, Any] | None, profile: str) -> dict[str, Any]:
    """The configuration with its values typed; ProfileError naming the key and what is allowed."""
    config = dict(config or {})
    allowed = tuple(k for k in KEYS if ONLY.get(k, profile) == profile)
    unknown = sorted(set(config) - set(allowed))
    if unknown:
        hint = "".join(f" ({k!r} applies only to the {ONLY[k]} profile)" for k in unknown if k in ONLY)
        raise ProfileError(f"robot profile {profile!r}: unknown configuration key(s) {', '.join(unknown)}{hint}; "
                           f"known: {', '.join(allowed)}")

    def bad(key: str, want: str) -> ProfileError:
        return ProfileError(f"robot profile {profile!r}: {key} must be {want}, got {config[key]!r}")

    out: dict[str, Any] = {}
    for key, value in config.items():
        if value is None:
            continue
        if key in ("scene", "knowledge", "connect"):
            if not isinstance(value, (str, Path)) or not str(value).strip():
                raise bad(key, "a non-empty string")
            out[key] = str(value)
        elif key in ("seed", "location"):
            try:
                number = int(value) if not isinstance(value, (bool, float)) else None
            except ValueError:
                number = None
            if number is None or number < 0 or (key == "location" and not 1 <= number <= 5):
                raise bad(key, "an integer 1-5" if key == "location" else "a non-negative integer")
            out[key] = number
        elif key == "state":
            if value not in ("tidy", "mess"):
                raise bad(key, "'tidy' or 'mess'")
            out[key] = value
        elif key == "timing":
            from hardware.sim.lockstep import TIMINGS
            if value not in TIMINGS:
                raise bad(key, " or ".join(repr(t) for t in TIMINGS))
            out[key] = value
        elif key == "slip_probability":
            try:
                number = float(value) if not isinstance(value, bool) else None
            except ValueError:
                number = None
            if number is None or not 0.0 <= number <= 1.0:
                raise bad(key, "a number within [0, 1]")
            out[key] = number
    if "scene" in out and "seed" in out:
        raise ProfileError(f"robot profile {profile!r}: give scene or seed, not both (seed generates a scene)")
    if "connect" in out:
        clash = [k for k in WORLD_KEYS if k in out]
        if clash:
            raise ProfileError(f"robot profile {profile!r}: {', '.join(clash)} cannot apply to the running sim serve "
                               f"at {out['connect']}; start it with those options instead, or leave out connect")
    return out


def scene_of(config: Mapping[str, Any]):
    """The scene the configuration describes (``tablebot sim`` resolves ``--scene``/``--seed`` alike)."""
    from hardware.sim import generate
    from hardware.sim.scene import Scene, SceneError

    try:
        scene = Scene.load(config["scene"]) if "scene" in config else \
            generate.scene(config.get("seed", 0), config.get("state", "mess"))
    except SceneError as exc:
        raise ProfileError(str(exc)) from None
    if "location" in config:
        scene.location = config["location"]
    return scene


# ------------------------------------------------------------------ sim_lockstep
def lockstep(config: Mapping[str, Any] | None = None) -> SimServices:
    """The simulated robot in process, in virtual time (``hardware.sim.lockstep``)."""
    from hardware.sim.lockstep import Lockstep
    from hardware.sim.stage import Stagehand

    cfg = check_config(config, "sim_lockstep")
    cfg.setdefault("timing", "repeatable")
    if cfg["timing"] == "repeatable":     # a scene file has no seed: the planners' generator needs one all the same
        seed_ompl(cfg.get("seed", 0))
    ls = Lockstep(scene_of(cfg), seed=cfg.get("seed", 0), slip_probability=cfg.get("slip_probability", 0.0),
                  timing=cfg["timing"])
    services = SimServices(ls.devices, cfg, on_close=ls.close, sim=Stagehand(ls))
    ls.on_estop.append(services.estop_triggered)
    return services


lockstep.services = NAMES


# ------------------------------------------------------------------ sim
class RealTimeClock:
    """The ``clock`` device of the full stack: UNIX time, as every stamp over Zenoh."""

    def now(self) -> float:
        return time.time()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    def runner_clock(self):
        """The runner's own wall clock (real time needs nothing else)."""
        from executive.runner import WallClock
        return WallClock()


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


class ServeProcess:
    """A ``tablebot sim serve`` child in its own process group, so that nothing of it outlives ``stop``.

    It watches its stdin: when this process dies, the pipe closes and the child stops itself.
    """

    def __init__(self, endpoint: str, config: Mapping[str, Any]):
        self.endpoint = endpoint
        args = ["--listen", endpoint]
        if "scene" in config:
            args += ["--scene", config["scene"]]
        if "seed" in config:
            args += ["--seed", str(config["seed"])]
        for key, flag in (("state", "--state"), ("location", "--location"), ("slip_probability", "--slip-probability")):
            if key in config:
                args += [flag, str(config[key])]
        self.log = tempfile.NamedTemporaryFile(prefix="tablebot-sim-", suffix=".log", delete=False)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "hardware.sim.cli", "serve", "--watch-stdin", *args],
            stdin=subprocess.PIPE, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)

    def output(self, lines: int = 30) -> str:
        try:
            with open(self.log.name, errors="replace") as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return ""

    def stop(self) -> int | None:
        """SIGTERM (it stops its hardware node), then SIGKILL of its whole process group if need be."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)       # the group is this child's: anything left of it
        except ProcessLookupError:
            pass
        if self.proc.poll() is None:
            self.proc.wait()
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.log.close()
        if os.path.exists(self.log.name):
            os.unlink(self.log.name)
        return self.proc.returncode


def _wait_ready(robot, serve: ServeProcess | None, endpoint: str, timeout: float) -> None:
    """Until the liveliness tokens of the sim and of its hardware node are seen."""
    from hardware.clients import NodeAbsent

    deadline = time.monotonic() + timeout
    missing = "sim"
    while True:
        if serve is not None and serve.proc.poll() is not None:
            raise ProfileError(f"`tablebot sim serve` exited with {serve.proc.returncode} before it was up:\n"
                               f"{serve.output()}")
        try:
            for missing in ("sim", "hw"):
                robot.link.wait_alive(missing, 0.5)
            return
        except NodeAbsent:
            if time.monotonic() > deadline:
                what = "the simulated world" if missing == "sim" else "its hardware node"
                token = f"tablebot/{ROBOT}/alive/{missing}"
                if serve is None:
                    raise ProfileError(f"no simulated robot at {endpoint}: {what} did not answer within "
                                       f"{timeout:.0f} s (no liveliness token {token}); start `tablebot sim serve "
                                       f"--listen {endpoint}` there, or leave out connect") from None
                raise ProfileError(f"`tablebot sim serve` on {endpoint} did not come up within {timeout:.0f} s "
                                   f"({what} never declared {token}):\n{serve.output()}") from None
            time.sleep(0.2)


def full_stack(config: Mapping[str, Any] | None = None) -> SimServices:
    """The simulated robot as a whole stack over Zenoh (``tablebot sim serve``), in real time."""
    from hardware.clients import connect
    from hardware.sim.stage import StageClient
    from hardware.zenoh.messages import EStop, Event, MessageError

    cfg = check_config(config, "sim")
    serve = None
    if "connect" in cfg:
        endpoint = cfg["connect"]
    else:
        endpoint = free_endpoint()
        serve = ServeProcess(endpoint, cfg)
    robot = None
    try:
        robot = connect(ROBOT, connect=[endpoint])
        _wait_ready(robot, serve, endpoint, CONNECT_TIMEOUT if serve is None else START_TIMEOUT)
    except BaseException:
        if robot is not None:
            robot.close()
        if serve is not None:
            serve.stop()
        raise

    def close() -> None:
        robot.close()
        if serve is not None:
            serve.stop()

    devices = {name: getattr(robot, name) for name in ("arm", "head", "gripper", "vacuum", "base", "camera", "laser",
                                                        "estop")}
    devices["clock"] = RealTimeClock()
    services = SimServices(devices, cfg, on_close=close, sim=StageClient(robot.link), endpoint=endpoint)

    def on_estop(sample) -> None:
        try:
            msg = EStop.decode(sample.payload, str(sample.key_expr))
            reason = f"e-stop engaged by {msg.source or 'unknown'}: {msg.reason or 'no reason'}"
        except MessageError:
            reason = "e-stop engaged (malformed message)"
        services.estop_triggered(reason)

    def on_event(sample) -> None:
        try:
            event = Event.decode(sample.payload, str(sample.key_expr))
        except MessageError:
            return
        if event.level == "error" and event.code in FAULT_CODES:
            services.estop_triggered(f"hardware fault: {event.message}")

    subscribers = []                      # kept: the session undeclares them when it closes

    def declare(session) -> None:
        keys = robot.link.keys
        subscribers.extend([session.declare_subscriber(keys.estop, on_estop),
                            session.declare_subscriber(keys.events, on_event)])

    robot.link.on_open(declare)
    return services


full_stack.services = NAMES
