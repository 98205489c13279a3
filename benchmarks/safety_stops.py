"""Hardware: how soon the e-stop holds the arm and the watchdog stops it, on the running node.

An emulated bus, the hardware node (``tablebot hw serve``) and a client
process swinging shoulder_pan at 100 Hz, each in its own process; this
process watches the node's joint states over Zenoh and stops the arm in
three ways, many times each:

- **e-stop** (hold mode): a put on the e-stop key while the client streams
  on. *Delivery*: the put to the moment the node took it
  (``NodeStatus.estop_since``). *Held*: from that moment to the last state
  more than 2 mrad from where the arm ended. *At rest*: from the put to the
  last state with a joint faster than 0.01 rad/s. *Travel*: how far the arm
  went after the node took it (its stopping distance). Then an explicit release,
  and the stream moves the arm again before the next e-stop.
- **killed client** (SIGKILL: its liveliness token vanishes): the kill to
  the arm at rest, and the travel after the kill (the controlled stop at
  ``stop_deceleration``).
- **silent client** (SIGSTOP: the token stays, the setpoints stop): the same,
  through the 0.1 s stream watchdog.

Each runs on an idle machine and with one busy-loop process per core, side
by side in one run: the test suite's own processes made a timed test of the
e-stop miss its bound by 1-5 ms, so the load is part of the measurement.

Goals (issue 4): e-stop held <= 50 ms after the node took it; a killed
client's arm at rest <= 200 ms after the kill.

    python benchmarks/safety_stops.py [--quick] [--seed N] [--json FILE]
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from figures import write_json  # noqa: E402
from hardware_loop import PY, emulator, free_endpoint, stop  # noqa: E402

from hardware.clients import connect  # noqa: E402
from hardware.dynamixel import servomap  # noqa: E402
from hardware.zenoh import messages as m  # noqa: E402

ARM = servomap.for_robot().groups["arm"]
SETTLE_S = 0.6            # states watched after each stop
FAST = 0.8                # rad/s: stops are triggered while shoulder_pan swings at least this fast

STREAMER = """
import math, sys, time
from hardware.clients import connect
endpoint, omega = sys.argv[1], float(sys.argv[2])
robot = connect(connect=[endpoint], timeout=5.0)
robot.link.wait_alive("hw", 10.0)
q0 = robot.arm.state().position
print("streaming", flush=True)
t0 = time.monotonic()
while True:
    t = time.monotonic() - t0
    q = q0.copy(); v = q0 * 0
    q[0] = q0[0] + 0.8 * math.sin(omega * t); v[0] = 0.8 * omega * math.cos(omega * t)
    robot.arm.stream(q, v)
    time.sleep(0.01)
"""


class Watch:
    """The node's joint states as they arrive, with their stamps (the node's clock, this machine's)."""

    def __init__(self, robot) -> None:
        self.states: list[m.JointState] = []
        self.lock = threading.Lock()
        self._sub = robot.link.require_session().declare_subscriber(robot.link.keys.joint_states, self._state)

    def _state(self, sample) -> None:
        state = m.JointState.decode(sample.payload)
        with self.lock:
            self.states.append(state)

    def since(self, stamp: float) -> list[m.JointState]:
        with self.lock:
            return [s for s in self.states if s.stamp >= stamp]

    def wait_fast(self, timeout: float = 5.0) -> None:
        """Wait until shoulder_pan moves faster than FAST."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                last = self.states[-1] if self.states else None
            if last is not None and abs(last.velocity[0]) > FAST:
                return
            time.sleep(0.002)
        raise RuntimeError(f"the stream did not move the arm faster than {FAST} rad/s within {timeout} s")


def columns(states, names) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    index = [states[0].names.index(n) for n in names]
    stamps = np.array([s.stamp for s in states])
    return (stamps, np.array([[s.position[i] for i in index] for s in states]),
            np.array([[s.velocity[i] for i in index] for s in states]))


def last_exceeding(stamps: np.ndarray, exceeds: np.ndarray) -> float | None:
    """The stamp of the state after the last one where ``exceeds`` holds (the first state, if never);
    None when even the last state exceeds: it never settled."""
    if exceeds[-1]:
        return None
    after = np.flatnonzero(exceeds)
    return float(stamps[after[-1] + 1] if after.size else stamps[0])


def held_after(states, since: float, tolerance: float = 0.002) -> float | None:
    """Seconds from ``since`` until the arm stayed within ``tolerance`` rad of where it ended."""
    stamps, q, _ = columns([s for s in states if s.stamp >= since], ARM)
    held = last_exceeding(stamps, np.abs(q - q[-1]).max(axis=1) >= tolerance)
    return None if held is None else held - since


def travel_after(states, since: float) -> float:
    """How far (rad, the farthest arm joint) the arm went from its first state at ``since`` to its last."""
    _, q, _ = columns([s for s in states if s.stamp >= since], ARM)
    return float(np.abs(q[-1] - q[0]).max())


def rest_after(states, since: float, tolerance: float = 0.01) -> float | None:
    """Seconds from ``since`` until every arm joint stayed slower than ``tolerance`` rad/s."""
    stamps, _, v = columns([s for s in states if s.stamp >= since], ARM)
    rest = last_exceeding(stamps, np.abs(v).max(axis=1) >= tolerance)
    return None if rest is None else rest - since


class Rig:
    """Emulator and node processes, a watching client here, and streaming clients started on demand."""

    def __init__(self, omega: float) -> None:
        self.omega = omega
        self.emulator, port = emulator(500, 1_000_000)          # the servo map's bus
        self.endpoint = free_endpoint()
        # logs to files, not pipes: a pipe nobody reads fills up and blocks the process writing to it
        self.node_log = tempfile.TemporaryFile("w+")
        self.node = subprocess.Popen([PY, "-m", "hardware.cli", "hw", "serve", "--port", port,
                                      "--listen", self.endpoint], cwd=ROOT,
                                     stdout=subprocess.DEVNULL, stderr=self.node_log, text=True)
        self.robot = connect(connect=[self.endpoint], timeout=5.0)
        try:
            self.robot.link.wait_alive("hw", 20.0)
        except Exception as exc:
            self.node_log.seek(0)
            why = self.node_log.read()
            self.close()
            raise RuntimeError(f"the node did not come up ({exc}):\n{why}") from exc
        self.watch = Watch(self.robot)

    def streamer(self) -> subprocess.Popen:
        log = tempfile.TemporaryFile("w+")
        proc = subprocess.Popen([PY, "-c", STREAMER, self.endpoint, str(self.omega)], cwd=ROOT,
                                stdout=subprocess.PIPE, stderr=log, text=True)
        line = proc.stdout.readline().strip()
        if line != "streaming":
            proc.kill()
            proc.wait()
            log.seek(0)
            raise RuntimeError(f"the streaming client did not start:\n{log.read()}")
        return proc

    def close(self) -> None:
        self.robot.close()
        stop(self.node)
        stop(self.emulator)
        self.node_log.close()


def estops(rig: Rig, count: int, rng: random.Random) -> list[dict]:
    client = rig.streamer()
    rows = []
    try:
        for _ in range(count):
            rig.watch.wait_fast()
            time.sleep(rng.uniform(0.0, 0.2))                    # at a different phase of the swing each time
            speed = abs(rig.watch.states[-1].velocity[0])
            engaged = time.time()
            rig.robot.estop.engage("benchmark")
            time.sleep(SETTLE_S)
            status = rig.robot.link.request(rig.robot.link.keys.status, None, m.NodeStatus)
            if status.state != "estop" or status.estop_since is None:
                raise RuntimeError(f"the node is {status.state!r} after an e-stop")
            taken = status.estop_since
            states = rig.watch.since(engaged)
            rows.append({"speed": speed, "delivery_ms": 1000 * (taken - engaged),
                         "held_ms": ms(held_after(states, taken)), "rest_ms": ms(rest_after(states, engaged)),
                         "travel_mrad": 1000 * travel_after(states, taken)})
            rig.robot.estop.release("benchmark")
    finally:
        client.kill()
        client.wait()
    return rows


def watchdog_stops(rig: Rig, count: int, sig: int, rng: random.Random) -> list[dict]:
    rows = []
    for _ in range(count):
        client = rig.streamer()
        try:
            rig.watch.wait_fast()
            time.sleep(rng.uniform(0.0, 0.2))
            speed = abs(rig.watch.states[-1].velocity[0])
            sent = time.time()
            os.kill(client.pid, sig)
            time.sleep(SETTLE_S)
            states = rig.watch.since(sent)
            rows.append({"speed": speed, "rest_ms": ms(rest_after(states, sent)),
                         "travel_mrad": 1000 * travel_after(states, sent)})
        finally:
            client.kill()
            client.wait()
        time.sleep(0.2)                                         # the node drops the vanished stream
    return rows


def ms(seconds: float | None) -> float | None:
    return None if seconds is None else 1000.0 * seconds


def busy(cores: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([PY, "-c", "while True: pass"]) for _ in range(cores)]


def summary(rows: list[dict], field: str, bound: float | None) -> dict:
    values = [r[field] for r in rows]
    settled = np.array([v for v in values if v is not None])
    out = {"n": len(values), "never": len(values) - len(settled),
           "speed_p50": float(np.median([r["speed"] for r in rows]))}
    if len(settled):
        out.update(p50=float(np.percentile(settled, 50)), p95=float(np.percentile(settled, 95)),
                   max=float(settled.max()))
    if bound is not None:
        out["within_bound"] = int((settled <= bound).sum())
    return out


MEASURES = [("e-stop", "delivery_ms", None), ("e-stop", "held_ms", 50.0), ("e-stop", "rest_ms", None),
            ("e-stop", "travel_mrad", None), ("killed client", "rest_ms", 200.0),
            ("killed client", "travel_mrad", None), ("silent client", "rest_ms", None),
            ("silent client", "travel_mrad", None)]


def run(seed: int, quick: bool) -> dict:
    rng = random.Random(seed)
    omega = rng.uniform(1.3, 1.7)                               # rad/s of the swing: peak 1.0-1.4 rad/s
    n_estop, n_watchdog = (6, 3) if quick else (30, 10)
    conditions = []
    for load in ("idle", "busy"):
        burners = busy(os.cpu_count() or 1) if load == "busy" else []
        rig = Rig(omega)
        try:
            time.sleep(0.5)
            raw = {"e-stop": estops(rig, n_estop, rng),
                   "killed client": watchdog_stops(rig, n_watchdog, signal.SIGKILL, rng),
                   "silent client": watchdog_stops(rig, n_watchdog, signal.SIGSTOP, rng)}
            loadavg = os.getloadavg()[0]
        finally:
            rig.close()
            for p in burners:
                p.kill()
                p.wait()
        conditions.append({"load": load, "busy_processes": len(burners), "load_average": loadavg,
                           "stops": {f"{kind}/{field}": summary(raw[kind], field, bound)
                                     for kind, field, bound in MEASURES},
                           "raw": raw})
    return {"seed": seed, "quick": quick, "omega": omega, "cores": os.cpu_count(), "conditions": conditions}


def table(result: dict) -> str:
    lines = [f"{result['cores']} cores; swing {result['omega']:.2f} rad/s; stops while shoulder_pan "
             f"moves > {FAST} rad/s (rad/s: its median speed at the stop)", "",
             f"{'load':5} {'stop':14} {'measure':11} {'n':>3} {'rad/s':>5} {'p50':>7} {'p95':>7} {'max':>7} "
             f"{'bound':>6} {'within':>6} {'never':>5}"]
    for c in result["conditions"]:
        for kind, field, bound in MEASURES:
            s = c["stops"][f"{kind}/{field}"]
            figures = " ".join(f"{s[k]:7.1f}" if k in s else f"{'-':>7}" for k in ("p50", "p95", "max"))
            limit = f"{bound:6.0f} {s['within_bound']:>3}/{s['n'] - s['never']:<2}" if bound else f"{'':6} {'':6}"
            lines.append(f"{c['load']:5} {kind:14} {field:11} {s['n']:3d} {s['speed_p50']:5.2f} {figures} "
                         f"{limit} {s['never']:5d}")
        lines.append(f"{'':5} load average {c['load_average']:.2f} with {c['busy_processes']} busy processes")
    lines.append("\ngoals: e-stop held <= 50 ms after the node took it; killed client's arm at rest <= 200 ms")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="picks the swing's speed and the moments of the stops")
    ap.add_argument("--quick", action="store_true", help="6 e-stops and 3 of each watchdog stop per load")
    ap.add_argument("--json", type=Path, help="write the figures to this file")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))     # a killed run stops its processes too
    result = run(args.seed, args.quick)
    print(table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
