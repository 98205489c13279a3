"""Recognition where the cleaning task needs it: the messy table seen from clean_table's views.

``benchmarks/recognition.py`` replicates the paper's experiments (objects
turned in front of the camera at fixed distances). The task asks something
else: after ``learn_table`` has memorised a tidy table from its viewpoint,
the stage hand moves the objects about (new places, new headings) and adds
rubbish, and the robot must tell each object it sees from clean_table's
three head poses as known (and which) or rubbish. Each seeded episode, on
a fresh lockstep robot:

1. the tidy scene (``generate.tidy(seed, graspable=True)``), the shipped
   ``learn_table`` tree;
2. the tidy table looked at from the three views: the label most often
   given to each simulated object there names it (a learned name the tidy
   view never gives to one object is left out of the answer key);
3. the mess of the same seed, looked at from the same views: every object
   detected, recognised (the perception service, as ``recognize_objects``)
   and compared with the simulator's entity under most of its pixels.

Verdicts: ``right`` (a known object with its own label, rubbish as
rubbish), ``known_as_rubbish`` (the error that throws a known object
away), ``rubbish_as_known`` (the one that leaves rubbish on the table),
``known_as_other`` (another known object's label). Each object counts
once per view that detects it.

With ``--thresholds 0.15,0.3`` the same detections are also recognised
with those unknown thresholds, side by side.

    .venv/bin/python benchmarks/task_recognition.py [--episodes N] [--seed S] [--quick] [--json FILE]
                                                   [--thresholds T1,T2,...]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import trees  # noqa: E402
from executive.loader import Loader  # noqa: E402
from executive.runner import Runner  # noqa: E402
from hardware.sim import generate  # noqa: E402
from skills.robots.sim import lockstep  # noqa: E402

VIEWS = ((0.0, 0.4), (0.35, 0.5), (-0.35, 0.5))      # clean_table's default views
VERDICTS = ("right", "known_as_rubbish", "rubbish_as_known", "known_as_other")
LOOK = """
name: look
blackboard:
  robot_pose: Pose2D
  observation: Observation
  observations: {type: "list[Observation]", default: []}
  table_seen: TableEstimate
  objects: "list[SceneObject]"
root:
  sequence:
    - subtree: {tree: go_to_viewpoint, params: {table: table}, remap: {robot_pose: $robot_pose}}
    - observe: {heads: [[%s, %s]]}
    - detect_table: {learned: table, table: $table_seen}
    - detect_objects: {table: $table_seen}
    - selector:
        - recognize_objects: {table: table, min_confidence: 0.0}
        - succeed
"""


def run(services, tree) -> dict:
    Runner(tree, services=services, clock=services.clock.runner_clock()).run()
    return dict(tree.runtime.blackboard.storage)


def look(services, thresholds=()) -> list[tuple[str, object, dict]]:
    """(simulated entity, SceneObject, {threshold: its label then}) for every object detected from each view.

    The same detections are recognised again with each unknown threshold
    (labels are assigned jointly, so a threshold changes more than one).
    """
    out = []
    perception = services.perception
    matching = perception.settings.matching
    default = matching.unknown_threshold
    for pan, tilt in VIEWS:
        bb = run(services, Loader().load_text(LOOK % (pan, tilt)))
        if not bb.get("objects"):
            continue
        labels = services.sim.holder.world.ground_truth().labels(bb["observation"].frame)
        others = {}
        try:
            for t in thresholds:
                matching.unknown_threshold = t
                others[t] = perception.recognize(bb["observation"], bb["objects"], "table")
        finally:
            matching.unknown_threshold = default
        for k, o in enumerate(bb["objects"]):
            ids, counts = np.unique(labels.tof[o.detail.tof_mask], return_counts=True)
            out.append((labels.entities[int(ids[np.argmax(counts)])].name, o,
                        {t: seen[k].label for t, seen in others.items()}))
    return out


def answer_key(seen) -> dict[str, str]:
    """Simulated object -> the learned name the tidy views give it most often (each name once)."""
    votes = Counter((truth, o.label) for truth, o, _ in seen if o.label)
    key: dict[str, str] = {}
    for (truth, label), _ in votes.most_common():
        if truth not in key and label not in key.values():
            key[truth] = label
    return key


def _verdict(got: str | None, want: str | None) -> str:
    return ("right" if got == want else "known_as_rubbish" if got is None else
            "rubbish_as_known" if want is None else "known_as_other")


def episode(seed: int, work: Path, thresholds=()) -> dict:
    scene = work / f"tidy_{seed}.yaml"
    scene.write_text(generate.tidy(seed, graspable=True).to_yaml())
    services = lockstep({"scene": str(scene), "knowledge": str(work / f"site_{seed}.db")})
    started = time.perf_counter()
    try:
        learned = Runner(Loader().load(trees.path("learn_table"), {}), services=services,
                         clock=services.clock.runner_clock()).run()
        if learned.result != "success":
            return {"seed": seed, "learned": learned.result, "rows": []}
        key = answer_key(look(services))
        services.sim.mess(seed, graspable=True)
        kinds = {o["name"]: o["kind"] for o in services.sim.truth()["objects"]}
        rows = []
        for truth, o, at in look(services, thresholds):
            kind = kinds.get(truth)
            if kind is None or (kind == "known" and truth not in key):
                continue                   # the table itself, or a known object the tidy views never named
            want = key.get(truth) if kind == "known" else None
            rows.append({"truth": truth, "kind": kind, "want": want, "got": o.label,
                         "verdict": _verdict(o.label, want),
                         "at_threshold": {str(t): _verdict(label, want) for t, label in at.items()},
                         "confidence": round(o.confidence, 3), "likelihood": round(o.likelihood, 4),
                         "size": [round(v, 3) for v in o.size]})
        return {"seed": seed, "learned": "success", "rows": rows,
                "wall_time": round(time.perf_counter() - started, 1)}
    finally:
        services.close()


def summary(episodes: list[dict], threshold: float | None = None) -> dict:
    """The figures of the default verdicts, or of those at one of the extra ``--thresholds``."""
    rows = [r for e in episodes for r in e["rows"]]
    if threshold is not None:
        rows = [dict(r, verdict=r["at_threshold"][str(threshold)]) for r in rows]
    counts = Counter(r["verdict"] for r in rows)
    known = [r for r in rows if r["kind"] == "known"]
    rubbish = [r for r in rows if r["kind"] == "rubbish"]

    def share(items, verdict):
        return round(sum(r["verdict"] == verdict for r in items) / len(items), 3) if items else None

    return {"sightings": len(rows), "counts": {v: counts.get(v, 0) for v in VERDICTS},
            "known_sightings": len(known), "rubbish_sightings": len(rubbish),
            "known_right": share(known, "right"), "known_as_rubbish": share(known, "known_as_rubbish"),
            "known_as_other": share(known, "known_as_other"),
            "rubbish_right": share(rubbish, "right"), "rubbish_as_known": share(rubbish, "rubbish_as_known"),
            "right": share(rows, "right")}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--seed", type=int, default=0, help="the first episode's seed (episode k uses seed + k)")
    p.add_argument("--quick", action="store_true", help="2 episodes")
    p.add_argument("--json", type=Path, help="write the figures here")
    p.add_argument("--thresholds", type=lambda v: [float(x) for x in v.split(",")], default=[],
                   help="also recognise each view with these unknown thresholds (comma-separated)")
    args = p.parse_args(argv)
    n = 2 if args.quick else args.episodes
    if n < 1:
        p.error("--episodes must be at least 1")
    episodes = []
    print(f"{'seed':>5} {'sightings':>9} " + " ".join(f"{v:>16}" for v in VERDICTS), flush=True)
    with tempfile.TemporaryDirectory(prefix="tablebot-task-recognition-") as tmp:
        for k in range(n):
            e = episode(args.seed + k, Path(tmp), args.thresholds)
            episodes.append(e)
            c = Counter(r["verdict"] for r in e["rows"])
            print(f"{e['seed']:>5} {len(e['rows']):>9} " + " ".join(f"{c.get(v, 0):>16}" for v in VERDICTS)
                  + ("" if e["learned"] == "success" else f"  learn_table: {e['learned']}"), flush=True)
    s = summary(episodes)
    pct = lambda v: "-" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    print(f"\n{n} episodes (seeds {args.seed}-{args.seed + n - 1}), {s['sightings']} sightings: "
          f"right {pct(s['right'])}")
    print(f"  known objects ({s['known_sightings']}): right {pct(s['known_right'])}, taken for rubbish "
          f"{pct(s['known_as_rubbish'])}, for another {pct(s['known_as_other'])}")
    print(f"  rubbish ({s['rubbish_sightings']}): right {pct(s['rubbish_right'])}, taken for a known object "
          f"{pct(s['rubbish_as_known'])}")
    at = {}
    if args.thresholds:
        print(f"\n{'unknown threshold':>17} {'known right':>11} {'known as rubbish':>16} {'known as other':>14} "
              f"{'rubbish right':>13} {'rubbish as known':>16}")
        for t in args.thresholds:
            a = at[str(t)] = summary(episodes, t)
            print(f"{t:>17.3f} {pct(a['known_right']):>11} {pct(a['known_as_rubbish']):>16} "
                  f"{pct(a['known_as_other']):>14} {pct(a['rubbish_right']):>13} {pct(a['rubbish_as_known']):>16}")
    if args.json:
        args.json.write_text(json.dumps({"seed": args.seed, "views": [list(v) for v in VIEWS], "summary": s,
                                         "at_threshold": at, "episodes": episodes}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
