"""PandaReach controller variant ``"xy-swapped"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of PandaReach (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: the target's x and y are swapped (the LLM read the target in a frame it thought was rotated 90 degrees).

How it fails: @FAILURE@

Measured: success @RATE@ over 100 seeded episodes (seeds 0..99), mean episode length @LEN@ steps,
with ``python -m torchrl_rlingua controller PandaReach --episodes 100 --variant xy-swapped``.
"""
import numpy as np


def controller(gripper_position, target_position):
    goal = np.array([target_position[1], target_position[0], target_position[2]])
    return goal - np.asarray(gripper_position)
