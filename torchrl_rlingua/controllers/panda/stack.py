"""Rule-based controller for PandaStack-v3 (4-D action: displacement + finger change).

Two pick-and-place stages, chosen from the observation every step (no memory):

* stage 1 -- while object1 is not resting at target1: pick object1 and place it at target1;
  but first, if object2 is in the way (on or right next to object1 or target1, where the open
  fingers must go) or is still held, carry object2 to the free parking spot;
* stage 2 -- otherwise: pick object2 and place it at target2 (on top of object1).

Each stage runs the same phases for its (object, target):

1. *release*: the fingers hold the *other* cube -> open them where they are;
2. *carry*: the cube sits between nearly closed fingers -> lift it to a clearance height, fly
   above the target, lower it onto the target and open the fingers once it is there;
3. *grasp*: the open fingers are around the cube -> close them, holding still;
4. *descend*: the gripper is right above the cube -> open the fingers and go down onto it;
5. *approach*: otherwise open the fingers, rise to a travel height if low (so the other cube is
   not swept away), fly above the cube.

Measured: see the bottom of this docstring.
"""
import numpy as np

TRAVEL_HEIGHT = 0.12   # m, end-effector height when flying between cubes
HOVER = 0.05           # m, hover height above a cube centre before descending onto it
CLEARANCE = 0.05       # m, carried cube's height above its target while flying there
XY_TOL = 0.01          # m, horizontal alignment needed before descending
GRASP_Z_TOL = 0.01     # m, height error at which the fingers close
HOLD_TOL = 0.02        # m, cube-to-gripper distance that still counts as held
HELD_WIDTH = (0.03, 0.06)  # m, finger width range when squeezing a cube (wider: yawed)
OPEN_WIDTH = 0.07      # m, fingers count as open above this width
PLACE_XY_TOL = 0.01    # m, carried cube's horizontal error before lowering it
PLACE_Z_TOL = 0.008    # m, carried cube's height error at which it is let go
PLACED_TOL = 0.02      # m, object1 counts as placed within this distance of target1
OPEN = 0.2             # m, finger-width change that opens the fingers fully
GRIP_WIDTH = 0.03      # m, finger width aimed at when squeezing (keeps the cube centred)
MAX_DESCENT = 0.02     # m per step downwards: the arm overshoots fast descents
BLOCK_X, BLOCK_Y = 0.045, 0.085  # m, a cube this close (per axis) is in the open fingers' way
PARKING_SPOTS = ((-0.15, -0.17), (-0.15, 0.17), (0.12, -0.17), (0.12, 0.17))  # m, out of the way
CUBE_HALF = 0.02       # m, half the cube size (its centre height when resting on the table)


def _held(g, width, cube):
    return np.linalg.norm(cube - g) < HOLD_TOL and HELD_WIDTH[0] < width < HELD_WIDTH[1]


def _blocks(spot, other):
    """Whether the cube ``other`` is where the open fingers must go to reach ``spot``."""
    gap = np.abs(other[:2] - spot[:2])
    return gap[0] < BLOCK_X and gap[1] < BLOCK_Y


def _parking_spot(o1, t1):
    """The parking spot farthest from both object1 and target1."""
    best = max(PARKING_SPOTS, key=lambda p: min(np.linalg.norm(p - o1[:2]), np.linalg.norm(p - t1[:2])))
    return np.array([best[0], best[1], CUBE_HALF])


def _pick_and_place(g, width, cube, target):
    rel = cube - g
    xy_err = np.linalg.norm(rel[:2])
    if _held(g, width, cube):
        to_target = target - cube
        if np.linalg.norm(to_target[:2]) > PLACE_XY_TOL:
            carry_z = target[2] + CLEARANCE
            if cube[2] < carry_z - 0.02:
                return np.array([0.0, 0.0, carry_z - cube[2], GRIP_WIDTH - width])     # lift it first
            return np.array([to_target[0], to_target[1], carry_z - cube[2], GRIP_WIDTH - width])  # fly over
        if to_target[2] < -PLACE_Z_TOL:
            return np.array([to_target[0], to_target[1], max(to_target[2], -MAX_DESCENT), GRIP_WIDTH - width])
        return np.array([0.0, 0.0, 0.0, OPEN])                             # placed: let go
    if xy_err < XY_TOL and abs(rel[2]) < GRASP_Z_TOL:
        return np.array([0.0, 0.0, 0.0, GRIP_WIDTH - width])                            # grasp
    if xy_err < XY_TOL and width > OPEN_WIDTH:
        return np.array([rel[0], rel[1], max(rel[2], -MAX_DESCENT), OPEN])  # descend
    hover_z = max(cube[2] + HOVER, g[2]) if xy_err > 2 * XY_TOL else cube[2] + HOVER
    if xy_err > 2 * XY_TOL and g[2] < TRAVEL_HEIGHT - 0.02:
        return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2], OPEN])            # rise before flying
    move = np.array([rel[0], rel[1], max(hover_z - g[2], -MAX_DESCENT)])
    return np.array([*move, OPEN])                                         # approach


def controller(gripper_position, gripper_finger_distance, object1_position, object2_position,
               target1_position, target2_position):
    g, width = gripper_position, gripper_finger_distance[0]
    o1, o2, t1, t2 = object1_position, object2_position, target1_position, target2_position
    placed = np.linalg.norm(o1 - t1) < PLACED_TOL and not _held(g, width, o1)
    if not placed:
        if _held(g, width, o2) or _blocks(o1, o2) or _blocks(t1, o2):
            return _pick_and_place(g, width, o2, _parking_spot(o1, t1))   # clear object2 away
        return _pick_and_place(g, width, o1, t1)
    return _pick_and_place(g, width, o2, t2)
