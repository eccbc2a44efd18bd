"""PandaPush controller variant ``"standoff-at-face"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of PandaPush (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: the pre-push point is 2 cm behind the cube's centre -- the cube's face -- instead of 5 cm: the distance was meant from the face but used from the centre.

How it fails: the fingers come down on the cube's edge instead of behind it (worst when pushing
diagonally, the cube's corner reaching further out): resting on or tilting the cube they never meet
the 'low and behind' push condition, and the episode times out with the fingers about 3 cm from the
cube centre. Of the 73 failed episodes: mean final gripper-object distance 3.4 cm; mean final
object-target distance 17.8 cm.

Measured: success 0.27 over 100 seeded episodes (seeds 0..99), mean episode length 41.8 steps,
with ``python -m torchrl_rlingua controller PandaPush --episodes 100 --variant standoff-at-face``.
"""
import numpy as np

TRAVEL_HEIGHT = 0.08     # m, end-effector height when moving around the cube
PUSH_HEIGHT = 0.02       # m, end-effector height while pushing (the cube's centre height)
BEHIND = 0.02  # m, WRONG: measured from the cube's face, so the fingers land on its edge (0.05 in the polished one)
AT_POINT = 0.015         # m, "arrived" tolerance at the pre-push point
PUSH_LATERAL_TOL = 0.02  # m, largest sideways offset that still counts as pushing
NEAR_CUBE = 0.06         # m, closer than this (and low) we lift before travelling
LATERAL_GAIN = 1.0       # sideways correction gain while pushing
PUSH_STEP = 0.02         # m per step while pushing: faster makes the cube slide away
MAX_DESCENT = 0.02       # m per step downwards: the arm overshoots fast descents


def controller(gripper_position, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    to_target = t[:2] - o[:2]
    dist = np.linalg.norm(to_target)
    if dist < 1e-6:
        return np.zeros(3)
    d = to_target / dist                      # push direction
    side = np.array([-d[1], d[0]])            # perpendicular to it
    rel = g[:2] - o[:2]
    along = rel @ d                           # < 0: gripper behind the cube
    lateral = rel @ side

    low = g[2] < PUSH_HEIGHT + 0.01
    if low and along < -0.015 and abs(lateral) < PUSH_LATERAL_TOL:
        # push: walk towards the target along the cube->target line
        step = min(dist + 0.01, PUSH_STEP)
        move_xy = d * step - LATERAL_GAIN * lateral * side
        return np.array([move_xy[0], move_xy[1], PUSH_HEIGHT - g[2]])

    pre_push = o[:2] - d * BEHIND
    to_pre = pre_push - g[:2]
    if np.linalg.norm(to_pre) > AT_POINT:
        if g[2] < TRAVEL_HEIGHT - 0.02 and np.linalg.norm(rel) < NEAR_CUBE:
            return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2]])      # lift clear of the cube first
        dz = max(TRAVEL_HEIGHT - g[2], -MAX_DESCENT)
        return np.array([to_pre[0], to_pre[1], dz])                # fly to the pre-push point
    dz = max(PUSH_HEIGHT - g[2], -MAX_DESCENT)
    return np.array([to_pre[0], to_pre[1], dz])                    # descend behind the cube
