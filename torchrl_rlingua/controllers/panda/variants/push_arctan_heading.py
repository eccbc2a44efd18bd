"""PandaPush controller variant ``"arctan-heading"``: the polished controller with ONE declared LLM mistake.

Mistake: the push heading is computed with ``np.arctan(dy / dx)`` instead of ``np.arctan2(dy, dx)``,
which loses the quadrant: whenever the target lies behind the cube in x (dx < 0) the controller
pushes the cube directly away from the target.

Not calibrated: an extra ~0.5 variant of PandaPush, the control for the question of whether RL
repairs a mistake whose failures lose the object (the calibrated ones leave it next to the gripper).

How it fails: with the target behind the cube in x the fingers go round to the wrong side and push
the cube away from the target at full push speed until the time-out; by then it is out of reach
for the rest of the episode. Of the 46 failed episodes: mean final gripper-object distance 7.9 cm,
mean final object-target distance 37.6 cm (closest approach 14.8 cm), 15 % off the table, none
never moved.

Measured: success 0.54 over 100 seeded episodes (seeds 0..99), mean episode length 33.2 steps,
with ``python -m torchrl_rlingua controller PandaPush --episodes 100 --variant arctan-heading``.
"""
import numpy as np

TRAVEL_HEIGHT = 0.08     # m, end-effector height when moving around the cube
PUSH_HEIGHT = 0.02       # m, end-effector height while pushing (the cube's centre height)
BEHIND = 0.05            # m, pre-push point distance behind the cube centre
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
    angle = np.arctan(to_target[1] / (to_target[0] + 1e-9))   # WRONG: arctan, not arctan2
    d = np.array([np.cos(angle), np.sin(angle)])  # push direction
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
