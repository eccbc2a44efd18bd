"""PandaReach controller variant ``"xy-swapped"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of PandaReach (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: the target's x and y are swapped (the LLM read the target in a frame it thought was rotated 90 degrees).

How it fails: it flies straight to the target's mirror image across the x = y diagonal and stays
there; it succeeds only when the target lies within about 5 cm of that diagonal (or the straight
path passes close to it). Of the 80 failed episodes: mean final gripper-target distance 16.4 cm.

Measured: success 0.20 over 100 seeded episodes (seeds 0..99), mean episode length 40.5 steps,
with ``python -m torchrl_rlingua controller PandaReach --episodes 100 --variant xy-swapped``.
"""
import numpy as np


def controller(gripper_position, target_position):
    goal = np.array([target_position[1], target_position[0], target_position[2]])
    return goal - np.asarray(gripper_position)
