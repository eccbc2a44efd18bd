"""PandaPickAndPlace controller variant ``"tight-held-width"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of PandaPickAndPlace (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: the 'cube is held' test expects the fingers at least 3.95 cm apart (the cube's nominal width), but squeezed fingers read a little less, so a held cube is mostly not recognised as held.

How it fails: the grasp closes correctly, but the held test fails, so the carry phase never starts:
the controller keeps commanding the grasp (or re-descends) with the cube between its fingers until
the time-out; it succeeds mostly when the target is within 5 cm of the cube's start or the finger
reading happens to exceed 3.95 cm. Of the 84 failed episodes: the object never moved in 46; the
object was lifted at some point in 1; mean final gripper-object distance 0.5 cm; mean final object-
target distance 17.6 cm.

Measured: success 0.16 over 100 seeded episodes (seeds 0..99), mean episode length 44.4 steps,
with ``python -m torchrl_rlingua controller PandaPickAndPlace --episodes 100 --variant tight-held-width``.
"""
import numpy as np

HOVER = 0.05           # m, hover height above the cube centre before descending
XY_TOL = 0.01          # m, horizontal alignment needed before descending
GRASP_Z_TOL = 0.01     # m, height error at which the fingers close
HOLD_TOL = 0.02        # m, cube-to-gripper distance that still counts as held
HELD_WIDTH = (0.0395, 0.045)  # m, WRONG: the squeezed 4 cm cube reads a little under 4 cm (0.03 lower bound in the polished one)
OPEN_WIDTH = 0.07      # m, fingers count as open above this width
OPEN, CLOSE = 0.2, -0.2  # m, finger-width change commands
GRASP_OFFSET = np.array([0.0, 0.0, 0.0])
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
