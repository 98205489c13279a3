"""Material from heft: log-normal apparent densities per class, fused with an NIR posterior."""

import numpy as np
import pytest

from perception.heft import HeftModel

CUP = 0.05 * 0.05 * 0.04          # m^3: a sake cup's bounding box


def _model(rng=np.random.default_rng(0)):
    """Paper light for its size (~30 kg/m^3), ceramic heavy (~700), 20 samples each, spread 0.4."""
    labels = ["paper"] * 20 + ["ceramic"] * 20
    volumes = rng.uniform(2e-5, 5e-4, 40)
    density = np.exp(np.r_[rng.normal(np.log(30), 0.4, 20), rng.normal(np.log(700), 0.4, 20)])
    return HeftModel.learn(labels, density * volumes, volumes)


def test_learn_recovers_each_class_density_and_spread():
    m = _model()
    assert m.classes == ("paper", "ceramic")
    assert np.exp(m.log_mean) == pytest.approx([30, 700], rel=0.25)
    assert m.log_sigma == pytest.approx([0.4, 0.4], abs=0.15)


def test_a_heavy_cup_turns_a_confident_paper_reading_into_ceramic_and_a_light_one_keeps_it():
    m = _model()
    nir = {"paper": 0.9, "ceramic": 0.1}
    heavy = m.fuse(nir, 0.065, CUP, 0.003)                 # 65 g: ~650 kg/m^3
    light = m.fuse(nir, 0.003, CUP, 0.003)                 # 3 g: ~30 kg/m^3
    assert heavy["ceramic"] > 0.9 and light["paper"] > 0.85
    assert sum(heavy.values()) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="not learned for plastic"):
        m.fuse({**nir, "plastic": 0.0}, 0.065, CUP, 0.003)


def test_a_weighing_within_its_noise_of_zero_says_little_about_a_light_class():
    """A 1 g reading with 3 g of noise cannot tell a 2 g paper ball from a 0.5 g one: likelihood stays broad."""
    m = _model()
    like = m.likelihoods(0.001, 5e-5, 0.003)
    assert like["paper"] > 10 * like["ceramic"]
    assert m.likelihoods(0.0, 5e-5, 0.003)["paper"] > 0.3 * like["paper"]


def test_round_trip_and_bad_input():
    m = _model()
    again = HeftModel.from_arrays(*m.to_arrays())
    assert again.classes == m.classes and np.allclose(again.log_mean, m.log_mean)
    with pytest.raises(ValueError, match="at least two"):
        HeftModel.learn(["paper", "paper", "can"], [0.01, 0.02, 0.03], [1e-4, 1e-4, 1e-4])
    with pytest.raises(ValueError, match="positive"):
        HeftModel.learn(["paper", "paper"], [0.01, -0.02], [1e-4, 1e-4])
