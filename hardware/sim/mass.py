"""Masses of catalogue items, from their material, shape family and dims.

The arm weighs what it holds from its servos' current, so a held item must
be as heavy as the real thing: a ceramic cup many times a paper one. Two
rules cover every shape of ``shapes``:

- **Thin walls.** Vessels (cup, mug, bowl, plate), closed shells (can,
  bottle, and a crushed can, which weighs what the can did) and containers
  (boxes and cylinders of paper, plastic, can or ceramic whose thinnest
  extent exceeds 1.5 cm: cartons, jars, trays, a ramekin) weigh
  wall density x wall thickness x wall area. ``WALLS``: paper 0.7 g/cm3 x
  0.4 mm, plastic 1.0 x 0.5 mm, aluminium 2.7 x 0.15 mm, glazed ceramic
  2.3 x 4 mm. The area is the mesh's surface; a vessel's mesh has both
  faces of its wall (inside and out), so its wall is half of it.
- **Bulk.** Everything else (blocks, sticks, sheets, caps, balls, heaps,
  broken pieces, and any wood or fabric thing) weighs bulk density x the
  volume of its bounding solid (the box, cylinder, ball or cone its dims
  describe) x a fill fraction. ``BULK`` densities: wood 0.55, fabric 0.3,
  paper or card 0.25, plastic 0.5 and metal 0.6 (small solid-ish parts),
  ceramic 2.0 g/cm3. The fill fraction is 1 for solids; a crumpled sheet
  (paper, foil, wrapper) fills 0.1 of its ball, a wound ball of wool 0.6, a
  cloth heap 0.3 of its cylinder, a shard (a curved piece of wall) 0.35 of
  its box.

That gives a paper cup 6 g, a sake cup 56 g, a ceramic mug 260-290 g, an
empty drink can 12 g, a 5x4x3 cm wooden block 33 g, a folded towel 72 g, a
crumpled sheet of paper 4.5 g. A thing modelled by its envelope weighs as
the envelope: a spoon modelled as a bar weighs as the bar.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from . import shapes
from .catalogue import Item

WALLS = {  # material: (density kg/m3, wall thickness m)
    "paper": (700.0, 0.0004),
    "plastic": (1000.0, 0.0005),
    "can": (2700.0, 0.00015),
    "ceramic": (2300.0, 0.004),
}
BULK = {"wood": 550.0, "fabric": 300.0, "paper": 250.0, "plastic": 500.0, "can": 600.0, "ceramic": 2000.0}
VESSELS = ("cup", "mug", "bowl", "plate")          # open: the mesh has both faces of the wall
SHELLS = ("can", "bottle", "crushed")              # closed: the mesh is the outside of the wall
CONTAINER_DEPTH = 0.015                            # a box or cylinder thicker than this is hollow, m


def mass(item: Item) -> float:
    """The item's mass, kg (the same for every item of the same material, shape and dims)."""
    return _mass(item.material, item.shape, tuple(float(d) for d in item.dims))


@lru_cache(maxsize=None)
def _mass(material: str, shape: str, dims: tuple) -> float:
    if material in WALLS and (shape in VESSELS or shape in SHELLS or _container(shape, dims)):
        density, thickness = WALLS[material]
        area = _area("can" if shape == "crushed" else shape, dims)
        return density * thickness * (area / 2 if shape in VESSELS else area)
    return BULK[material] * _volume(shape, dims) * _fill(material, shape)


def _container(shape: str, dims: tuple) -> bool:
    if shape == "box":
        return min(dims) > CONTAINER_DEPTH
    return shape == "cylinder" and min(2 * dims[0], dims[1]) > CONTAINER_DEPTH


def _area(shape: str, dims: tuple) -> float:
    """Surface area of the shape's mesh, m2."""
    m = shapes.mesh(shape, dims)
    a, b, c = (m.vertices[m.triangles[:, k]].astype(float) for k in range(3))
    return float(np.linalg.norm(np.cross(b - a, c - a), axis=1).sum() / 2)


def _volume(shape: str, dims: tuple) -> float:
    """Volume of the shape's bounding solid, m3."""
    if shape in ("box", "shard"):
        return dims[0] * dims[1] * dims[2]
    if shape in ("ball", "crumpled"):
        return 4 / 3 * math.pi * dims[0] ** 3
    r, h = dims
    return math.pi * r * r * h / (3 if shape == "cone" else 1)


def _fill(material: str, shape: str) -> float:
    if shape == "crumpled":
        return 0.6 if material == "fabric" else 0.1
    return {"cloth": 0.3, "shard": 0.35}.get(shape, 1.0)
