"""First draft of the PandaSlide controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/PandaSlide.json``, as written by
``python -m torchrl_rlingua synthesize PandaSlide --replay torchrl_rlingua/llm/dialogues --out out/slide``
(``out/slide/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it strikes with the flat face of the finger block at full speed whatever the
direction (a flat face sends the puck straight ahead, not towards the target) and from a 6 cm run-
up, so only targets nearly straight ahead are hit; the rest of the pucks slide off the table. Of the
65 failed episodes: the object never moved in 4; the object ended off the table in 58; mean final
gripper-object distance 143.4 cm; mean final object-target distance 108.4 cm.

Measured: success 0.35 over 100 seeded episodes (seeds 0..99), mean episode length 38.2 steps,
with ``python -m torchrl_rlingua controller PandaSlide --episodes 100 --variant draft``.
"""
# rlingua-task: PandaSlide
# rlingua-design: human_feedback
import numpy as np

STRIKE_HEIGHT = 0.015  # m, height of the puck's centre
BACKUP = 0.06          # m, run-up behind the puck centre
TRAVEL_HEIGHT = 0.07   # m, height when moving around the puck


def controller(gripper_position, object_position, object_velocity, target_position):
    g, o, t = gripper_position, object_position, target_position
    direction = t[:2] - o[:2]
    dist = np.linalg.norm(direction)
    if dist < 1e-6:
        return np.zeros(3)
    direction = direction / dist
    side = np.array([-direction[1], direction[0]])
    rel = g[:2] - o[:2]
    behind = np.dot(rel, direction) < -0.03 and abs(np.dot(rel, side)) < 0.01

    # Phase 4: the puck is already sliding: stay clear
    if np.linalg.norm(object_velocity[:2]) > 0.05 and not behind:
        return np.zeros(3)
    # Phase 3: low and behind the puck: strike it towards the target at full speed
    if behind and g[2] < STRIKE_HEIGHT + 0.01:
        return np.array([*(0.05 * direction), STRIKE_HEIGHT - g[2]])
    # Phases 1-2: fly to the run-up point above the table, then go down
    start = o[:2] - BACKUP * direction
    to_start = start - g[:2]
    z = TRAVEL_HEIGHT if np.linalg.norm(to_start) > 0.01 else STRIKE_HEIGHT
    return np.clip(np.array([to_start[0], to_start[1], z - g[2]]), -0.05, 0.05)
