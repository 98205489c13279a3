"""End to end on synthetic frames: learn objects and a table, then perceive a messy scene."""

import numpy as np
import pytest
import synthetic_frames as sf

from perception.database import Database
from perception.frame import Frame
from perception.learning import learn_object, learn_table
from perception.material import MaterialFeatures, MaterialMap, PixelSamples
from perception.recognition import Matching
from perception.scene import Models, perceive
from perception.texture import Codebook

TABLE = dict(color=(0.85, 0.8, 0.7), rho=0.6)
# Three objects far apart in every cue make sigma large, so "unknown" needs a stricter
# threshold than a 50-object database does.
MATCHING = Matching(unknown_weighting="fixed", unknown_threshold=0.5)
OBJECTS = {
    "red_box": lambda x, y, yaw=0.0: sf.box((0.08, 0.05, 0.15), (x, y, 0.795), yaw=yaw,
                                            color=(0.9, 0.15, 0.1), rho=0.8, stripes=25),
    "blue_can": lambda x, y, yaw=0.0: sf.cylinder(0.033, 0.12, (x, y, 0.72), color=(0.1, 0.2, 0.9), rho=0.3),
    "green_block": lambda x, y, yaw=0.0: sf.box((0.06, 0.06, 0.06), (x, y, 0.75), yaw=yaw,
                                                color=(0.2, 0.7, 0.2), rho=0.5, stripes=10),
}


def _base():
    return [sf.table_top(**TABLE), sf.box((3, 3, 0.01), (1, 0, 0.0), color=(0.3, 0.3, 0.3), rho=0.4)]


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    path = tmp_path_factory.mktemp("e2e") / "perception.db"
    db = Database(path)
    # Codebook from a scene with none of the objects in it (only other striped things).
    distractor = sf.render(_base() + [sf.box((0.3, 0.2, 0.1), (1.0, 0.0, 0.77), color=(0.6, 0.5, 0.2),
                                             stripes=15), sf.box((0.1, 0.3, 0.2), (1.2, -0.25, 0.82),
                                             color=(0.3, 0.4, 0.6), stripes=40)])
    gray = distractor.color.mean(axis=2).astype(np.uint8)
    sift = db.feature_config.sift
    desc = sift.compute(gray, np.ones(gray.shape, bool))
    db.set_codebook(Codebook.learn(desc, size=48, seed=0))
    for name, make in OBJECTS.items():
        frames = [sf.render(_base() + [make(1.0, 0.0, yaw)], seed=i) for i, yaw in enumerate((0.0, 0.8, 1.6))]
        learn_object(db, name, frames, near=(1.0, 0.0, 0.8))
    tidy = {"red_box": (0.95, 0.15), "blue_can": (1.1, -0.15), "green_block": (1.2, 0.15)}
    tidy_frame = sf.render(_base() + [OBJECTS[n](*p) for n, p in tidy.items()], seed=10)
    learn_table(db, "kitchen", [tidy_frame], recognizer=db.recognizer())
    yield db
    db.close()


def test_learning_stored_views_table_model_and_layout(learned):
    assert [(o.name, o.views) for o in learned.objects()] == [("blue_can", 3), ("green_block", 3), ("red_box", 3)]
    layout = learned.layout("kitchen")
    assert sorted(p.name for p in layout.placements) == ["blue_can", "green_block", "red_box"]
    assert learned.table_model("kitchen") is not None


def test_messy_scene_is_perceived(learned):
    # The box moved 12 cm, the can is in place, the block is gone; a paper cup (unknown)
    # and a coffee spill (debris) were added.
    rubbish = sf.cylinder(0.03, 0.09, (1.2, -0.05, 0.72), color=(0.95, 0.95, 0.9), rho=0.85)
    spill = sf.box((0.05, 0.05, 0.003), (1.1, 0.25, 0.7215), color=(0.3, 0.18, 0.08), rho=0.25)
    frame = sf.render(_base() + [OBJECTS["red_box"](0.95, 0.03), OBJECTS["blue_can"](1.1, -0.15),
                                 rubbish, spill], seed=11)
    models = Models.load(learned, "kitchen", MATCHING)
    models.material_map = _material_map()
    scene = perceive(frame, models)
    names = sorted(s.recognition.name or "?" for s in scene.objects)
    assert names == ["?", "blue_can", "red_box"]
    unknown = next(s for s in scene.objects if not s.recognition.known)
    assert unknown.material.material == "paper" and unknown.material.burnable
    assert len(scene.debris) == 1 and scene.debris[0].area > 0.0015
    report = scene.tidy
    assert report.in_place == ["blue_can"] and report.missing == ["green_block"]
    assert [m.name for m in report.out_of_place] == ["red_box"]
    assert report.out_of_place[0].position_error == pytest.approx(0.12, abs=0.02)
    assert len(report.rubbish) == 1 and not report.tidy
    assert set(scene.timings) >= {"plane", "objects", "features.texture", "recognition", "debris", "tidy"}


def test_a_second_thread_changes_nothing(learned):
    # perceive's workers only decide which thread runs debris detection: the scene is the same
    spill = sf.box((0.05, 0.05, 0.003), (1.1, 0.25, 0.7215), color=(0.3, 0.18, 0.08), rho=0.25)
    frame = sf.render(_base() + [OBJECTS["red_box"](0.95, 0.03), OBJECTS["blue_can"](1.1, -0.15), spill],
                      seed=12)
    models = Models.load(learned, "kitchen", MATCHING)
    models.material_map = _material_map()
    one, two = (perceive(Frame.of(frame), models, workers=n) for n in (1, 2))
    assert one.debris and two.timings.keys() == one.timings.keys()
    one.timings = two.timings = {}
    _assert_same(one, two)
    with pytest.raises(ValueError, match="at least one worker"):
        perceive(Frame.of(frame), models, workers=0)


def _assert_same(a, b, path="scene"):
    """Equal to the bit: arrays by their bytes, objects field by field."""
    assert type(a) is type(b), path
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), path
    elif isinstance(a, dict):
        assert list(a) == list(b), path
        for k in a:
            _assert_same(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same(x, y, f"{path}[{i}]")
    elif hasattr(a, "__dict__"):
        _assert_same(vars(a), vars(b), path)
    else:
        assert a == b or (a != a and b != b), path


def _material_map():
    rng = np.random.default_rng(0)
    parts = []
    for name, rho in (("paper", 0.85), ("plastic", 0.4), ("can", 0.2)):
        n = 4000
        d, a = rng.uniform(0.5, 1.3, n), rng.uniform(0, np.radians(70), n)
        values = (np.log(rho * sf.K) + rng.normal(0, 0.05, n))[:, None]
        parts.append(PixelSamples(values, d, a).labelled(name))
    return MaterialMap.learn(PixelSamples.concat(parts), features=MaterialFeatures(contrast=False))


def test_frame_accepts_a_sensor_frame():
    from hardware.interfaces import CameraIntrinsics, SensorFrame

    f = sf.render(_base())
    tof = CameraIntrinsics(176, 144, 148.0, 148.0, 88.0, 72.0)
    col = CameraIntrinsics(640, 480, 530.0, 530.0, 320.0, 240.0)
    capture = SensorFrame(0.0, f.color, col, f.color_pose, f.depth, f.nir, tof, f.tof_pose, 0.004)
    frame = Frame.of(capture)
    assert frame.tof_intrinsics.fx == 148.0 and frame.cloud.valid.mean() > 0.5
    with pytest.raises(ValueError, match="depth image is 100x80"):
        Frame(f.color, col, f.color_pose, np.zeros((80, 100)), f.nir, tof, f.tof_pose, 0.004)
    with pytest.raises(TypeError, match="lacks"):
        Frame.of(object())
