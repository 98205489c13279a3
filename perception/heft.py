"""Material from heft: how heavy an object is for its size, as evidence beside its NIR reading.

Some materials cannot be told apart in NIR from where the robot looks:
glazed ceramic reflects 850 nm light like paper and cotton, and its gloss
shows only on surfaces facing the camera. In the hand they differ at once:
a ceramic cup weighs ten times a paper one of the same size. The evidence
is the object's *apparent density*, its mass over the volume of its
perceived bounding box (``size``: length x width x height), which is what
the robot knows of it without a model of its shape: hollow and crumpled
objects come out light, solid and thick-walled ones heavy.

:class:`HeftModel` holds, per material class, a log-normal distribution of
apparent density learned from weighed samples of known material
(:meth:`HeftModel.learn`). A weighing is uncertain by ``mass_sigma`` (the
servo currents' noise), which matters most for light objects, so the
likelihood of a measured mass integrates the class's mass distribution
against a Gaussian of the measurement (:meth:`HeftModel.likelihoods`).
:meth:`HeftModel.fuse` multiplies a material posterior (from the NIR
material map) by these likelihoods: independent evidence, Bayes' rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_SIGMA = 0.25            # ln units: a class's spread is never taken narrower (few samples)
_GRID = np.geomspace(1e-4, 3.0, 600)   # kg: the masses the measurement is integrated over
_LOG_STEP = np.log(_GRID[1] / _GRID[0])


@dataclass(frozen=True)
class HeftModel:
    """Per class, the log-normal of apparent density (kg/m^3); see the module docstring."""

    classes: tuple[str, ...]
    log_mean: np.ndarray        # (C,) mean of ln(apparent density)
    log_sigma: np.ndarray       # (C,) its standard deviation

    @classmethod
    def learn(cls, labels, masses, volumes, *, min_sigma: float = MIN_SIGMA) -> "HeftModel":
        """From samples of known material: their labels, masses (kg) and bounding volumes (m^3)."""
        labels = np.asarray(labels, dtype=object)
        masses, volumes = np.asarray(masses, float), np.asarray(volumes, float)
        if not (len(labels) == len(masses) == len(volumes)):
            raise ValueError(f"{len(labels)} labels, {len(masses)} masses and {len(volumes)} volumes: one each")
        if np.any(masses <= 0) or np.any(volumes <= 0):
            raise ValueError("masses and volumes must be positive")
        classes = tuple(dict.fromkeys(labels.tolist()))
        log_density = np.log(masses / volumes)
        stats = []
        for c in classes:
            values = log_density[labels == c]
            if len(values) < 2:
                raise ValueError(f"class {c!r} has {len(values)} sample: a spread needs at least two")
            stats.append((values.mean(), max(values.std(ddof=1), min_sigma)))
        mean, sigma = (np.array(v) for v in zip(*stats))
        return cls(classes, mean, sigma)

    def likelihoods(self, mass: float, volume: float, mass_sigma: float) -> dict[str, float]:
        """p(measured mass | class, volume) for each class (densities in 1/kg, comparable across classes)."""
        if volume <= 0 or mass_sigma <= 0:
            raise ValueError(f"volume ({volume}) and mass_sigma ({mass_sigma}) must be positive")
        log_mu = self.log_mean[:, None] + np.log(volume)
        z = (np.log(_GRID)[None, :] - log_mu) / self.log_sigma[:, None]
        prior = np.exp(-0.5 * z * z) / (self.log_sigma[:, None] * np.sqrt(2 * np.pi))   # per ln(mass)
        measured = np.exp(-0.5 * ((mass - _GRID) / mass_sigma) ** 2) / (mass_sigma * np.sqrt(2 * np.pi))
        values = (prior * measured[None, :]).sum(axis=1) * _LOG_STEP
        return dict(zip(self.classes, values.tolist()))

    def fuse(self, posteriors: dict[str, float], mass: float, volume: float, mass_sigma: float) -> dict[str, float]:
        """``posteriors`` (material -> probability) updated by a weighing."""
        missing = sorted(set(posteriors) - set(self.classes))
        if missing:
            raise ValueError(f"the heft model was not learned for {', '.join(missing)} (it knows "
                             f"{', '.join(self.classes)}): learn it from samples of every material class")
        like = self.likelihoods(mass, volume, mass_sigma)
        scale = max(like.values())
        if scale <= 0:
            return dict(posteriors)                 # a weight no class explains: no evidence either way
        joint = {c: p * like[c] / scale for c, p in posteriors.items()}
        total = sum(joint.values())
        return {c: v / total for c, v in joint.items()} if total > 0 else dict(posteriors)

    # ------------------------------------------------------------- persistence
    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict]:
        return {"log_mean": self.log_mean, "log_sigma": self.log_sigma}, {"classes": list(self.classes)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict) -> "HeftModel":
        classes = tuple(meta["classes"])
        mean, sigma = (np.asarray(arrays[k], float) for k in ("log_mean", "log_sigma"))
        if mean.shape != (len(classes),) or sigma.shape != (len(classes),):
            raise ValueError(f"a heft model of {len(classes)} classes has arrays of shapes {mean.shape}, {sigma.shape}")
        return cls(classes, mean, sigma)
