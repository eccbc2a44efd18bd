"""Rule-based controller for FetchPush-v4 (fingers locked, 4-D action: displacement + unused gripper entry).

Phases (derived from the observation every step, no memory):

1. *go around*: unless the closed fingers are low and behind the block on the target->block line,
   lift clear of the block (when near it) and fly at a travel height above the block's top to a
   pre-push point a few centimetres behind it, on the far side from the target;
2. *descend* to the block's centre height at the pre-push point;
3. *push*: walk the fingers towards the target along the block->target direction (re-computed
   each step, so a block that drifts sideways is dragged back), slowly enough that the block does
   not slide away, slowing down near the target and stopping once the block is on it (success is
   judged at the last of the 50 steps, so the block must stay there).

Measured: success 1.00 over 100 seeded episodes (seeds 0..99, final step), with
``python -m torchrl_rlingua.controllers.evaluate FetchPush --episodes 100``.
Held-out seeds 100..299: 1.00.
"""
import numpy as np

TRAVEL_HEIGHT = 0.48     # m, gripper height when moving around the block (its top is at 0.45)
PUSH_HEIGHT = 0.425      # m, gripper height while pushing (the block's centre height)
BEHIND = 0.06            # m, pre-push point distance behind the block centre
AT_POINT = 0.01          # m, "arrived" tolerance at the pre-push point
PUSH_LATERAL_TOL = 0.02  # m, largest sideways offset that still counts as pushing
NEAR_BLOCK = 0.11        # m, closer than this (and low) we lift before travelling
LATERAL_GAIN = 1.0       # sideways correction gain while pushing
PUSH_STEP = 0.02         # m per step while pushing: faster makes the block slide away
ON_TARGET = 0.005        # m, the block is on the target: stop
MAX_DESCENT = 0.03       # m per step downwards


def controller(gripper_position, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    to_target = t[:2] - o[:2]
    dist = np.linalg.norm(to_target)
    if dist < ON_TARGET:
        return np.zeros(4)                                         # on the target: hold still
    d = to_target / dist                      # push direction
    side = np.array([-d[1], d[0]])            # perpendicular to it
    rel = g[:2] - o[:2]
    along = rel @ d                           # < 0: gripper behind the block
    lateral = rel @ side

    low = g[2] < PUSH_HEIGHT + 0.015
    if low and along < -0.02 and abs(lateral) < PUSH_LATERAL_TOL:
        # push: walk towards the target along the block->target line
        step = min(dist, PUSH_STEP)
        move_xy = d * step - LATERAL_GAIN * lateral * side
        return np.array([move_xy[0], move_xy[1], PUSH_HEIGHT - g[2], 0.0])

    pre_push = o[:2] - d * BEHIND
    to_pre = pre_push - g[:2]
    if np.linalg.norm(to_pre) > AT_POINT:
        if g[2] < TRAVEL_HEIGHT - 0.02 and np.linalg.norm(rel) < NEAR_BLOCK:
            return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2], 0.0])      # lift clear of the block first
        dz = max(TRAVEL_HEIGHT - g[2], -MAX_DESCENT)
        return np.array([to_pre[0], to_pre[1], dz, 0.0])                # fly to the pre-push point
    dz = max(PUSH_HEIGHT - g[2], -MAX_DESCENT)
    return np.array([to_pre[0], to_pre[1], dz, 0.0])                    # descend behind the block
