"""PandaSlide controller variant ``"finger-width"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.5 variant of PandaSlide (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a calibration off by 4 mm: the closed finger block's half width is taken as 2.2 cm instead of 2.6 cm, so the corner strike hits the puck off the line.

How it fails: the corner strike hits the puck a few millimetres off the puck-target line, launching
it a few degrees off course: it slides past the target and off the table. Of the 54 failed episodes:
the object ended off the table in 54; mean final gripper-object distance 146.2 cm; mean final
object-target distance 101.6 cm.

Measured: success 0.46 over 100 seeded episodes (seeds 0..99), mean episode length 35.6 steps,
with ``python -m torchrl_rlingua controller PandaSlide --episodes 100 --variant finger-width``.
"""
import numpy as np

PUCK_RADIUS = 0.034      # m, puck radius plus contact margin
FINGER_HALF_X = 0.0125   # m, half depth of the closed finger block (along x)
FINGER_HALF_Y = 0.022  # m, WRONG: mis-measured finger block half width (0.026 in the polished one)
STRAIGHT_ANGLE = np.radians(4)  # below this the flat face strikes, above it the corner
TRAVEL_HEIGHT = 0.07     # m, end-effector height when moving around the puck
STRIKE_HEIGHT = 0.015    # m, end-effector height when striking (the puck's centre height)
BACKUP = 0.03            # m, run-up between the pre-strike point and the puck
AT_POINT = 0.008         # m, "arrived" tolerance at the pre-strike point
LINE_TOL = 0.01          # m, striking point's largest offset from the puck->target line
NEAR_PUCK = 0.08         # m, closer than this (and low) we lift before travelling
SLIDING = 0.05           # m/s, the puck counts as sliding above this speed
DECEL = 0.2              # m/s^2, guessed friction deceleration of the sliding puck
V_PASS = 0.5             # m/s, speed at which the puck should pass the target
LATERAL_GAIN = 1.0       # steering gain while striking
STRIKE_STEP = 0.05       # m per step while striking (full speed)
MAX_DESCENT = 0.03       # m per step downwards: the arm overshoots fast descents


def controller(gripper_position, object_position, object_velocity, target_position):
    g, o, t = gripper_position, object_position, target_position
    to_target = t[:2] - o[:2]
    dist = np.linalg.norm(to_target)
    if dist < 1e-6:
        return np.zeros(3)
    d = to_target / dist                      # strike direction
    side = np.array([-d[1], d[0]])
    angle = np.arctan2(d[1], d[0])

    # the point of the finger block that should touch the puck
    if abs(angle) < STRAIGHT_ANGLE:
        strike_offset = np.array([FINGER_HALF_X, 0.0])
    else:
        strike_offset = np.array([FINGER_HALF_X, np.sign(d[1]) * FINGER_HALF_Y])
    strike_point = g[:2] + strike_offset
    rel = strike_point - o[:2]
    along = rel @ d                           # about -PUCK_RADIUS when touching from behind
    lateral = rel @ side
    touching = np.linalg.norm(rel) < PUCK_RADIUS + 0.01
    speed = np.linalg.norm(object_velocity[:2])

    if speed > SLIDING and not touching:
        return np.zeros(3)                                          # wait: let it slide

    low = g[2] < STRIKE_HEIGHT + 0.01
    if low and along < 0 and abs(lateral) < LINE_TOL:
        needed = np.sqrt(V_PASS ** 2 + 2 * DECEL * dist)
        if object_velocity[:2] @ d >= needed:
            return np.zeros(3)                                      # struck hard enough: stop
        move = d * STRIKE_STEP - LATERAL_GAIN * lateral * side      # strike
        return np.array([move[0], move[1], STRIKE_HEIGHT - g[2]])

    pre_strike = o[:2] - d * (PUCK_RADIUS + BACKUP) - strike_offset
    to_pre = pre_strike - g[:2]
    if np.linalg.norm(to_pre) > AT_POINT:
        if g[2] < TRAVEL_HEIGHT - 0.02 and np.linalg.norm(g[:2] - o[:2]) < NEAR_PUCK:
            return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2]])       # lift clear of the puck
        dz = max(TRAVEL_HEIGHT - g[2], -MAX_DESCENT)
        return np.array([to_pre[0], to_pre[1], dz])                 # fly to the pre-strike point
    dz = max(STRIKE_HEIGHT - g[2], -MAX_DESCENT)
    return np.array([to_pre[0], to_pre[1], dz])                     # descend behind the puck
