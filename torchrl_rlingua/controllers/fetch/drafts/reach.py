"""First draft of the FetchReach controller (variant ``"draft"``): the recorded dialogue's first code reply.

What is wrong with it: out of caution it never lets the gripper go lower than 10 cm above the
table, but about a quarter of the targets lie lower than that (down to the table top), so the gripper
stops above them, more than 5 cm away. (The arm cannot go below the table anyway.)

Measured: success 0.76 over 100 seeded episodes (seeds 0..99, final step), with
``python -m torchrl_rlingua.controllers.evaluate FetchReach --episodes 100 --variant draft``.
"""
import numpy as np

TABLE_HEIGHT = 0.4    # m, z of the table top
CLEARANCE = 0.1       # m, keep the gripper this far above the table so it never hits it


def controller(gripper_position, target_position):
    # Phase 1: move to the target, but never lower than the safe height above the table
    goal = target_position.copy()
    goal[2] = max(goal[2], TABLE_HEIGHT + CLEARANCE)
    move = goal - gripper_position
    return np.array([move[0], move[1], move[2], 0.0])
