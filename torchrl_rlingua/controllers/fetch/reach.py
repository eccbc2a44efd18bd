"""Rule-based controller for FetchReach-v4 (fingers locked, 4-D action: displacement + unused gripper entry).

Phases: a single one -- move the gripper straight at the target, commanding the whole remaining
error each step (the caller clips it to the 5 cm step limit: a full-speed straight line far away,
a proportional approach near the target), and stay there until the episode ends (success is
judged at the last of the 50 steps).

Measured: success 1.00 over 100 seeded episodes (seeds 0..99, final step), with
``python -m torchrl_rlingua.controllers.evaluate FetchReach --episodes 100``.
Held-out seeds 100..299: 1.00.
"""
import numpy as np

GAIN = 1.0  # fraction of the remaining error to command this step


def controller(gripper_position, target_position):
    move = GAIN * (target_position - gripper_position)
    return np.array([move[0], move[1], move[2], 0.0])
