"""Masses of catalogue items: near their real-world counterparts, and defined for every item."""

from __future__ import annotations

import math

import pytest

from hardware.sim import catalogue
from hardware.sim.calibration import samples
from hardware.sim.mass import mass


@pytest.mark.parametrize("name, grams", [
    ("paper_cup", (4, 12)),          # a paper cup: 5-10 g
    ("sake_cup", (40, 90)),          # a ceramic sake cup: 50-80 g
    ("mug_white", (220, 380)),       # a ceramic mug: 250-350 g
    ("pink_mug", (220, 380)),
    ("cola_can", (10, 20)),          # an empty drink can: ~15 g
    ("wooden_block", (25, 45)),      # a 5 x 4 x 3 cm wooden block: ~35 g
    ("folded_towel", (45, 100)),     # a folded towel: 50-90 g
    ("crumpled_paper", (3, 8)),      # a crumpled sheet of paper: ~5 g
])
def test_named_items_weigh_about_what_the_real_ones_do(name, grams):
    assert grams[0] <= 1000 * mass(catalogue.item(name)) <= grams[1]


def test_ceramic_outweighs_paper_and_plastic_of_the_same_shape():
    cups = {n: mass(catalogue.item(n)) for n in ("paper_cup", "plastic_cup", "cup_white")}
    assert cups["cup_white"] > 10 * max(cups["paper_cup"], cups["plastic_cup"])


def test_every_item_has_a_positive_finite_mass_below_1_5_kg():
    items = catalogue.known_objects() + catalogue.rubbish() + samples()
    for item in items:
        m = mass(item)
        assert math.isfinite(m) and 0.0 < m < 1.5, (item.name, m)
