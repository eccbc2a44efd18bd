"""First draft of the FetchPush controller (variant ``"draft"``): the recorded dialogue's first code reply.

What is wrong with it: once behind the block it pushes at full speed towards the target until
the *gripper* is there, and never stops for the block: the block passes through the target (it
was within 5 cm at some step in 98 of 100 episodes) and is pushed on beyond it, often off the
table. In panda-gym, whose episodes end on success, this would mostly count as a success; Fetch
judges the last step.

Measured: success 0.23 over 100 seeded episodes (seeds 0..99, final step; "ever succeeded" 0.98),
with ``python -m torchrl_rlingua.controllers.evaluate FetchPush --episodes 100 --variant draft``.
"""
import numpy as np

PUSH_HEIGHT = 0.425    # m, height of the block's centre
TRAVEL_HEIGHT = 0.48   # m, above the block's top while moving around it
BEHIND = 0.06          # m, where the push starts, behind the block centre


def controller(gripper_position, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    direction = t[:2] - o[:2]
    dist = np.linalg.norm(direction)
    if dist < 1e-6:
        return np.zeros(4)
    direction = direction / dist
    start = o[:2] - BEHIND * direction
    rel = g[:2] - o[:2]
    behind = np.dot(rel, direction) < -0.03 and abs(np.dot(rel, [-direction[1], direction[0]])) < 0.02

    # Phase 3: low and behind the block: push it towards the target
    if behind and g[2] < PUSH_HEIGHT + 0.015:
        push = np.clip(np.array([*(t[:2] - g[:2]), PUSH_HEIGHT - g[2]]), -0.05, 0.05)
        return np.array([push[0], push[1], push[2], 0.0])
    # Phase 2: above the start point: go down
    if np.linalg.norm(start - g[:2]) < 0.01:
        return np.array([0.0, 0.0, max(PUSH_HEIGHT - g[2], -0.05), 0.0])
    # Phase 1: move above the start point
    move = np.clip(np.array([*(start - g[:2]), TRAVEL_HEIGHT - g[2]]), -0.05, 0.05)
    return np.array([move[0], move[1], move[2], 0.0])
