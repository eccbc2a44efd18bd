"""First draft of the PandaStack controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/PandaStack.json``, as written by
``python -m torchrl_rlingua synthesize PandaStack --replay torchrl_rlingua/llm/dialogues --out out/stack``
(``out/stack/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it neither clears object2 out of the way nor travels at a safe height:
carrying object1 straight towards target1 sweeps object2 along, fingers land on the other cube, and
object2 is released only when within 1 cm of target2 in 3-D, which a held cube rarely reaches. Of
the 51 failed episodes: the object1 never moved in 7; the object1 ended off the table in 10; the
object2 never moved in 24; the object2 was lifted at some point in 2; the object2 ended off the
table in 7; mean final object1-target1 distance 22.1 cm; mean final object2-target2 distance 29.8
cm.

Measured: success 0.49 over 100 seeded episodes (seeds 0..99), mean episode length 66.1 steps,
with ``python -m torchrl_rlingua controller PandaStack --episodes 100 --variant draft``.
"""
# rlingua-task: PandaStack
# rlingua-design: human_feedback
import numpy as np

HOVER = 0.05     # m above a cube before going down
PLACED = 0.02    # m, the first cube counts as placed within this distance of its target


def pick_and_place(g, width, cube, target):
    above_cube = cube + np.array([0.0, 0.0, HOVER])
    near = np.linalg.norm(cube - g) < 0.02
    # carry: the cube is between the closed fingers
    if near and width < 0.05:
        if np.linalg.norm(target - cube) < 0.01:
            return np.array([0.0, 0.0, 0.0, 0.2])                      # release it
        return np.array([*np.clip(target - cube, -0.05, 0.05), -0.2])  # bring it to the target
    # grasp: the open fingers are around the cube
    if near:
        return np.array([0.0, 0.0, 0.0, -0.2])
    # descend: right above the cube
    if np.linalg.norm(above_cube[:2] - g[:2]) < 0.01:
        return np.array([*np.clip(cube - g, -0.05, 0.05), 0.2])
    # approach: open the fingers and move above the cube
    return np.array([*np.clip(above_cube - g, -0.05, 0.05), 0.2])


def controller(gripper_position, gripper_finger_distance, object1_position, object2_position,
               target1_position, target2_position):
    width = gripper_finger_distance[0]
    # Phases 1-5: the first cube goes to the first target
    if np.linalg.norm(object1_position - target1_position) > PLACED:
        return pick_and_place(gripper_position, width, object1_position, target1_position)
    # Phases 6-10: then the second cube goes on top of it
    return pick_and_place(gripper_position, width, object2_position, target2_position)
