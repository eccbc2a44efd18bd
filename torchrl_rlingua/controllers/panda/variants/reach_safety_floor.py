"""PandaReach controller variant ``"safety-floor"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.5 variant of PandaReach (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a safety floor: the commanded height never goes below 20 cm, to 'keep clear of the table'.

How it fails: every target lower than 15 cm (about half of them: PandaReach draws heights in 0..30
cm) is never reached: the hand hovers above it at 20 cm until the time-out. Of the 49 failed
episodes: mean final gripper-target distance 13.6 cm.

Measured: success 0.51 over 100 seeded episodes (seeds 0..99), mean episode length 25.7 steps,
with ``python -m torchrl_rlingua controller PandaReach --episodes 100 --variant safety-floor``.
"""
import numpy as np

GAIN = 1.0
MIN_Z = 0.2  # m, WRONG: a 'keep clear of the table' floor far above the table (0 here)


def controller(gripper_position, target_position):
    goal = np.array(target_position, dtype=float)
    goal[2] = max(goal[2], MIN_Z)
    return GAIN * (goal - np.asarray(gripper_position))
