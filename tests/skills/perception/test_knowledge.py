"""The knowledge service and the shipped calibration it is seeded from."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from perception.database import Database
from perception.features import FeatureConfig, Features
from perception.material import CLASSES, MaterialFeatures
from perception.texture import Codebook
from skills import calibration
from skills.services import Services
from skills.services.knowledge import Knowledge, MemorisedTable


def test_put_and_get_round_trip_and_survive_reopening(tmp_path):
    k = Knowledge.open(tmp_path / "site.db")
    grid = np.arange(12, dtype=np.int8).reshape(3, 4)
    k.put("map/room", {"grid": grid}, {"resolution": 0.05, "origin": [-3.0, -2.5]})
    k.put("bins/burnable", {"xy": np.array([1.0, 0.8])})
    assert k.get("nothing/here") is None
    k.close()
    k = Knowledge.open(tmp_path / "site.db")
    arrays, meta = k.get("map/room")
    assert arrays["grid"].dtype == np.int8 and (arrays["grid"] == grid).all()
    assert meta == {"resolution": 0.05, "origin": [-3.0, -2.5]}
    assert k.names() == ["bins/burnable", "map/room"] and k.names("bins/") == ["bins/burnable"]
    k.delete("bins/burnable")
    assert k.get("bins/burnable") is None


def test_perception_models_cannot_be_overwritten_through_put(tmp_path):
    k = Knowledge.open(tmp_path / "site.db")
    for name in ("codebook", "material", "table/kitchen", "layout/kitchen"):
        with pytest.raises(ValueError, match="perception's own"):
            k.put(name, {"x": np.zeros(1)})
    assert k.db.codebook is not None and k.db.codebook.size == 500


def test_memorised_tables(tmp_path):
    k = Knowledge.open(tmp_path / "site.db")
    assert k.table("kitchen") is None
    pose = np.eye(4)
    pose[:3, 3] = [2.0, 0.1, 0.72]
    k.set_table(MemorisedTable("kitchen", pose, (1.2, 0.8), 0.72))
    got = k.table("kitchen")
    assert got.size == (1.2, 0.8) and got.height == 0.72 and np.allclose(got.pose, pose)
    assert k.tables() == ["kitchen"]
    arrays, meta = k.get("table/kitchen/pose")     # what navigation reads without the helper
    assert np.allclose(arrays["pose"], pose) and meta == {"size": [1.2, 0.8], "height": 0.72}


def test_a_new_database_is_seeded_with_the_shipped_calibration(tmp_path):
    k = Knowledge.open(tmp_path / "new" / "site.db")
    assert np.array_equal(k.db.codebook.words, calibration.codebook().words)
    mm = k.db.material_map()
    assert mm.classes == CLASSES and np.array_equal(mm.posterior, calibration.material_map().posterior)
    assert np.array_equal(k.db.heft_model().log_mean, calibration.heft_model().log_mean)


def test_a_database_with_views_keeps_its_own_codebook(tmp_path):
    path = tmp_path / "old.db"
    db = Database(path)
    rng = np.random.default_rng(0)
    own = Codebook(rng.random((8, 128), dtype=np.float32))
    db.set_codebook(own)
    c = db.feature_config
    db.add_object("mug", [Features(np.full(c.hue_bins * c.saturation_bins, 1 / 320, np.float32),
                                   np.full(8, 1 / 8, np.float32), np.full(c.shape_bins, 1 / 80, np.float32))])
    db.close()
    k = Knowledge.open(path)
    assert np.array_equal(k.db.codebook.words, own.words)
    assert k.db.material_map() is not None       # the material map depends on no view: seeded


def test_the_service_is_built_from_the_profile_configuration(tmp_path):
    services = Services({name: object() for name in ("arm", "head", "gripper", "vacuum", "base", "camera",
                                                      "laser", "estop", "clock")},
                        {"knowledge": str(tmp_path / "profile.db")})
    assert services.knowledge.path == tmp_path / "profile.db"
    services.close()


def test_the_shipped_calibration_is_what_perception_expects():
    codebook = calibration.codebook()
    assert codebook.words.shape == (500, 128)
    # The words must come from descriptors made as the texture cue makes them.
    assert calibration.read(calibration.FILES["codebook"])[2]["sift"] == dataclasses.asdict(FeatureConfig().sift)
    mm = calibration.material_map()
    # Perception's feature defaults changed? Then regenerate: python -m hardware.sim.calibration
    assert mm.features == MaterialFeatures()
    assert mm.classes == CLASSES
    # Learned where the robot looks from: its table's objects lie 0.6-1.7 m away at 15-45 degrees.
    centres_d = (mm.distance_edges[:-1] + mm.distance_edges[1:]) / 2
    centres_a = np.degrees((mm.angle_edges[:-1] + mm.angle_edges[1:]) / 2)
    working = mm.learned[np.ix_((centres_d > 0.6) & (centres_d < 1.7), (centres_a > 15) & (centres_a < 45))]
    assert working.all()
    for model in ("codebook", "material", "heft"):
        assert "calibration sample" in calibration.provenance(model)["trained_on"]
    heft = calibration.heft_model()
    assert set(heft.classes) == set(CLASSES)
    # ceramic is the heavy one for its size, paper the light one (the reason the heft is weighed at all)
    density = dict(zip(heft.classes, np.exp(heft.log_mean)))
    assert density["ceramic"] > 5 * density["paper"] and density["ceramic"] > 2 * density["fabric"]


def test_a_damaged_calibration_file_says_what_to_do(tmp_path):
    bad = tmp_path / "codebook.json"
    bad.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(calibration.CalibrationError, match="not a tablebot calibration file"):
        calibration.read(bad)
    with pytest.raises(calibration.CalibrationError, match="missing; reinstall tablebot"):
        calibration.read(tmp_path / "absent.json")


def test_what_the_generator_writes_the_skills_read_back(tmp_path):
    from hardware.sim.calibration import encode

    posterior = np.random.default_rng(1).random((3, 4, 5)).astype(np.float32)
    words = np.arange(256, dtype=np.float32).reshape(2, 128) / 7
    path = tmp_path / "material.json"
    path.write_text(encode("material", {"posterior": posterior, "words": words}, {"classes": ["a"]},
                           quantise=("posterior",)))
    model, arrays, meta = calibration.read(path)
    assert model == "material" and meta == {"classes": ["a"]}
    assert np.array_equal(arrays["words"], words)                        # exact
    assert np.abs(arrays["posterior"] - posterior).max() <= 0.5 / 255 + 1e-7   # to 1/255
    assert arrays["posterior"].dtype == np.float32


@pytest.mark.slow
def test_the_generator_is_deterministic(tmp_path):
    from hardware.sim.calibration import generate

    first = generate(tmp_path / "a", quick=True)
    second = generate(tmp_path / "b", quick=True)
    for a, b in zip(first, second):
        assert a.read_bytes() == b.read_bytes(), a.name
        calibration.read(a)
