"""Ground truth of the simulated world, for tests and benchmarks only.

Skills must never read this: a skill that does would pass in simulation and
fail on the robot. It lives apart from the devices on purpose; only
``World.ground_truth()`` hands it out, and the frames a camera returns carry
no truth at all.

What it tells:

- ``objects``: every graspable object with its catalogue item, kind (known
  or rubbish), category, material, world pose, the table it stands on (and
  its pose in that table's frame), whether it is held or in which bin;
- ``debris``: every spill with its remaining particles and bounding boxes
  (table frame and world);
- ``base_pose``: the robot's true (x, y, yaw), where the odometry drifts;
- ``labels(frame)``: per-pixel instance ids of a captured frame's TOF and
  colour images, with ``entities`` mapping an id to what it is
  (0 = nothing hit), and ``debris_boxes(frame)``: the image boxes of each
  spill, the targets of the paper's debris detection (PASCAL VOC).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Entity:
    id: int
    name: str
    kind: str                 # room | table | bin | object | debris | robot
    item: str | None = None   # catalogue name (objects, tables, bins, debris kinds)
    material: str | None = None


@dataclass(frozen=True)
class ObjectTruth:
    name: str
    item: str
    kind: str                 # known | rubbish
    category: str | None
    material: str
    burnable: bool
    instance: int
    pose: np.ndarray          # 4x4 in the world
    table: str | None         # the table it stands on, if any
    table_pose: tuple[float, float, float] | None   # x, y, yaw in that table's frame
    held: bool
    bin: str | None           # the bin it lies in, if any


@dataclass(frozen=True)
class DebrisTruth:
    name: str
    kind: str
    table: str
    instance: int
    particles: int            # remaining
    initial: int
    area: float               # m^2 the remaining particles cover (their footprints summed)
    initial_area: float       # m^2 the spilt ones covered
    box_table: tuple[float, float, float, float] | None   # xmin, ymin, xmax, ymax in the table frame
    box_world: tuple[float, float, float, float] | None   # the same in world x, y


@dataclass(frozen=True)
class FrameLabels:
    tof: np.ndarray           # (h, w) int32 instance ids of the TOF image
    color: np.ndarray         # (H, W) int32 instance ids of the colour image
    entities: dict[int, Entity]

    def mask(self, name: str, image: str = "color") -> np.ndarray:
        ids = [i for i, e in self.entities.items() if e.name == name]
        if not ids:
            raise KeyError(f"no entity {name!r}")
        return np.isin(getattr(self, image), ids)


class TruthRecorder:
    """Instance images of the last few captures, keyed by the frame's ``meta['capture']``."""

    def __init__(self, keep: int = 16):
        self.keep = keep
        self._frames: OrderedDict[int, tuple[np.ndarray, np.ndarray]] = OrderedDict()

    def record(self, capture: int, tof: np.ndarray, color: np.ndarray) -> None:
        self._frames[capture] = (tof, color)
        while len(self._frames) > self.keep:
            self._frames.popitem(last=False)

    def get(self, capture: int) -> tuple[np.ndarray, np.ndarray]:
        try:
            return self._frames[capture]
        except KeyError:
            raise KeyError(f"no labels for capture {capture}: only the last {self.keep} captures are kept") from None


@dataclass(frozen=True)
class GroundTruth:
    time: float
    base_pose: tuple[float, float, float]
    objects: tuple[ObjectTruth, ...]
    debris: tuple[DebrisTruth, ...]
    entities: dict[int, Entity]
    recorder: TruthRecorder
    world: str                # the token of the world this truth is of

    def object(self, name: str) -> ObjectTruth:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(f"no object {name!r}; objects: {', '.join(o.name for o in self.objects)}")

    def labels(self, frame) -> FrameLabels:
        """Instance ids per pixel of a frame this world's camera captured (one of the last 16)."""
        if frame.meta.get("world") != self.world:
            raise ValueError("this frame was not captured in this world: ask the world that rendered it")
        tof, color = self.recorder.get(frame.meta["capture"])
        return FrameLabels(tof, color, self.entities)

    def debris_boxes(self, frame, image: str = "color", min_pixels: int = 4) -> list[tuple[str, tuple[int, int, int, int]]]:
        """(spill name, (u_min, v_min, u_max, v_max)) of each spill visible in a frame's image."""
        ids = getattr(self.labels(frame), image)
        out = []
        for d in self.debris:
            vs, us = np.nonzero(ids == d.instance)
            if len(us) >= min_pixels:
                out.append((d.name, (int(us.min()), int(vs.min()), int(us.max()), int(vs.max()))))
        return out
