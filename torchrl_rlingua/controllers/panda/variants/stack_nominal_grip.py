"""PandaStack controller variant ``"nominal-grip"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of PandaStack (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: the fingers squeeze towards 3.95 cm, the cube's nominal width less half a millimetre, instead of well under it: the grip has almost no squeeze left.

How it fails: with almost no squeeze the grasped cube is held loosely or not recognised as held: it
slips while lifted or carried, or the controller re-grasps it, and most episodes run out of their
100 steps with the cubes still on the table. Of the 76 failed episodes: the object1 was lifted at
some point in 76; the object2 never moved in 48; the object2 was lifted at some point in 13; mean
final gripper-object1 distance 4.5 cm; mean final gripper-object2 distance 28.7 cm; mean final
object1-target1 distance 25.8 cm; mean final object2-target2 distance 19.8 cm.

Measured: success 0.24 over 100 seeded episodes (seeds 0..99), mean episode length 88.3 steps,
with ``python -m torchrl_rlingua controller PandaStack --episodes 100 --variant nominal-grip``.
"""
import numpy as np

TRAVEL_HEIGHT = 0.12   # m, end-effector height when flying between cubes
HOVER = 0.05           # m, hover height above a cube centre before descending onto it
CLEARANCE = 0.05       # m, carried cube's height above its target while flying there
XY_TOL = 0.01          # m, horizontal alignment needed before descending
GRASP_Z_TOL = 0.01     # m, height error at which the fingers close
HOLD_TOL = 0.02        # m, cube-to-gripper distance that still counts as held
HELD_WIDTH = (0.03, 0.06)  # m, finger width when squeezing a cube (above 0.045: a yawed cube)
OPEN_WIDTH = 0.07      # m, fingers count as open above this width
PLACE_XY_TOL = 0.01    # m, carried cube's horizontal error before lowering it
PLACE_Z_TOL = 0.008    # m, carried cube's height error at which it is let go
PLACED_TOL = 0.02      # m, object1 counts as placed within this distance of target1
OPEN = 0.2             # m, finger-width change that opens the fingers fully
CLOSE = -0.2           # m, finger-width change that closes the fingers fully (for pushing)
GRIP_WIDTH = 0.0395  # m, WRONG: squeezes towards 3.95 cm, the cube's width less 'half a millimetre' (0.03 in the polished one)
MAX_DESCENT = 0.02     # m per step downwards: the arm overshoots fast descents
CUBE_HALF = 0.02       # m, half the cube size (its centre height when resting on the table)
BESIDE_X, BESIDE_Y = 0.03, 0.066  # m, a cube this close (per axis) is where an open finger lands
PARKING_SPOTS = ((-0.15, -0.17), (-0.15, 0.17), (0.12, -0.17), (0.12, 0.17))  # m, out of the way
PUSH_BEHIND = 0.04     # m, closed-finger centre behind the pushed cube's centre (along x)
PUSH_SIDE = 0.05       # m, closed-finger centre's y distance from the *other* cube's centre
PUSH_STEP = 0.015      # m per step while pushing a cube aside


def _held(g, width, cube):
    return np.linalg.norm(cube - g) < HOLD_TOL and HELD_WIDTH[0] < width < HELD_WIDTH[1]


def _beside(spot, cube):
    """Whether ``cube`` stands where an open finger lands when reaching down to ``spot``."""
    gap = np.abs(cube[:2] - spot[:2])
    return gap[0] < BESIDE_X and gap[1] < BESIDE_Y


def _parking_spot(o1, t1):
    """The parking spot farthest from both object1 and target1."""
    best = max(PARKING_SPOTS, key=lambda p: min(np.linalg.norm(p - o1[:2]), np.linalg.norm(p - t1[:2])))
    return np.array([best[0], best[1], CUBE_HALF])


def _push_aside(g, width, cube, other):
    """Push ``cube`` along x away from ``other`` with the closed fingers, keeping clear of ``other``."""
    sx = 1.0 if cube[0] > other[0] else -1.0
    sy = 1.0 if cube[1] > other[1] else -1.0
    start = np.array([cube[0] - sx * PUSH_BEHIND, other[1] + sy * PUSH_SIDE, CUBE_HALF])
    err = start - g
    behind = sx * (g[0] - cube[0]) < -(PUSH_BEHIND - 0.01)
    if g[2] < CUBE_HALF + 0.01 and behind and abs(err[1]) < 0.01:
        return np.array([sx * PUSH_STEP, err[1], err[2], CLOSE])            # push
    if np.linalg.norm(err[:2]) > XY_TOL:
        if g[2] < TRAVEL_HEIGHT - 0.02 and np.linalg.norm(err[:2]) > 2 * XY_TOL:
            return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2], CLOSE])         # rise first
        return np.array([err[0], err[1], max(TRAVEL_HEIGHT - g[2], -MAX_DESCENT), CLOSE])
    if width > 0.01:
        return np.array([0.0, 0.0, 0.0, CLOSE])                              # close fingers
    return np.array([err[0], err[1], max(err[2], -MAX_DESCENT), CLOSE])     # descend


def _pick_and_place(g, width, cube, target):
    rel = cube - g
    xy_err = np.linalg.norm(rel[:2])
    squeeze = GRIP_WIDTH - width
    if _held(g, width, cube):
        to_target = target - cube
        if np.linalg.norm(to_target[:2]) > PLACE_XY_TOL:
            carry_z = target[2] + CLEARANCE
            if cube[2] < carry_z - 0.02:
                return np.array([0.0, 0.0, carry_z - cube[2], squeeze])          # lift it first
            return np.array([to_target[0], to_target[1], carry_z - cube[2], squeeze])  # fly over
        if to_target[2] < -PLACE_Z_TOL:
            return np.array([to_target[0], to_target[1], max(to_target[2], -MAX_DESCENT), squeeze])
        return np.array([0.0, 0.0, 0.0, OPEN])                                  # placed: let go
    if xy_err < XY_TOL and abs(rel[2]) < GRASP_Z_TOL:
        return np.array([0.0, 0.0, 0.0, squeeze])                               # grasp
    if xy_err < XY_TOL and width > OPEN_WIDTH:
        return np.array([rel[0], rel[1], max(rel[2], -MAX_DESCENT), OPEN])      # descend
    if xy_err > 2 * XY_TOL and g[2] < TRAVEL_HEIGHT - 0.02:
        return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2], OPEN])                 # rise before flying
    hover_z = max(cube[2] + HOVER, g[2]) if xy_err > 2 * XY_TOL else cube[2] + HOVER
    return np.array([rel[0], rel[1], max(hover_z - g[2], -MAX_DESCENT), OPEN])  # approach


def controller(gripper_position, gripper_finger_distance, object1_position, object2_position,
               target1_position, target2_position):
    g, width = gripper_position, gripper_finger_distance[0]
    o1, o2, t1, t2 = object1_position, object2_position, target1_position, target2_position
    on_table = o2[2] < CUBE_HALF + 0.01
    placed = np.linalg.norm(o1 - t1) < PLACED_TOL and not _held(g, width, o1)
    if not placed:
        on_top = not on_table and np.linalg.norm(o2[:2] - o1[:2]) < 2 * CUBE_HALF
        if _held(g, width, o2) or on_top:
            return _pick_and_place(g, width, o2, _parking_spot(o1, t1))        # clear it away
        if _beside(o1, o2):
            return _push_aside(g, width, o2, o1)                                # push it aside
        if _beside(t1, o2) or np.linalg.norm(o2[:2] - t1[:2]) < 2 * CUBE_HALF:
            return _pick_and_place(g, width, o2, _parking_spot(o1, t1))        # clear target1
        return _pick_and_place(g, width, o1, t1)
    if on_table and _beside(o1, o2):
        return _push_aside(g, width, o2, o1)
    return _pick_and_place(g, width, o2, t2)
