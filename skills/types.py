"""The values cleaning skills pass each other on the blackboard.

Trees name these types by their class names (``Observation``,
``list[SceneObject]``...). Poses are in the **map** frame: the robot's own
frame, fixed where learning began and kept by localisation (never the
simulator's world frame, which a real robot does not know). A table frame
has its origin at the centre of the memorised table top, x along its
length, z up.

Large arrays (images, point clouds, masks) ride along by reference in the
``detail`` fields: skills hand them on, the run record stores only the
summaries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Pose2D:
    """A base pose in the map frame: x, y (m) and yaw (rad)."""

    x: float
    y: float
    yaw: float

    def distance(self, other: Pose2D) -> float:
        return math.hypot(self.x - other.x, self.y - other.y)


@dataclass
class Observation:
    """One registered capture with the robot state it was taken in.

    ``frame`` is the ``hardware.interfaces.SensorFrame`` with its optical
    poses re-expressed in the map frame; ``base`` the localised base pose
    and ``head`` the (pan, tilt) joint angles at capture time.
    """

    frame: Any
    base: Pose2D
    head: tuple[float, float]
    stamp: float
    image: str = ""                 # the colour image's file in the run record, for the report
    detail: Any = field(default=None, repr=False)   # perception.frame.Frame, built on first use


@dataclass
class TableEstimate:
    """Where the table is now: its top's frame (4x4, map frame), size and plane height."""

    name: str
    pose: np.ndarray
    size: tuple[float, float]
    height: float
    offset: float = 0.0             # distance (m) from the memorised pose; large: re-localise
    detail: Any = field(default=None, repr=False)   # perception.table.Table

    def to_map(self, xy) -> np.ndarray:
        """The map-frame (x, y) of table-top point ``xy`` (table frame)."""
        return (self.pose @ np.array([xy[0], xy[1], 0.0, 1.0]))[:2]


TURN = 2 * math.pi      # the symmetry of a thing with a handle: its yaw matters over a whole turn


@dataclass
class SceneObject:
    """One object standing on the table, as the robot perceives it.

    Geometry from detection; ``label`` and ``likelihood`` from recognition
    (``label`` None = unknown, i.e. rubbish); ``material`` and ``burnable``
    from material recognition of rubbish; ``target`` is the memorised table
    pose (x, y, yaw) of a known object, and ``target_period`` the turn that
    memorised yaw is known modulo (a mug's handle gave a whole one).
    """

    id: str                          # unique within one observation, e.g. "obj3"
    position: tuple[float, float]    # table frame, metres
    yaw: float                       # table frame, radians
    size: tuple[float, float, float]  # footprint length, width, height (m)
    shape: str                       # "cylinder" or "box" (from the footprint's roundness)
    label: str | None = None
    likelihood: float = 0.0
    confidence: float = 0.0          # how sure the recognition verdict is, 0-1
    material: str | None = None
    burnable: bool | None = None
    material_confidence: float = 0.0
    material_posteriors: dict[str, float] | None = None   # material -> probability, from the NIR reading
    target: tuple[float, float, float] | None = None
    in_place: bool | None = None
    color_box: tuple[int, int, int, int] | None = None
    yaw_period: float | None = None  # its yaw matters modulo this (0: not at all); None: as its shape says
    target_period: float | None = None   # the memorised yaw's (TURN: a handle gave it); None: not known
    detail: Any = field(default=None, repr=False)   # perception.objects.TableObject

    @property
    def known(self) -> bool:
        return self.label is not None

    def unnamed(self) -> "SceneObject":
        """This object as rubbish: no label, memorised pose or place verdict, and no confidence in that."""
        return replace(self, label=None, confidence=0.0, target=None, target_period=None, in_place=None)

    @property
    def symmetry(self) -> float:
        """The turn that leaves it looking the same (rad; 0: any turn).

        Perception says it (a mug's handle gives a whole turn); without that,
        a box looks the same half a turn round (a square one a quarter), and
        a cylinder any turn, unless its footprint is longer than wide.
        """
        if self.yaw_period is not None:
            return self.yaw_period
        length, width = self.size[:2]
        if self.shape == "cylinder":
            return 0.0 if abs(length - width) < 0.01 else TURN
        return math.pi / 2 if abs(length - width) < 0.01 else math.pi

    @property
    def reach(self) -> float:
        """How far its footprint reaches from its centre: half its diagonal (m), the circle that holds it."""
        return 0.5 * math.hypot(self.size[0], self.size[1])

    @property
    def partial(self) -> bool:
        """Seen only in part (cut by the image's border): its place, size and label are not to be trusted."""
        return bool(self.detail is not None and getattr(self.detail, "meta", {}).get("partial"))


@dataclass
class DebrisRegion:
    """A patch of spilt debris: its table-frame box (x0, y0, x1, y1) and area (m^2)."""

    id: str
    box: tuple[float, float, float, float]
    area: float
    color_box: tuple[int, int, int, int] | None = None


@dataclass
class TidyVerdict:
    """How close the table is to its tidy state, and what still differs."""

    tidy: bool
    score: float                     # 0-1, 1 = exactly the memorised state
    out_of_place: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    rubbish: int = 0
    debris_area: float = 0.0
    hidden: list[str] = field(default_factory=list)  # not seen, its place behind another object: taken as there
    detail: Any = field(default=None, repr=False)   # perception.tidy.TidyReport


@dataclass
class Held:
    """An object in the gripper: what it is, and how it sits in the tool frame.

    ``tool_T_object`` (4x4) is the object's centre in the gripper's tool
    frame (``gripper_tcp``) as grasped; placing it somewhere is choosing
    the tool pose that puts that centre there. ``grasp`` is "top" or "side".
    """

    object: SceneObject
    tool_T_object: np.ndarray
    grasp: str
    width: float                     # m between the fingers, as measured after closing
