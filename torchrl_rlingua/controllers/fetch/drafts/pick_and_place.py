"""First draft of the FetchPickAndPlace controller (variant ``"draft"``): the recorded dialogue's first code reply.

What is wrong with it: it follows its phase list to the letter and opens the fingers once the
block has reached the target. A block placed on the table stays there, but half the targets are
in the air, and the released block falls (the draft then picks it up again and drops it again).
It reached the target at some step in every episode.

Measured: success 0.64 over 100 seeded episodes (seeds 0..99, final step; "ever succeeded" 1.00),
with ``python -m torchrl_rlingua.controllers.evaluate FetchPickAndPlace --episodes 100 --variant draft``.
"""
import numpy as np

HOVER = 0.05      # m above the block before going down
XY_TOL = 0.01     # m, horizontal alignment needed before going down
OPEN, CLOSE = 1.0, -1.0


def controller(gripper_position, gripper_fingers, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    width = gripper_fingers[0] + gripper_fingers[1]
    rel = o - g
    held = np.linalg.norm(rel) < 0.02 and width < 0.06

    # Phase 5: the block has arrived at the target: open the fingers to place it there
    if held and np.linalg.norm(o - t) < 0.02:
        return np.array([0.0, 0.0, 0.0, OPEN])
    # Phase 4: the block is held: carry it to the target
    if held:
        move = t - g
        return np.array([move[0], move[1], move[2], CLOSE])
    # Phase 3: the open fingers are around the block: close them
    if np.linalg.norm(rel[:2]) < XY_TOL and abs(rel[2]) < 0.01:
        return np.array([0.0, 0.0, 0.0, CLOSE])
    # Phase 2: right above the block: go down with open fingers
    if np.linalg.norm(rel[:2]) < XY_TOL:
        return np.array([rel[0], rel[1], max(rel[2], -0.03), OPEN])
    # Phase 1: open the fingers and move above the block
    move = o + np.array([0.0, 0.0, HOVER]) - g
    return np.array([move[0], move[1], max(move[2], -0.03), OPEN])
