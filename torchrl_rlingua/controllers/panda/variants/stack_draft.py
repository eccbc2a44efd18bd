"""First draft of the PandaStack controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/PandaStack.json``, as written by
``python -m torchrl_rlingua synthesize PandaStack --replay torchrl_rlingua/llm/dialogues --out out/stack``
(``out/stack/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: @WRONG@

Measured: success @RATE@ over 100 seeded episodes (seeds 0..99), mean episode length @LEN@ steps,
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
