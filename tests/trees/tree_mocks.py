"""Mocked cleaning skills over a small table scene, for the tree tests of the cleaning trees.

:class:`Scene` is what the mocked perception reports and what the mocked
motions change: the objects each view shows (known ones with their
memorised place, rubbish with its material), the debris, how often a
verdict is unsure or a pick slips. Restoring, discarding and vacuuming
update it, and ``verify_tidy`` judges it, so a round sees what the rounds
before it left. The mocks write the values of ``skills.types``.

A mock writes only when it succeeds, so an unsure recognition mocked here
fails without writing (for the material: no usable reading). Where a tree
goes on with the verdicts an unsure skill wrote before failing,
:func:`unsure` stands in for the skill.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from py_trees.common import Status

from executive.loader import Loader
from executive.nodes import SkillNode
from executive.registry import SkillRegistry
from executive.skill import Skill
from executive.testing import Call, Mock
from skills.types import DebrisRegion, Observation, Pose2D, SceneObject, TableEstimate, TidyVerdict

START = Pose2D(0.0, 0.0, 0.0)           # where localisation puts the robot
VIEWPOINT = Pose2D(0.3, 0.0, 0.0)       # where go_to_viewpoint stops
DOCKED = Pose2D(0.55, 0.0, 0.0)         # at the table's edge (recognise's closer look)
SIDE = Pose2D(1.1, 0.62, -1.57)         # the table side nearest an object (discard_rubbish's last look)
RELOCALISED = Pose2D(0.33, 0.07, 0.04)  # find_table's re-localisation
BESIDE = {"+y": Pose2D(1.0, 0.9, -1.57), "-y": Pose2D(1.0, -0.9, 1.57)}   # sweep_debris's two sides
TABLE = TableEstimate("table", np.eye(4), (1.2, 0.8), 0.72, offset=0.01)
BURNABLE = {"wood", "fabric", "paper"}

# Mock patterns: each skill node of clean_table but observe matches exactly one (observers() mocks those).
LOCALISE = "clean_table/sequence/localise/localise"
SEARCH_WIDER = "**/search_wider"
RELOCALISE = "**/tidy_view/sequence/find_table/selector/relocalise/localise"   # the view's first look
DEBRIS_RELOCALISE = "**/look_for_debris/find_table/selector/relocalise/localise"   # its look for debris
SWEEP_RELOCALISE = "**/debris_from_side/**/relocalise/localise"                  # a look from a side
SIDES = {"+y": "side_plus_y", "-y": "side_minus_y"}
SWEEP_DRIVE = {side: f"**/{name}/**/look/navigate_to" for side, name in SIDES.items()}
VIEWPOINT_DRIVE = "**/go_to_viewpoint/sequence/navigate_to"
LOOK_CLOSER_DRIVE = "**/look_closer/navigate_to"
SIDE_DRIVE = "**/from_nearest_side/navigate_to"
STOW = "**/stow_arm"
SIDE_STOW = "**/from_nearest_side/plan_and_move"
LOOK_AT = "**/look_at"
DETECT_TABLE = "**/detect_table"
DETECT_OBJECTS = "**/detect_objects"
RECOGNIZE_OBJECTS = "**/recognize_objects"
RECOGNIZE_MATERIAL = "**/recognize_material"
DISCARD = "**/discard"
RESTORE = "**/known_objects/**/restore_object"          # the known pass
RESTORE_AGAIN = "**/known_objects_again/**/restore_object"   # its second try at what failed
DETECT_DEBRIS = "**/look_for_debris/detect_debris"          # a view's look for debris
VACUUM = "**/tidy_view/**/vacuum_regions"
SWEEP_DEBRIS = {side: f"**/{name}/**/detect_debris" for side, name in SIDES.items()}   # looks from beside
SWEEP_VACUUM = {side: f"**/{name}/**/vacuum_regions" for side, name in SIDES.items()}
VERIFY = "**/verify_tidy"


def in_look(pattern: str, look: str = "each_view") -> str:
    """``pattern`` within one of clean_table's two uses of tidy_view: a view's (``each_view``), or a
    look at an object the views cut at their border (``each_cut``)."""
    return f"**/{look}/**/{pattern.removeprefix('**/')}"


def computed(function: Callable[[Call], tuple[str, dict[str, Any]]]) -> Mock:
    """A mock whose function returns (status, values): what it writes depends on the call.

    The values are written, as ``writes=`` are, when the status is success.
    """
    def script(call: Call) -> str:
        status, values = function(call)
        mock.writes = values
        return status

    mock = Mock(script)
    return mock


def unsure(name: str, values: Callable[[Skill], dict[str, Any]]) -> type[Skill]:
    """The installed skill ``name`` (its parameters and ports, no services) unsure of its verdict:
    it writes ``values(skill)`` by port, then fails, as the perception skills do."""
    real = SkillRegistry.installed().skills[name]

    class Unsure(Skill):
        Params = real.Params
        inputs = real.inputs
        outputs = real.outputs

        def update(self) -> Status:
            for port, value in values(self).items():
                self.write(port, value)
            return Status.FAILURE

    return Unsure


def load(tree: Path, params: dict[str, Any]) -> dict[str, SkillNode]:
    """The skill nodes of ``tree`` loaded with ``params``, by path.

    Their parameters are as the tree gives them (``${...}`` resolved); mock
    records keep them as the YAML writes them, ``${...}`` and all.
    """
    return {node.path: node for node in Loader(SkillRegistry.installed()).load(tree, params).skill_nodes()}


def observers(nodes: dict[str, SkillNode]) -> dict[str, Mock]:
    """A mock for each ``observe`` node: a frame per head pose of its ``heads``, or one from the
    head as the view left it, taken from where the robot stands; ``append`` keeps the earlier ones.
    A look at a cut object (tidy_view focused) has the table point it looks at for its head pose."""
    def observer(heads: list[list[float]], append: bool, focused: bool) -> Mock:
        def observe(call: Call) -> tuple[str, dict[str, Any]]:
            bb = call.blackboard
            # tidy_view's (at a view, or at a cut object), debris_from_side's
            here = heads or [bb["focus"] if focused else bb["view"] if "view" in bb else bb["head"]]
            frames = [Observation(frame=None, base=bb["robot_pose"], head=tuple(head), stamp=call.time)
                      for head in here]
            before = list(call.inputs["observations"]) if append else []
            return "success", {"observation": frames[-1], "observations": before + frames}
        return computed(observe)

    return {path: observer(node.params.heads, node.params.append, "/each_cut/" in path)
            for path, node in nodes.items() if node.yaml_name == "observe"}


def known(id: str, label: str, at: tuple[float, float], target: tuple[float, float, float]) -> SceneObject:
    """A learned object standing at ``at``, memorised at ``target``, as recognition reports it."""
    in_place = bool(np.hypot(at[0] - target[0], at[1] - target[1]) < 0.03)
    return SceneObject(id, at, target[2], (0.07, 0.07, 0.1), "cylinder", label=label, likelihood=0.8,
                       confidence=0.6, target=target, in_place=in_place)


def rubbish(id: str, at: tuple[float, float]) -> SceneObject:
    """An object recognition does not know."""
    return SceneObject(id, at, 0.3, (0.1, 0.06, 0.02), "box", confidence=0.6)


def detected(obj: SceneObject) -> SceneObject:
    """What detection reports of an object: its geometry only."""
    return dataclasses.replace(obj, label=None, likelihood=0.0, confidence=0.0, target=None, in_place=None)


@dataclasses.dataclass
class Scene:
    views: list[list[SceneObject]]            # what each view shows (its head pose: heads[i])
    heads: list[list[float]]                  # the views' (pan, tilt), clean_table's ``views``
    materials: dict[str, str] = dataclasses.field(default_factory=dict)   # rubbish id -> material
    debris: dict[int, list[DebrisRegion]] = dataclasses.field(default_factory=dict)  # by view
    hidden: dict[str, list[DebrisRegion]] = dataclasses.field(default_factory=dict)  # only a side ("+y") sees
    unsure: Counter = dataclasses.field(default_factory=Counter)          # id -> unsure recognitions left
    unsure_material: Counter = dataclasses.field(default_factory=Counter)  # id -> unsure material looks left
    slips: Counter = dataclasses.field(default_factory=Counter)           # id -> slipping picks left
    out_of_reach: set = dataclasses.field(default_factory=set)            # ids no pick can reach (for good)
    table_moved: int = 0                      # detections that see the table off its memorised place
    unreachable: list[list[float]] = dataclasses.field(default_factory=list)  # head poses look_at fails at

    def view_of(self, observation: Observation) -> int:
        return self.heads.index(list(observation.head))

    @staticmethod
    def side_of(observation: Observation) -> str:
        return next(side for side, pose in BESIDE.items() if pose == observation.base)

    def find(self, id: str) -> tuple[list[SceneObject], int]:
        """The view's list holding object ``id``, and its index there."""
        for objects in self.views:
            for i, obj in enumerate(objects):
                if obj.id == id:
                    return objects, i
        raise KeyError(id)

    def get(self, id: str) -> SceneObject:
        objects, i = self.find(id)
        return objects[i]

    # -- perception ---------------------------------------------------------------------------

    def look_at(self, call: Call) -> str:
        return "failure" if call.blackboard.get("view") in self.unreachable else "success"

    def detect_table(self, call: Call) -> tuple[str, dict[str, Any]]:
        if self.table_moved:
            self.table_moved -= 1
            return "failure", {}
        return "success", {"table": TABLE}

    def detect_objects(self, call: Call) -> tuple[str, dict[str, Any]]:
        return "success", {"objects": [detected(o) for o in self.views[self.view_of(call.inputs["observation"])]]}

    def recognize_objects(self, call: Call) -> tuple[str, dict[str, Any]]:
        ids = [obj.id for obj in call.inputs["objects"]]
        if any(self.unsure[id] for id in ids):
            self.unsure.subtract({id for id in ids if self.unsure[id]})
            return "failure", {}
        return "success", {"objects": [self.get(id) for id in ids]}

    def recognize_material(self, call: Call) -> tuple[str, dict[str, Any]]:
        obj = call.inputs["object"]
        if self.unsure_material[obj.id]:
            self.unsure_material[obj.id] -= 1
            return "failure", {}
        material = self.materials[obj.id]
        return "success", {"object": dataclasses.replace(obj, material=material, burnable=material in BURNABLE,
                                                          material_confidence=0.9)}

    def detect_debris(self, call: Call) -> tuple[str, dict[str, Any]]:
        return "success", {"debris": list(self.debris.get(self.view_of(call.inputs["observation"]), []))}

    def detect_debris_beside(self, call: Call) -> tuple[str, dict[str, Any]]:
        return "success", {"debris": list(self.hidden.get(self.side_of(call.inputs["observation"]), []))}

    def verify_tidy(self, call: Call) -> tuple[str, dict[str, Any]]:
        objects = [o for view in self.views for o in view]
        regions = [r for found in (*self.debris.values(), *self.hidden.values()) for r in found]
        tidy = (all(o.in_place for o in objects if o.label is not None) and all(o.label is not None for o in objects)
                and sum(r.area for r in regions) < 5e-4)
        return ("success", {"verdict": TidyVerdict(tidy=True, score=0.97)}) if tidy else ("failure", {})

    # -- manipulation ---------------------------------------------------------------------------

    def slipped(self, obj: SceneObject) -> bool:
        if self.slips[obj.id]:
            self.slips[obj.id] -= 1
            return True
        return False

    def restore_object(self, call: Call) -> str:
        obj = call.inputs["object"]
        if obj.id in self.out_of_reach:
            return "final"
        if self.slipped(obj):
            return "failure"
        if any(o.id != obj.id and np.hypot(o.position[0] - obj.target[0], o.position[1] - obj.target[1]) < 0.05
               for view in self.views for o in view):
            return "final"                        # its place is taken: put back where it was
        objects, i = self.find(obj.id)
        objects[i] = dataclasses.replace(objects[i], position=obj.target[:2], yaw=obj.target[2], in_place=True)
        return "success"

    def discard(self, call: Call) -> tuple[str, dict[str, Any]]:
        obj = call.inputs["object"]
        if obj.id in self.out_of_reach:
            return "final", {}
        if self.slipped(obj):
            return "failure", {}
        objects, i = self.find(obj.id)
        del objects[i]
        return "success", {"bin": "burnable" if obj.burnable else "unburnable"}

    def vacuum_regions(self, call: Call) -> str:
        swept = {r.id for r in call.inputs["debris"]}
        for found in (self.debris, self.hidden):
            for where, regions in found.items():
                found[where] = [r for r in regions if r.id not in swept]
        return "success"

    def mocks(self, nodes: dict[str, SkillNode]) -> dict[str, Any]:
        """A mock for every skill node of clean_table (loaded as ``nodes``)."""
        return {
            LOCALISE: Mock(writes={"robot_pose": START}),
            SEARCH_WIDER: Mock(writes={"robot_pose": START}),
            RELOCALISE: Mock(writes={"robot_pose": RELOCALISED}),
            DEBRIS_RELOCALISE: Mock(writes={"robot_pose": RELOCALISED}),
            SWEEP_RELOCALISE: Mock(writes={"robot_pose": RELOCALISED}),
            **{drive: Mock(writes={"robot_pose": BESIDE[side]}) for side, drive in SWEEP_DRIVE.items()},
            VIEWPOINT_DRIVE: Mock(writes={"robot_pose": VIEWPOINT}),
            LOOK_CLOSER_DRIVE: Mock(writes={"robot_pose": DOCKED}),
            SIDE_DRIVE: Mock(writes={"robot_pose": SIDE}),
            STOW: "success",
            SIDE_STOW: "success",
            LOOK_AT: self.look_at,
            DETECT_TABLE: computed(self.detect_table),
            DETECT_OBJECTS: computed(self.detect_objects),
            RECOGNIZE_OBJECTS: computed(self.recognize_objects),
            RECOGNIZE_MATERIAL: computed(self.recognize_material),
            DISCARD: computed(self.discard),
            RESTORE: self.restore_object,
            RESTORE_AGAIN: self.restore_object,
            DETECT_DEBRIS: computed(self.detect_debris),
            VACUUM: self.vacuum_regions,
            **{looks: computed(self.detect_debris_beside) for looks in SWEEP_DEBRIS.values()},
            **{vacuum: self.vacuum_regions for vacuum in SWEEP_VACUUM.values()},
            VERIFY: computed(self.verify_tidy),
            **observers(nodes),
        }
