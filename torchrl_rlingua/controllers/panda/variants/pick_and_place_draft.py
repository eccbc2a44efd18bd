"""First draft of the PandaPickAndPlace controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/PandaPickAndPlace.json``, as written by
``python -m torchrl_rlingua synthesize PandaPickAndPlace --replay torchrl_rlingua/llm/dialogues --out out/pick_and_place``
(``out/pick_and_place/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it closes the fingers only while already carrying (no grasp phase that waits
for them to shut), so the cube is dragged or left behind as the hand flies off; a cube that slips is
not re-approached from above. Of the 27 failed episodes: the object never moved in 3; the object was
lifted at some point in 23; the object ended off the table in 10; mean final gripper-object distance
20.9 cm; mean final object-target distance 37.9 cm.

Measured: success 0.73 over 100 seeded episodes (seeds 0..99), mean episode length 24.1 steps,
with ``python -m torchrl_rlingua controller PandaPickAndPlace --episodes 100 --variant draft``.
"""
# rlingua-task: PandaPickAndPlace
# rlingua-design: human_feedback
import numpy as np

HOVER = 0.05  # m above the cube before going down


def controller(gripper_position, gripper_finger_distance, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    above = o + np.array([0.0, 0.0, HOVER])
    near = np.linalg.norm(o - g) < 0.02

    # Phases 3-4: the fingers are around the cube: close them and carry it to the target
    if near:
        return np.array([*np.clip(t - g, -0.05, 0.05), -0.2])
    # Phase 2: right above the cube: go down with open fingers
    if np.linalg.norm(above[:2] - g[:2]) < 0.01:
        return np.array([*np.clip(o - g, -0.05, 0.05), 0.2])
    # Phase 1: open the fingers and move above the cube
    return np.array([*np.clip(above - g, -0.05, 0.05), 0.2])
