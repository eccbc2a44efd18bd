"""PandaPickAndPlace controller variant ``"high-grasp"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.5 variant of PandaPickAndPlace (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a wrong grasp height: the fingers close 1.8 cm above the cube's centre (the LLM aimed the fingertips at the cube's top face).

How it fails: the fingers close on the cube's upper edge: either they slip off it (the cube never
moves) or the cube is carried briefly and drops. Of the 47 failed episodes: the object never moved
in 16; the object was lifted at some point in 12; the object ended off the table in 3; mean final
gripper-object distance 6.1 cm; mean final object-target distance 26.8 cm.

Measured: success 0.53 over 100 seeded episodes (seeds 0..99), mean episode length 31.9 steps,
with ``python -m torchrl_rlingua controller PandaPickAndPlace --episodes 100 --variant high-grasp``.
"""
import numpy as np

HOVER = 0.05           # m, hover height above the cube centre before descending
XY_TOL = 0.01          # m, horizontal alignment needed before descending
GRASP_Z_TOL = 0.01     # m, height error at which the fingers close
HOLD_TOL = 0.02        # m, cube-to-gripper distance that still counts as held
HELD_WIDTH = (0.03, 0.045)  # m, finger width range when squeezing the 4 cm cube
OPEN_WIDTH = 0.07      # m, fingers count as open above this width
OPEN, CLOSE = 0.2, -0.2  # m, finger-width change commands
GRASP_OFFSET = np.array([0.0, 0.0, 0.018])  # m, WRONG: aims the grasp 1.8 cm above the cube's centre (0 in the polished one)
MAX_DESCENT = 0.02     # m per step downwards: the arm overshoots fast descents


def controller(gripper_position, gripper_finger_distance, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    width = gripper_finger_distance[0]
    rel = o - g
    aim = o + GRASP_OFFSET - g
    xy_err = np.linalg.norm(rel[:2])

    if np.linalg.norm(rel) < HOLD_TOL and HELD_WIDTH[0] < width < HELD_WIDTH[1]:
        return np.array([*(t - g), CLOSE])                       # carry to the target
    xy_err = np.linalg.norm(aim[:2])
    if xy_err < XY_TOL and abs(aim[2]) < GRASP_Z_TOL:
        return np.array([0.0, 0.0, 0.0, CLOSE])                   # grasp
    if xy_err < XY_TOL and width > OPEN_WIDTH:
        return np.array([aim[0], aim[1], max(aim[2], -MAX_DESCENT), OPEN])  # descend
    hover = o + GRASP_OFFSET + np.array([0.0, 0.0, HOVER])
    move = hover - g
    move[2] = max(move[2], -MAX_DESCENT)
    return np.array([*move, OPEN])                                # approach
