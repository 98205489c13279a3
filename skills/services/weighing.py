"""Weighing what the hand holds with the arm's own servos, at the stowed pose.

A servo's present current at rest is the torque it exerts to hold its
joint; holding an object adds the object's weight times its lever. The
arm's own weight, friction and offsets are the same at the same
configuration with an empty hand, so a *tare* read there cancels them:
the robot reads the currents at the stowed pose with the hand empty
(:func:`tare`, after each throw and before the first), and again holding
the object (:func:`weigh`); the difference is the payload's torque, and
:func:`planning.arm.statics.weigh` turns it into a mass. The stowed pose
weighs well: the shoulder holds the hand 45 cm out (about 4.5 N m per kg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.arm.statics import weigh as payload_mass
from skills.services.motion import TOOL, Motion, MotionError

SETTLE = 0.3          # s at rest before reading: the servos' current filter and the arm's sway
WINDOW = 0.4          # s of readings averaged
PERIOD = 0.01         # s between readings
MASS_FLOOR = 0.002    # kg: the weighing's uncertainty is never taken below this (the sim's noise model aside,
                      # a real gear train's friction leaves a few grams either way)
SAME_POSE = 0.01      # rad: a tare counts only at the configuration it was read at
TARE_AGE = 600.0      # s: an older tare is read again (currents drift as the servos warm)


@dataclass(frozen=True)
class Reading:
    """The arm's joint torques at rest, averaged: with the hand empty, a tare."""

    q: np.ndarray
    torques: np.ndarray       # N m, the arm's joints
    spread: np.ndarray        # N m, standard error of each mean
    time: float


@dataclass(frozen=True)
class Weight:
    mass: float               # kg
    sigma: float              # kg, one standard deviation
    residual: float           # N m the point-mass model leaves unexplained


def _read(m: Motion, token) -> Reading:
    m.clock.sleep(SETTLE)
    samples = []
    end = m.clock.now() + WINDOW
    while m.clock.now() < end:
        token.raise_if_cancelled()
        samples.append(np.asarray(m.arm.state().effort, float))
        m.clock.sleep(PERIOD)
    amps = np.array(samples)
    k = m.body.torque_per_amp
    return Reading(m.q(), amps.mean(axis=0) * k, amps.std(axis=0) * k / np.sqrt(len(amps)), m.clock.now())


def tare(m: Motion, token) -> Reading:
    """Read the empty hand's currents at the stowed pose (the arm moves there first)."""
    if m.held is not None:
        raise MotionError(f"cannot tare the arm while holding {m.held}")
    m.move_named("stow", token)
    m.tare = _read(m, token)
    return m.tare


def ensure_tare(m: Motion, token) -> None:
    """A tare no older than ``TARE_AGE``, read now if there is none."""
    if m.tare is None or m.clock.now() - m.tare.time > TARE_AGE:
        tare(m, token)


def weigh(m: Motion, token) -> Weight:
    """The mass in the hand, from the currents at the stowed pose less the tare read there."""
    if m.tare is None:
        raise MotionError("no tare to weigh against: read one with the hand empty first (weighing.tare)")
    m.move_named("stow", token)
    loaded = _read(m, token)
    if np.max(np.abs(loaded.q - m.tare.q)) > SAME_POSE:
        raise MotionError(f"the arm is {np.degrees(np.max(np.abs(loaded.q - m.tare.q))):.1f} deg from where it "
                          f"was tared: tare again at the stowed pose")
    w = payload_mass(m.model, loaded.q, TOOL, loaded.torques - m.tare.torques)
    noise = w.mass_sigma(np.hypot(loaded.spread, m.tare.spread))
    return Weight(w.mass, max(MASS_FLOOR, noise, w.residual / w.sensitivity), w.residual)
