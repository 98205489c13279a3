"""The cleaning task end to end: seeded episodes of learn, mess and clean, graded by the world's truth.

Each episode (seed S + k): a tidy scene of objects the gripper can hold
(``generate.tidy(seed, graspable=True)``) on a fresh simulated robot and
site database; ``learn_table``; the stage hand makes the mess of the same
seed; ``clean_table``; then :func:`hardware.sim.grade.grade` compares the
world with the tidy one: every known object within 3 cm and 15 deg of its
memorised pose, every rubbish item in its correct bin, >= 95 % of the
debris removed. Reported: the success rate, the rate of each criterion,
robot time and wall time per episode (and their ratio), the robot's own
verdict (clean_table's exit) and, for each failed episode, what was wrong.

The default robot is ``sim_lockstep`` (the same world, skills and
planners, in virtual time) with repeatable timing, so an episode's result
is a function of its seed and the code: each episode runs in a fresh
process (OMPL's generator is process-wide: a batch must not change what
one seed gives), ``--jobs`` of them at once (wall time then counts the
shared cores: measure it with one job). ``--timing wall`` lets robot time
follow the wall clock while software thinks, as on the robot; ``--robot
sim`` runs the whole stack in real time (Zenoh, hardware node, emulated
servos), for a few episodes.

    .venv/bin/python benchmarks/cleaning.py [--episodes N] [--seed S] [--quick] [--json FILE]
                                            [--robot sim_lockstep|sim] [--timing repeatable|wall]
                                            [--jobs N] [--records DIR]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import multiprocessing
import signal
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import trees  # noqa: E402
from executive.loader import Loader  # noqa: E402
from executive.record import RunRecord  # noqa: E402
from executive.runner import Runner  # noqa: E402
from hardware.sim import catalogue, generate  # noqa: E402
from hardware.sim.grade import grade  # noqa: E402
from hardware.sim.lockstep import TIMINGS  # noqa: E402
from hardware.sim.mass import mass  # noqa: E402
from skills.robots.sim import full_stack, lockstep  # noqa: E402


def run_tree(services, name: str, params: dict, record: Path | None, weighings: list | None = None):
    """One shipped tree on ``services``; (outcome, the failure messages in order). ``weighings`` gets
    each weighing of ``discard`` beside the mass of what the hand truly held."""
    failures: list[str] = []

    def collect(_runner, batch) -> None:
        failures.extend(f"{e['node'].split('/')[-1]}: {e['message']}" for e in batch
                        if e["kind"] in ("failure", "error"))
        for e in batch:
            if weighings is not None and e["kind"] == "event" and "mass" in e.get("data", {}):
                weighings.append(_weighing(services, e))

    tree = Loader().load(trees.path(name), params)
    clock = getattr(services.clock, "runner_clock", None)
    runner = Runner(tree, services=services, clock=clock() if clock else None, observers=[collect],
                    record=RunRecord(record) if record else None)
    return runner.run(), failures


def episode(seed: int, robot: str, timing: str, rounds: int, work: Path, records: Path | None) -> dict:
    """Learn, mess, clean and grade one seeded scene on a fresh robot."""
    scene = work / f"tidy_{seed}.yaml"
    scene.write_text(generate.tidy(seed, graspable=True).to_yaml())
    started = time.perf_counter()
    config = {"scene": str(scene), "knowledge": str(work / f"site_{seed}.db")}
    services = lockstep({**config, "timing": timing}) if robot == "sim_lockstep" else full_stack(config)
    robot_start = _robot_time(services)
    out: dict = {"seed": seed}
    try:
        tidy = services.sim.truth()
        learned, _ = run_tree(services, "learn_table", {}, records / f"{seed}-learn_table" if records else None)
        out["learned"] = learned.result
        if learned.result != "success":
            out.update(success=False, known=False, rubbish=False, debris=False, debris_removed=0.0,
                       verdict="not run", problems=[f"learn_table: {learned.result}"])
            return out
        messy = services.sim.mess(seed, graspable=True)
        out["mess"] = {"moved": sum(1 for o in messy["objects"] for t in tidy["objects"]
                                    if o["name"] == t["name"] and o["position"] != t["position"]),
                       "rubbish": sum(o["kind"] == "rubbish" for o in messy["objects"]),
                       "debris": len(messy["debris"])}
        weighings: list[dict] = []
        cleaned, failures = run_tree(services, "clean_table", {"max_rounds": rounds},
                                     records / f"{seed}-clean_table" if records else None, weighings)
        out["weighings"] = weighings
        now = services.sim.truth()
        g = grade(tidy, now)
        out.update(known_in_place=list(g.known_count), rubbish_in_bin=list(g.rubbish_count))
        out.update(success=g.success, known=g.known, rubbish=g.rubbish, debris=g.debris,
                   debris_removed=round(g.debris_removed, 4),
                   debris_particles_removed=round(1.0 - now["debris_particles_remaining"], 4),
                   verdict=cleaned.result, problems=g.problems,
                   last_failures=failures[-3:])
    finally:
        out["robot_time"] = round(_robot_time(services) - robot_start, 1)
        services.close()
        out["wall_time"] = round(time.perf_counter() - started, 1)
    return out


def _weighing(services, event: dict) -> dict:
    """A weighing event beside the truth: the item the hand holds while the event arrives (the
    robot has yet to drive to the bin) and its simulated mass."""
    truth = services.sim.truth()
    held = truth["held"]
    item = catalogue.item(next(o["item"] for o in truth["objects"] if o["name"] == held)) if held else None
    return {"held": held, "material": item.material if item else None,
            "true_mass": round(mass(item), 4) if item else None, "mass": event["data"]["mass"],
            "sigma": event["data"]["sigma"], "message": event["message"]}


def _robot_time(services) -> float:
    clock = services.clock
    return clock.robot_time() if hasattr(clock, "robot_time") else clock.now()


def summary(episodes: list[dict]) -> dict:
    n = len(episodes)

    def rate(key: str) -> float:
        return round(sum(bool(e.get(key)) for e in episodes) / n, 3) if n else 0.0

    def share(key: str) -> float | None:
        done, total = (sum(e.get(key, (0, 0))[i] for e in episodes) for i in (0, 1))
        return round(done / total, 3) if total else None

    weighed = [w for e in episodes for w in e.get("weighings", []) if w["true_mass"] is not None]
    errors = [abs(w["mass"] - w["true_mass"]) for w in weighed]
    robot = sum(e["robot_time"] for e in episodes)
    wall = sum(e["wall_time"] for e in episodes)
    return {"episodes": n, "success_rate": rate("success"), "known_rate": rate("known"),
            "rubbish_rate": rate("rubbish"), "debris_rate": rate("debris"),
            "known_objects_in_place": share("known_in_place"), "rubbish_items_in_bin": share("rubbish_in_bin"),
            "verdict_tidy_rate": round(sum(e.get("verdict") == "success" for e in episodes) / n, 3) if n else 0.0,
            "robot_time_mean": round(robot / n, 1) if n else 0.0, "wall_time_mean": round(wall / n, 1) if n else 0.0,
            "wall_per_robot": round(wall / robot, 3) if robot else None,
            "weighings": len(weighed),
            "weighing_error_mean": round(sum(errors) / len(errors), 4) if errors else None,
            "weighing_error_max": round(max(errors), 4) if errors else None,
            "weighings_changing_the_bin": sum("NIR said" in w["message"] for w in weighed)}


def _die_with_parent() -> None:
    """An episode's process ends when the benchmark does (killed, it left them running for an hour)."""
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)           # PR_SET_PDEATHSIG (Linux)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--seed", type=int, default=0, help="the first episode's seed (episode k uses seed + k)")
    p.add_argument("--quick", action="store_true", help="3 episodes")
    p.add_argument("--json", type=Path, help="write the figures here")
    p.add_argument("--robot", choices=("sim_lockstep", "sim"), default="sim_lockstep")
    p.add_argument("--rounds", type=int, default=3, help="clean_table's max_rounds (default 3)")
    p.add_argument("--records", type=Path, help="keep each run's record here (default: none)")
    p.add_argument("--timing", choices=TIMINGS, default="repeatable",
                   help="sim_lockstep's timing (default repeatable: a seed's episode is the same every run)")
    p.add_argument("--jobs", type=int, default=1, help="episodes at once, each in its own process (default 1)")
    args = p.parse_args(argv)
    n = 3 if args.quick else args.episodes
    if n < 1 or args.jobs < 1:
        p.error("--episodes and --jobs must be at least 1")
    episodes = []
    print(f"{'seed':>5} {'result':>8} {'known':>6} {'rubbish':>8} {'debris':>7} {'robot s':>8} {'wall s':>7}  "
          f"verdict  problems", flush=True)
    with tempfile.TemporaryDirectory(prefix="tablebot-cleaning-") as tmp, \
            ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn"),
                                max_tasks_per_child=1, initializer=_die_with_parent) as pool:
        runs = [pool.submit(episode, args.seed + k, args.robot, args.timing, args.rounds, Path(tmp), args.records)
                for k in range(n)]
        for run in runs:
            e = run.result()
            episodes.append(e)
            print(f"{e['seed']:>5} {'ok' if e['success'] else 'FAIL':>8} {_yes(e['known']):>6} "
                  f"{_yes(e['rubbish']):>8} {e['debris_removed'] * 100:>6.0f}% {e['robot_time']:>8.1f} "
                  f"{e['wall_time']:>7.1f}  {e['verdict']:<8} {'; '.join(e['problems'])[:150]}", flush=True)
            if args.json:       # after every episode: a long run cut short keeps what it measured
                _write(args, episodes, complete=len(episodes) == n)
    s = summary(episodes)
    timing = f", {args.timing} timing" if args.robot == "sim_lockstep" else ""
    print(f"\n{s['episodes']} episodes ({args.robot}{timing}, seeds {args.seed}-{args.seed + n - 1}): "
          f"success {s['success_rate'] * 100:.0f} % (goal >= 98 %; the paper's robot 70 %)")
    print(f"  known objects back {s['known_rate'] * 100:.0f} %, rubbish in the right bin {s['rubbish_rate'] * 100:.0f} %, "
          f"debris >= 95 % removed {s['debris_rate'] * 100:.0f} %, robot said tidy {s['verdict_tidy_rate'] * 100:.0f} %")
    print(f"  objects: known ones in place {s['known_objects_in_place']}, rubbish items in the right bin "
          f"{s['rubbish_items_in_bin']} (shares of all, over the episodes)")
    print(f"  robot time {s['robot_time_mean']:.0f} s, wall time {s['wall_time_mean']:.0f} s per episode: "
          f"wall / robot {s['wall_per_robot']} (goal <= 0.2)")
    if s["weighings"]:
        print(f"  weighings {s['weighings']}: error mean {s['weighing_error_mean'] * 1e3:.1f} g, max "
              f"{s['weighing_error_max'] * 1e3:.1f} g; the weight changed the NIR's bin "
              f"{s['weighings_changing_the_bin']} times")
    return 0


def _write(args, episodes: list[dict], complete: bool) -> None:
    """The figures so far, replacing the file whole (written aside, then renamed)."""
    data = {"robot": args.robot, "timing": args.timing, "jobs": args.jobs, "seed": args.seed,
            "rounds": args.rounds, "complete": complete, "summary": summary(episodes), "episodes": episodes}
    part = args.json.with_name(args.json.name + ".part")
    part.write_text(json.dumps(data, indent=1))
    part.replace(args.json)


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


if __name__ == "__main__":
    sys.exit(main())
