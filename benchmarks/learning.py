"""What learn_table memorises of a tidy table, against the world's truth.

Each episode (seed S + k): the cleaning benchmark's tidy scene
(``generate.tidy(seed, graspable=True)``) on a fresh lockstep robot and
site database, the shipped ``learn_table`` tree, then each memorised place
(map frame, through the table's memorised pose) matched one to one with
the known objects' true positions, nearest pairs first, within
``--within`` (3 cm: the cleaning task's tolerance). Reported per episode
and in all: objects on the table, learned, matched, **missed** (a known
object with no place: the clean throws it away as rubbish once the mess
moves it) and **extra** (a place of no object: a fragment learned as an
object, which no later look finds); and of the matched places, those
**turned** more than ``--yaw-within`` (15 deg, modulo the object's symmetry
as the grade counts it) from the object's true yaw: the clean puts such an
object back turned, and says it is in place. The cleaning benchmark's
episodes fail on all three; this one measures learning alone, in a
fraction of the time.

    .venv/bin/python benchmarks/learning.py [--episodes N] [--seed S] [--quick] [--jobs N] [--json FILE]
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cleaning import run_tree  # noqa: E402
from figures import write_json  # noqa: E402
from hardware.sim import generate  # noqa: E402
from hardware.sim.catalogue import item  # noqa: E402
from hardware.sim.grade import yaw_error  # noqa: E402
from hardware.sim.poses import se2  # noqa: E402
from skills.robots.sim import lockstep  # noqa: E402


def episode(seed: int, within: float, yaw_within: float, work: Path) -> dict:
    """Learn one seeded tidy table on a fresh robot; its memorised places against the truth."""
    scene = work / f"tidy_{seed}.yaml"
    scene.write_text(generate.tidy(seed, graspable=True).to_yaml())
    started = time.perf_counter()
    services = lockstep({"scene": str(scene), "knowledge": str(work / f"site_{seed}.db")})
    try:
        truth = services.sim.truth()
        world_T_map = se2(*truth["base_pose"]) @ np.linalg.inv(se2(*truth["odometry"]))   # map = odom here
        outcome, failures = run_tree(services, "learn_table", {}, None)
        known = {o["name"]: np.array(o["position"][:2]) for o in truth["objects"]
                 if o["kind"] == "known" and o["table"] is not None}
        table_yaw = {t["name"]: t["pose"][2] for t in truth["tables"]}
        items = {o["name"]: item(o["item"]) for o in truth["objects"] if o["name"] in known}
        # the yaw perception gives is its footprint's long side's; the catalogue's x is its first size
        true_yaw = {o["name"]: table_yaw[o["table"]] + o["table_pose"][2]
                    + (math.pi / 2 if items[o["name"]].size[0] < items[o["name"]].size[1] else 0.0)
                    for o in truth["objects"] if o["name"] in known}
        out = {"seed": seed, "learned": outcome.result, "objects": len(known), "failures": failures[-2:]}
        table = services.knowledge.table("table") if outcome.result == "success" else None
        if table is None:
            return {**out, "places": 0, "matched": 0, "missed": sorted(known), "extra": [], "turned": [],
                    "wall_time": round(time.perf_counter() - started, 1)}
        world_T_table = world_T_map @ table.pose
        placements = services.knowledge.db.layout("table").placements
        places = {p.name: (world_T_table @ [p.x, p.y, 0.0, 1.0])[:2] for p in placements}
        yaws = {p.name: math.atan2(world_T_table[1, 0], world_T_table[0, 0]) + p.yaw for p in placements}
        pairs = sorted((float(np.linalg.norm(xy - places[n])), n, o) for n in places for o, xy in known.items())
        matched: dict[str, tuple[str, float]] = {}
        for d, name, obj in pairs:
            if d <= within and name not in matched and obj not in {o for o, _ in matched.values()}:
                matched[name] = (obj, d)
        found = {o for o, _ in matched.values()}
        turns = {obj: math.degrees(yaw_error(items[obj], yaws[name], true_yaw[obj]))
                 for name, (obj, _) in matched.items()}
        return {**out, "places": len(places), "matched": len(matched),
                "missed": sorted(set(known) - found), "extra": sorted(set(places) - set(matched)),
                "turned": sorted(f"{o} {t:.0f} deg" for o, t in turns.items() if t > yaw_within),
                "error_cm": round(100 * max((d for _, d in matched.values()), default=0.0), 1),
                "yaw_error_deg": round(max(turns.values(), default=0.0), 1),
                "wall_time": round(time.perf_counter() - started, 1)}
    finally:
        services.close()


def table(episodes: list[dict]) -> str:
    rows = [" seed  objects  learned  matched  missed  extra  turned  worst cm  worst deg  what"]
    for e in episodes:
        what = "; ".join(filter(None, [
            e["learned"] if e["learned"] != "success" else "",
            ("missed " + ", ".join(e["missed"])) if e["missed"] else "",
            ("extra " + ", ".join(e["extra"])) if e["extra"] else "",
            ("turned " + ", ".join(e["turned"])) if e["turned"] else ""]))
        rows.append(f"{e['seed']:5d}  {e['objects']:7d}  {e['places']:7d}  {e['matched']:7d}  {len(e['missed']):6d}  "
                    f"{len(e['extra']):5d}  {len(e['turned']):6d}  {e.get('error_cm', 0.0):8.1f}  "
                    f"{e.get('yaw_error_deg', 0.0):9.1f}  {what}")
    s = summary(episodes)
    rows.append(f"  all  {s['objects']:7d}  {s['places']:7d}  {s['matched']:7d}  {s['missed']:6d}  {s['extra']:5d}"
                f"  {s['turned']:6d}                       episodes all right: {s['exact']} / {s['episodes']}")
    return "\n".join(rows)


def summary(episodes: list[dict]) -> dict:
    total = {k: sum(e[k] for e in episodes) for k in ("objects", "places", "matched")}
    missed, extra, turned = (sum(len(e[k]) for e in episodes) for k in ("missed", "extra", "turned"))
    return {"episodes": len(episodes), **total, "missed": missed, "extra": extra, "turned": turned,
            "exact": sum(not e["missed"] and not e["extra"] and not e["turned"] for e in episodes),
            "matched_share": round(total["matched"] / total["objects"], 4) if total["objects"] else math.nan,
            "wall_time_mean": round(sum(e["wall_time"] for e in episodes) / len(episodes), 1)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0, help="the first episode's seed (the others follow)")
    p.add_argument("--quick", action="store_true", help="4 episodes")
    p.add_argument("--within", type=float, default=0.03, help="metres a place may be off its object (default 0.03)")
    p.add_argument("--yaw-within", type=float, default=15.0,
                   help="degrees a matched place's yaw may be off its object's (default 15)")
    p.add_argument("--jobs", type=int, default=1, help="episodes at once, each in its own process")
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    n = 4 if args.quick else args.episodes
    # a fresh process per episode: one that ran others before learned differently (seed 43's tea box,
    # 1 deg off alone, was learned 22 deg turned after other episodes in its process)
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(
            args.jobs, mp_context=multiprocessing.get_context("spawn"), max_tasks_per_child=1) as pool:
        episodes = list(pool.map(episode, range(args.seed, args.seed + n), [args.within] * n,
                                 [args.yaw_within] * n, [Path(tmp)] * n))
    print(table(episodes))
    if args.json:
        write_json(args.json, {"seed": args.seed, "within": args.within, "yaw_within": args.yaw_within,
                               "summary": summary(episodes),
                               "episodes": episodes})
    return 0


if __name__ == "__main__":
    sys.exit(main())
