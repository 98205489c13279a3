"""The held object's weight as the arm servos feel it: their present current, reading by reading.

A servo holding a weight still draws the current that makes the torque the
weight costs its joint (``World.holding_torques`` over
``controltable.TORQUE_PER_AMP``). Both simulated back ends report it as the
hardware node does, in amperes signed in the joint's positive direction
(``Servo.current_to_amps``): the full stack as the emulated servos' load,
lockstep as the arm group's effort. A real XM430's present current at rest
jitters by a few mA, so each reading carries Gaussian noise
(``CURRENT_NOISE_A``) and a skill that weighs must average; the register's
2.69 mA steps are the emulator's (lockstep reports unquantised currents).
"""

from __future__ import annotations

import numpy as np

from hardware.dynamixel import controltable as ct

CURRENT_NOISE_A = 0.004      # sigma of one present-current reading of an XM430 at rest, A


def current_noise(seed: int) -> np.random.Generator:
    """The noise of a back end's current readings, apart from the world's own generator (grasp slips):
    how often something reads the currents must not change which grasps slip."""
    return np.random.default_rng([int(seed), 126])


def arm_currents(world, noise: np.random.Generator) -> dict[str, float]:
    """One reading of each arm servo's present current (A, joint direction) while it holds what it holds."""
    return {joint: tau / ct.TORQUE_PER_AMP + float(noise.normal(0.0, CURRENT_NOISE_A))
            for joint, tau in world.holding_torques().items()}
