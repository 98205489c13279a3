"""The tick loop: rate, pause / resume / step / stop, e-stop, halts, exit codes.

A :class:`Runner` ticks a loaded tree at a fixed rate on the calling thread
until the root succeeds or fails, or the run is stopped. Everything a tick
produced (status changes, blackboard writes, skill events) is drained from
the tree's journal after the tick, stamped with the tick's time and handed
to the run record and to observers (the live view, the plain log, tests).

Controls are thread-safe and take effect between ticks: :meth:`pause`,
:meth:`resume`, :meth:`step` (one tick while paused), :meth:`stop` (halt
the running skills cleanly, then exit) and :meth:`estop`. A control wakes
the loop at once, so an e-stop never waits for the rest of a tick period:
it halts the whole tree (``Halt.ESTOP``) as soon as the current tick (a
fraction of a millisecond for most trees) has returned. The hardware layer
calls ``estop()``; ``SIGUSR1`` does the same from outside the process.

After the tree has finished or been stopped, the runner keeps polling the
skills that are still halting (they may need several ticks to stop a
motion) until they all report ``halted()`` or their bounds pass; a second
stop (Ctrl-C twice) stops waiting. Only then are skills shut down and the
robot's services closed.

Exit codes (:data:`EXIT`): 0 the tree succeeded, 1 it failed (or the
executive hit an internal error), 2 the tree or the arguments are invalid,
3 stopped by an e-stop, 130 interrupted (Ctrl-C, ``q``, SIGTERM).
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from py_trees.common import Status

from . import robots
from .errors import TreeError
from .loader import LoadedTree
from .record import RunRecord
from .runtime import Halt

EXIT = {"success": 0, "failure": 1, "error": 1, "invalid": 2, "estop": 3, "stopped": 130}

Observer = Callable[["Runner", list[dict[str, Any]]], None]


class WallClock:
    """Real time; sleeping returns early when a control wakes the loop."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float, wake: threading.Event) -> None:
        if seconds > 0:
            wake.wait(seconds)


class SimClock:
    """Simulated time for tree tests: each sleep advances the clock at once.

    Worker threads still run in real time, so each sleep also gives them
    ``yield_seconds`` of real time (0.1 ms by default): enough for a job
    that notices its cancellation to finish within a few ticks.
    """

    def __init__(self, start: float = 0.0, yield_seconds: float = 0.0001):
        self.time = start
        self.yield_seconds = yield_seconds

    def now(self) -> float:
        return self.time

    def sleep(self, seconds: float, wake: threading.Event) -> None:
        if seconds > 0:
            self.time = round(self.time + seconds, 9)  # keep tick times exact decimals
        time.sleep(self.yield_seconds)


@dataclasses.dataclass
class Outcome:
    result: str  # "success" | "failure" | "stopped" | "estop" | "error" | "invalid"
    status: Status | None
    exit_code: int
    ticks: int
    elapsed: float
    reason: str = ""
    overruns: int = 0  # ticks that took longer than the period


class Runner:
    def __init__(self, tree: LoadedTree, *, rate: float = 30.0, record: RunRecord | None = None,
                 observers: list[Observer] | None = None, robot: str | None = robots.DEFAULT,
                 robot_config: Mapping[str, Any] | None = None, clock: WallClock | SimClock | None = None,
                 halt_timeout: float = 30.0, max_ticks: int | None = None, services: Any = None,
                 on_tick: Callable[[Runner], None] | None = None):
        if rate <= 0:
            raise ValueError("the tick rate must be positive")
        self.tree = tree
        self.rate = rate
        self.period = 1.0 / rate
        self.record = record
        self.observers = list(observers or [])
        self.robot = robot
        self.robot_config = dict(robot_config or {})
        self.clock = clock or WallClock()
        self.halt_timeout = halt_timeout  # overall bound on waiting for halts at the end
        self.max_ticks = max_ticks
        self.on_tick = on_tick  # called after every tick, on the tick thread (tests, embedding code)
        self.rt = tree.runtime
        self.rt.clock = self.clock.now
        self.rt.attach = record.attach if record is not None else None
        self._own_services = services is None  # services handed in are the caller's to close
        if services is not None:
            self.rt.services = services
        self.paused = False
        self.state = "ready"  # ready | running | paused | halting | done
        self._wake = threading.Event()
        # commands come from other threads and from signal handlers, which run on the tick thread
        # between two bytecodes: a lock held there would deadlock, so a deque (atomic append/popleft)
        self._commands: collections.deque[tuple[str, str]] = collections.deque()
        self._abandon = False
        self._step_pending = False
        self._t0: float | None = None
        self._overruns = 0
        self.outcome: Outcome | None = None

    @property
    def elapsed(self) -> float:
        """Seconds of run clock since the run started."""
        return self.clock.now() - self._t0 if self._t0 is not None else 0.0

    # -- controls (any thread) ------------------------------------------------------------

    def pause(self) -> None:
        self._command("pause")

    def resume(self) -> None:
        self._command("resume")

    def toggle_pause(self) -> None:
        self._command("resume" if self.paused else "pause")

    def step(self) -> None:
        """Tick once while paused."""
        self._command("step")

    def stop(self, reason: str = "stopped by the operator") -> None:
        """Halt running skills cleanly, then end the run (exit 130). Twice: stop waiting for halts."""
        if self.state == "halting":
            self._abandon = True
        self._command("stop", reason)

    def estop(self, reason: str = "e-stop") -> None:
        """Halt the whole tree at once (exit 3); for the hardware layer and SIGUSR1."""
        self._command("estop", reason)

    def _command(self, name: str, reason: str = "") -> None:
        self._commands.append((name, reason))
        self._wake.set()

    @contextlib.contextmanager
    def signals(self) -> Iterator[None]:
        """SIGINT / SIGTERM stop the run, SIGUSR1 is an e-stop (main thread only)."""
        handlers = {
            signal.SIGINT: lambda *_: self.stop("interrupted (Ctrl-C)"),
            signal.SIGTERM: lambda *_: self.stop("terminated (SIGTERM)"),
            signal.SIGUSR1: lambda *_: self.estop("e-stop (SIGUSR1)"),
        }
        previous = {sig: signal.signal(sig, handler) for sig, handler in handlers.items()}
        try:
            yield
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    # -- the run --------------------------------------------------------------------------

    def run(self) -> Outcome:
        """Tick until the tree finishes or is stopped; returns the outcome (never raises TreeError)."""
        self._t0 = self.clock.now()
        try:
            self._open_services()
        except TreeError as error:
            self._emit([{"kind": "error", "message": str(error)}])
            return self._finish("invalid", None, str(error))
        self._emit([{"kind": "start", "tree": self.tree.name, "file": _file(self.tree),
                     "params": self.tree.params, "rate": self.rate}])
        try:
            if not self._setup():
                return self._finish("error", None, "a skill failed to set up", teardown=True)
            return self._loop()
        except Exception:  # noqa: BLE001 - an internal error must still halt skills and close the record
            self._emit([{"kind": "error", "message": "internal error in the tick loop",
                         "traceback": traceback.format_exc()}])
            self._halt_tree(Halt.STOP)
            self._wait_for_halts()
            return self._finish("error", None, "internal error (see the record)", teardown=True)

    def _open_services(self) -> None:
        needed = self.tree.services
        if not needed:
            return
        if not self._own_services:
            robots.check("(given services)", robots.provided_services(self.rt.services), needed)
            robots.bind_estop(self.rt.services, self.estop)
            robots.begin_run(self.rt.services)
            return
        if self.robot is None:
            raise TreeError([_no_robot(service, where) for service, where in needed.items()])
        self.rt.services = robots.build(self.robot, self.robot_config, needed)
        robots.bind_estop(self.rt.services, self.estop)

    def _setup(self) -> bool:
        ok = True
        for node in self.tree.skill_nodes():
            try:
                node.setup()
            except Exception as error:  # noqa: BLE001
                ok = False
                self.rt.emit("error", node.path, message=f"setup() raised {type(error).__name__}: {error}",
                             traceback=traceback.format_exc())
        self._drain()
        return ok

    def _loop(self) -> Outcome:
        self.state = "running"
        next_tick = self.clock.now()
        while True:
            stop = self._apply_commands()
            if stop is not None:
                kind, reason = stop
                self._halt_tree(Halt.ESTOP if kind == "estop" else Halt.STOP)
                self._wait_for_halts()
                return self._finish("estop" if kind == "estop" else "stopped", None, reason, teardown=True)
            if self.paused and not self._step_pending:
                self._wake.wait(0.25)
                next_tick = self.clock.now()
                continue
            now = self.clock.now()
            if next_tick - now > 1e-6 and not self._step_pending:
                self.clock.sleep(next_tick - now, self._wake)  # woken early by a control: keep the rate
                continue
            self._step_pending = False
            status = self.tick()
            if status is Status.SUCCESS or status is Status.FAILURE:
                self._wait_for_halts()
                return self._finish("success" if status is Status.SUCCESS else "failure", status, "", teardown=True)
            if self.max_ticks is not None and self.rt.tick >= self.max_ticks:
                self._halt_tree(Halt.STOP)
                self._wait_for_halts()
                return self._finish("stopped", None, f"stopped after {self.max_ticks} ticks", teardown=True)
            next_tick += self.period
            now = self.clock.now()
            if next_tick < now:
                self._overruns += 1
                next_tick = now
            self.clock.sleep(next_tick - now, self._wake)

    def _apply_commands(self) -> tuple[str, str] | None:
        self._wake.clear()                  # before draining: a command after it sets it again
        commands = []
        while self._commands:
            commands.append(self._commands.popleft())
        stop = None
        for name, reason in commands:
            if name in ("stop", "estop"):
                if stop is None or name == "estop":
                    stop = (name, reason)
            elif name == "pause" and not self.paused:
                self.paused, self.state = True, "paused"
                self._emit([{"kind": "pause", "message": "paused"}])
                self._tell_running(paused=True)
            elif name == "resume" and self.paused:
                self.paused, self.state = False, "running"
                self._emit([{"kind": "resume", "message": "resumed"}])
                self._tell_running(paused=False)
            elif name == "step" and self.paused:
                self._step_pending = True
        return stop

    def _tell_running(self, paused: bool) -> None:
        for node in self.tree.skill_nodes():
            if node.status is Status.RUNNING:
                node.pause(paused)
        self._drain()

    def tick(self) -> Status:
        """One tick of the tree, then the journal goes to the record and observers."""
        if self._t0 is None:  # ticked without run(): embedding code, benchmarks
            self._t0 = self.clock.now()
        self.rt.tick += 1
        status = self.tree.root.tick_once()
        if self.rt.halting:
            now = self.clock.now()
            for node in list(self.rt.halting):
                if node.status is not Status.RUNNING:  # a re-ticked node polls its own halt
                    node.poll_halt(now)
        self._drain()
        if self.on_tick is not None:
            self.on_tick(self)
        return status

    def _halt_tree(self, reason: Halt) -> None:
        self.state = "halting"
        kind = "estop" if reason is Halt.ESTOP else "stop"
        self.rt.emit(kind, message=f"halting the tree ({reason.value})")
        self.rt.halt_reason = reason
        try:
            if self.tree.root.status is not Status.INVALID:
                self.tree.root.stop(Status.INVALID)
        finally:
            self.rt.halt_reason = Halt.PREEMPTED
        self._drain()

    def _wait_for_halts(self) -> None:
        """Poll halting skills once a period until they stop, their bounds pass, or a second stop."""
        self.state = "halting"
        give_up = self.clock.now() + self.halt_timeout
        while self.rt.halting and not self._abandon:
            self.rt.tick += 1  # the loop keeps its period while it waits; the tree is not ticked
            now = self.clock.now()
            for node in list(self.rt.halting):
                node.poll_halt(now)
            self._drain()
            if not self.rt.halting:
                break
            if now >= give_up:
                for node in list(self.rt.halting):
                    self.rt.emit("error", node.path, message="still halting when the run ended")
                break
            self._apply_commands()  # a second stop sets _abandon
            self.clock.sleep(self.period, self._wake)
        if self._abandon and self.rt.halting:
            for node in list(self.rt.halting):
                self.rt.emit("error", node.path, message="abandoned while halting (stopped twice)")
        self.rt.halting.clear()
        self._drain()

    def _finish(self, result: str, status: Status | None, reason: str, teardown: bool = False) -> Outcome:
        if teardown:
            self._teardown()
        elapsed = self.clock.now() - self._t0
        outcome = Outcome(result, status, EXIT[result], self.rt.tick, elapsed, reason, self._overruns)
        self._emit([{"kind": "end", "result": result.upper() if status else result, "exit_code": outcome.exit_code,
                     "elapsed": round(elapsed, 6), "ticks": self.rt.tick, "reason": reason,
                     "overruns": self._overruns}])
        if self.record is not None:
            self.record.finish(dataclasses.asdict(outcome))
        self.state = "done"
        self.outcome = outcome
        return outcome

    def _teardown(self) -> None:
        for node in self.tree.skill_nodes():
            try:
                node.shutdown()
            except Exception as error:  # noqa: BLE001
                self.rt.emit("error", node.path, message=f"shutdown() raised {type(error).__name__}: {error}")
        if self.rt.services is not None and self._own_services:
            try:
                robots.close(self.rt.services)
            except Exception as error:  # noqa: BLE001
                self.rt.emit("error", message=f"closing the robot's services raised {type(error).__name__}: {error}")
            self.rt.services = None
        self._drain()

    # -- the journal ----------------------------------------------------------------------

    def _drain(self) -> None:
        journal = self.rt.journal
        count = len(journal)
        if not count:
            return
        batch = journal[:count]
        del journal[:count]  # workers may append meanwhile: only remove what was taken
        t = round(self.clock.now() - self._t0, 6)
        tick = self.rt.tick
        entries = []
        for item in batch:
            if type(item) is tuple:
                node, old, new = item
                entries.append({"t": t, "tick": tick, "kind": "status", "node": node.path,
                                "from": old.value, "to": new.value})
            else:
                item.setdefault("t", t)
                item.setdefault("tick", tick)
                entries.append(item)
        self._emit(entries, stamped=True)

    def _emit(self, entries: list[dict[str, Any]], stamped: bool = False) -> None:
        if not stamped:
            t = round(self.clock.now() - self._t0, 6)
            for entry in entries:
                entry.setdefault("t", t)
                entry.setdefault("tick", self.rt.tick)
        if self.record is not None:
            self.record.write(entries)
        for observer in self.observers:
            observer(self, entries)


def _file(tree: LoadedTree) -> str | None:
    return tree.sources[0].display if tree.sources else None


def _no_robot(service: str, where: Any):
    from .errors import Problem

    return Problem(where.path, where.line, where.col, f"needs service '{service}', but no robot profile was chosen")

