"""First draft of the FetchSlide controller (variant ``"draft"``): the recorded dialogue's first code reply.

What is wrong with it: it strikes the puck with the flat face of the finger block at full speed
whatever the distance, so the puck slides well past most targets (it passed within 5 cm of the
target in 71 of 100 episodes) or off the table; the flat face also sends it along the face's
normal rather than towards the target, and the table's friction bends its path.

Measured: success 0.03 over 100 seeded episodes (seeds 0..99, final step; "ever succeeded" 0.71),
with ``python -m torchrl_rlingua.controllers.evaluate FetchSlide --episodes 100 --variant draft``.
"""
import numpy as np

STRIKE_HEIGHT = 0.42   # m, height of the puck's centre
BACKUP = 0.06          # m, run-up behind the puck centre
TRAVEL_HEIGHT = 0.47   # m, height when moving around the puck


def controller(gripper_position, gripper_velocity, object_position, object_relative_velocity, target_position):
    g, o, t = gripper_position, object_position, target_position
    puck_velocity = object_relative_velocity + gripper_velocity
    direction = t[:2] - o[:2]
    dist = np.linalg.norm(direction)
    if dist < 1e-6:
        return np.zeros(4)
    direction = direction / dist
    side = np.array([-direction[1], direction[0]])
    rel = g[:2] - o[:2]
    behind = np.dot(rel, direction) < -0.03 and abs(np.dot(rel, side)) < 0.01

    # Phase 4: the puck is already sliding: stay clear
    if np.linalg.norm(puck_velocity[:2]) > 0.002 and not behind:
        return np.zeros(4)
    # Phase 3: low and behind the puck: strike it towards the target at full speed
    if behind and g[2] < STRIKE_HEIGHT + 0.01:
        return np.array([*(0.05 * direction), STRIKE_HEIGHT - g[2], 0.0])
    # Phases 1-2: fly to the run-up point above the table, then go down
    start = o[:2] - BACKUP * direction
    to_start = start - g[:2]
    z = TRAVEL_HEIGHT if np.linalg.norm(to_start) > 0.01 else STRIKE_HEIGHT
    move = np.clip(np.array([to_start[0], to_start[1], z - g[2]]), -0.05, 0.05)
    return np.array([move[0], move[1], move[2], 0.0])
