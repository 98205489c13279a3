"""Staging and answer keys for the motion skills' tests (tests only: they read ground truth).

The skills never see the truth. What stands in for perception here is the
truth *as the robot's own frames carry it*: a pose in the simulated world
goes into the odometry frame through the true and the odometry base poses
(as the lockstep camera reports its poses), then into the map frame
through the localisation's ``map_T_odom``, exactly the chain the
perception skills use, so a localisation error shows up here as it would
there.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np

from hardware.sim import catalogue, generate
from hardware.sim.poses import inverse, se2, yaw_of
from skill_runs import failures, run_skills  # noqa: F401  (failures: re-exported for the tests)
from skills.types import DebrisRegion, SceneObject, TableEstimate

ROUND = ("cylinder", "can", "cup", "mug", "bowl", "lathe", "bottle", "ball", "cone", "vase", "jar", "plate")


def skills() -> dict:
    """The motion skills by their YAML names (the coordinator registers them as entry points)."""
    from skills.discard import Discard
    from skills.grasp import Grasp
    from skills.localise import Localise
    from skills.map_room import MapRoom
    from skills.navigate_to import NavigateTo
    from skills.place import Place
    from skills.plan_and_move import PlanAndMove
    from skills.restore_object import RestoreObject
    from skills.retreat import Retreat
    from skills.teach_bins import TeachBins
    from skills.vacuum_regions import VacuumRegions

    return {"map_room": MapRoom, "localise": Localise, "navigate_to": NavigateTo, "teach_bins": TeachBins,
            "plan_and_move": PlanAndMove, "grasp": Grasp, "place": Place, "retreat": Retreat,
            "restore_object": RestoreObject, "discard": Discard, "vacuum_regions": VacuumRegions}


BLACKBOARD = """
blackboard:
  robot_pose: Pose2D
  table: TableEstimate
  objects: "list[SceneObject]"
  object: SceneObject
  held: Held
  debris: "list[DebrisRegion]"
  bin: str
  goal: Pose2D
"""


def run(services, root: str, blackboard=None, record=None):
    """Run a tree of ``root`` (YAML, indented under ``root:``) on lockstep ``services``; (outcome, blackboard, entries)."""
    return run_skills(services, BLACKBOARD + "root:\n" + root, skills(), record=record, blackboard=blackboard)


def world(services):
    return services.sim.holder.world


def map_T_world(services) -> np.ndarray:
    """The world as the robot's frames see it: odometry from the true and odometry base poses, then localisation."""
    w = world(services)
    with w.lock:
        odom_T_world = w.odom_base_matrix() @ inverse(w.base_pose_matrix())
    return services.localisation.map_T_odom() @ odom_T_world


def true_map_T_world(services) -> np.ndarray:
    """Where the map frame really is: the start pose the room was mapped from (odometry started there)."""
    return inverse(se2(*world(services).scene.base))


def true_pose(services) -> tuple[float, float, float]:
    """Where the base truly is, in the map frame (x, y, yaw)."""
    m = true_map_T_world(services) @ world(services).base_pose_matrix()
    return float(m[0, 3]), float(m[1, 3]), yaw_of(m)


def stand_at(services, pose) -> None:
    """Put the base at world ``pose`` (x, y, yaw) as a drive would have: odometry moves with it, no new drift."""
    w = world(services)
    with services.sim.holder.lock:
        m = w.odom_base_matrix() @ inverse(w.base_pose_matrix()) @ se2(*pose)
        w.base.pose = np.array(pose, float)
        w.base.odom = np.array([m[0, 3], m[1, 3], yaw_of(m)])


def pose_gap(a, b) -> tuple[float, float]:
    """(m, deg) between two poses (x, y, yaw)."""
    turn = (a[2] - b[2] + math.pi) % (2 * math.pi) - math.pi
    return math.hypot(a[0] - b[0], a[1] - b[1]), abs(math.degrees(turn))


@contextmanager
def bumps(services):
    """The base moves the simulator refused while the block runs (true poses that would have collided)."""
    base = world(services).base
    check, refused = base.collides, []

    def collides(pose):
        hit = check(pose)
        if hit:
            refused.append(tuple(float(v) for v in pose))
        return hit

    base.collides = collides
    try:
        yield refused
    finally:
        del base.collides


def base_at_rest(services) -> bool:
    """Nothing commands the base and it measures no motion."""
    return not services.sim.holder.base_command.any() and not any(services.base.odometry().velocity)


def arm_at_rest(services) -> bool:
    state = services.arm.state()
    return not state.moving.any() and float(np.max(np.abs(state.velocity))) < 1e-4


def halt_took(entries, node: str) -> float:
    """Robot seconds from ``node``'s halt to its having stopped (inf if it never reported stopping)."""
    times = {e["message"]: e["t"] for e in entries if e["kind"] == "halt" and e["node"].endswith(node)}
    return times["halted"] - times["halting"] if {"halting", "halted"} <= set(times) else math.inf


def memorise_table(services, name: str = "table") -> None:
    """What learn_table leaves in the knowledge store: the table's pose in the map frame, size, height."""
    w = world(services)
    t = w.scene.tables[0]
    pose = map_T_world(services) @ w.table_frame(t.name)
    services.knowledge.put(f"table/{name}/pose", {"pose": pose}, {"size": list(t.spec.size), "height": t.spec.height})


def docked_on_table_with(tmp_path, *placed: tuple[str, tuple[float, float]]):
    """The lockstep robot docked at a tidy table of seed 3 with only ``placed`` (item, table-frame x, y) on
    it, at yaw 0; the caller closes it."""
    from skills.robots.sim import lockstep

    scene = generate.tidy(3, n_objects=0)
    for item, at in placed:
        scene.place(item, at, yaw=0.0)
    path = tmp_path / "scene.yaml"
    path.write_text(scene.to_yaml())
    services = lockstep({"scene": str(path), "knowledge": str(tmp_path / "site.db")})
    dock(services)
    return services


def dock(services) -> None:
    """Map the room, memorise the table where it stands and dock the base at its near side."""
    outcome, _, entries = run(services, "  sequence: [plan_and_move, map_room]\n")
    assert outcome.result == "success", failures(entries)
    memorise_table(services)
    outcome, _, entries = run(services, "  navigate_to: {goal: table}\n")
    assert outcome.result == "success", failures(entries)


def bins_in_table_frame(services) -> dict[str, tuple[float, float]]:
    """The bins' centres in the table frame, as an operator would measure them (to the centimetre)."""
    w = world(services)
    table_T_world = inverse(w.table_frame(w.scene.tables[0].name))
    out = {}
    for b in w.scene.bins:
        p = table_T_world @ np.array([*b.position, 0.72, 1.0])
        out[b.spec.accepts] = (round(float(p[0]), 2), round(float(p[1]), 2))
    return out


def table_estimate(services, name: str = "table") -> TableEstimate:
    w = world(services)
    t = w.scene.tables[0]
    return TableEstimate(name, map_T_world(services) @ w.table_frame(t.name), tuple(t.spec.size), t.spec.height)


def scene_objects(services, seed: int | None = None) -> list[SceneObject]:
    """The objects on the table as perception would report them; known ones with their tidy pose (``seed``)."""
    w = world(services)
    tidy = {o.name: o.pose for o in generate.tidy(seed).objects} if seed is not None else {}
    out = []
    for k, o in enumerate(w.ground_truth().objects):
        if o.table is None or o.held or o.bin:
            continue
        item = catalogue.item(o.item)
        x, y, yaw = o.table_pose
        shape = "cylinder" if item.shape in ROUND else "box"
        known = o.kind == "known"
        target = tidy.get(o.name) if known else None
        in_place = None
        out.append(SceneObject(f"obj{k}", (float(x), float(y)), float(yaw), tuple(float(v) for v in item.size),
                               shape, label=o.name if known else None, likelihood=1.0 if known else 0.0,
                               confidence=1.0 if known else 0.0,
                               material=o.material, burnable=o.burnable if not known else None,
                               target=tuple(target) if target is not None else None, in_place=in_place))
    return out


def debris_regions(services) -> list[DebrisRegion]:
    out = []
    for d in world(services).ground_truth().debris:
        if d.box_table is None:
            continue
        x0, y0, x1, y1 = d.box_table
        out.append(DebrisRegion(d.name, (x0, y0, x1, y1), (x1 - x0) * (y1 - y0)))
    return out


def work_on(services, name: str, seed: int | None = None) -> dict:
    """The blackboard of a skill handling object ``name``: table, objects (see :func:`scene_objects`), object."""
    objects = scene_objects(services, seed)
    where = truth_object(services, name).table_pose
    return {"table": table_estimate(services), "objects": objects,
            "object": next(o for o in objects if math.dist(o.position, where[:2]) < 1e-6)}


def stowed(services) -> bool:
    return bool(np.max(np.abs(services.arm.state().position - services.motion.named["stow"])) < 1e-3)


def truth_object(services, name: str):
    return next(o for o in world(services).ground_truth().objects if o.name == name)


def pose_error(services, name: str, target) -> tuple[float, float]:
    """(m, deg) between an object's true table pose and ``target`` (x, y, yaw)."""
    o = truth_object(services, name)
    if o.table_pose is None:
        return math.inf, math.inf
    x, y, yaw = o.table_pose
    turn = (yaw - target[2] + math.pi) % (2 * math.pi) - math.pi
    return math.hypot(x - target[0], y - target[1]), abs(math.degrees(turn))


def debris_left(services, name: str) -> float:
    d = next(d for d in world(services).ground_truth().debris if d.name == name)
    return d.particles / max(d.initial, 1)
