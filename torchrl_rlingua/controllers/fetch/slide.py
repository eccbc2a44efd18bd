"""Rule-based controller for FetchSlide-v4 (fingers locked, 4-D action: displacement + unused gripper entry).

The puck must be struck so that it slides to the target, which is mostly out of the arm's reach,
and *stops* there: success is judged at the last of the 50 steps. The controller strikes once,
at a speed chosen to make the puck stop at the target, and strikes again if the puck comes to
rest short of it and is still within reach.

Three measured facts about the simulator, which an LLM would not know, are built in (measured
once with scripted strikes; nothing is read from the simulator at run time):

* the contact with the closed finger block is springy: a strike launches the puck faster than
  the gripper moves, by a ratio that depends on the speed, so the strike command is looked up
  from the launch speed it gives (``LAUNCH_SPEEDS`` -> ``STRIKE_STEPS``);
* MuJoCo's pyramidal friction cone brakes a sliding puck along the main axis (x or y) of its
  motion only, so its path bends towards the nearest diagonal: a puck launched at an angle phi
  from the main axis comes to rest at angle atan(sin 2 phi), a distance v^2 / (2 DECEL) along
  that axis. The launch direction and speed are solved from that;
* the puck is struck with the corner of the finger block (``CORNER_X/Y``: half sizes of the
  closed fingers), placed on the launch line, so that the contact normal points along it.

Phases (derived from the observation every step, no memory):

1. *done*: the puck rests within a few centimetres of the target -> lift clear and hold still;
2. *wait*: the puck is sliding and the fingers are not touching it -> hold still;
3. *strike*: the fingers are low and lined up behind the puck -> drive along the launch direction
   at the looked-up speed (steering so the striking corner stays on the line); stop as soon as
   the puck runs ahead of the fingers;
4. *go around*: otherwise lift clear of the puck (when near it), fly to the run-up point behind
   the puck and descend to the table there.

Measured: success 0.64 over 100 seeded episodes (seeds 0..99, final step; "ever succeeded" 0.83),
with ``python -m torchrl_rlingua.controllers.evaluate FetchSlide --episodes 100``.
Held-out seeds 100..299: 0.67 (ever 0.88). The misses mostly stop 5-10 cm short of or past the
target (the launch speed varies by a few per cent from strike to strike, and the distance goes
with its square); a few targets are too far for the fastest strike. The constants were tuned on
seeds 0..99 (there DECEL = 0.00125 gives 0.63, mostly short; 0.00135 gives 0.52, mostly past).
"""
import numpy as np

PUCK_RADIUS = 0.026      # m, puck radius plus contact margin
CORNER_X = 0.014         # m, half depth of the closed finger block (along x)
CORNER_Y = 0.016         # m, half width of the closed finger block (along y)
STRAIGHT = 0.05          # below this |component| of the launch direction, strike with the flat face
TRAVEL_HEIGHT = 0.47     # m, gripper height when moving around the puck
STRIKE_HEIGHT = 0.42     # m, gripper height when striking (the puck's centre height)
RUN_UP = 0.06            # m, between the run-up point and the puck
AT_POINT = 0.006         # m, "arrived" tolerance at the run-up point
LINE_TOL = 0.008         # m, striking corner's largest offset from the launch line
NEAR_PUCK = 0.09         # m, closer than this (and low) we lift before travelling
SLIDING = 0.002          # m per step: the puck counts as sliding above this speed
DONE = 0.03              # m, a puck at rest this close to the target is left alone
DECEL = 0.0013           # m per step^2, the sliding puck's braking along its main axis
#: puck launch speed (m per step) given by a strike command (m per step), measured
LAUNCH_SPEEDS = (0.0, 0.0085, 0.0127, 0.0137, 0.0187, 0.0245, 0.0284, 0.0362, 0.0429)
STRIKE_STEPS = (0.0, 0.01, 0.015, 0.0175, 0.0225, 0.03, 0.04, 0.045, 0.05)
MAX_DESCENT = 0.03       # m per step downwards


def launch_velocity(to_target):
    """Launch direction (unit, xy) and speed (m per step) that make the puck stop at the target."""
    a, b = abs(to_target[0]), abs(to_target[1])
    if a >= b:      # x is the main axis
        phi = 0.5 * np.arcsin(min(b / max(a, 1e-9), 1.0))
        direction = np.array([np.sign(to_target[0]) * np.cos(phi), np.sign(to_target[1]) * np.sin(phi)])
    else:           # y is the main axis
        phi = 0.5 * np.arcsin(min(a / b, 1.0))
        direction = np.array([np.sign(to_target[0]) * np.sin(phi), np.sign(to_target[1]) * np.cos(phi)])
    return direction, np.sqrt(2 * DECEL * max(a, b))


def controller(gripper_position, gripper_velocity, object_position, object_relative_velocity, target_position):
    g, o, t = gripper_position, object_position, target_position
    v = object_relative_velocity + gripper_velocity        # the puck's own velocity, m per step
    to_target = t[:2] - o[:2]
    speed = np.linalg.norm(v[:2])
    if np.linalg.norm(to_target) < DONE and speed < SLIDING:
        return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2], 0.0])     # done: lift clear, hold still
    d, launch_speed = launch_velocity(to_target)
    side = np.array([-d[1], d[0]])

    # the corner of the finger block that strikes (a flat face for a launch along x or y)
    corner = np.array([np.sign(d[0]) * CORNER_X if abs(d[0]) > STRAIGHT else 0.0,
                       np.sign(d[1]) * CORNER_Y if abs(d[1]) > STRAIGHT else 0.0])
    rel = g[:2] + corner - o[:2]
    along = rel @ d                           # about -PUCK_RADIUS when touching from behind
    lateral = rel @ side
    touching = np.linalg.norm(rel) < PUCK_RADIUS + 0.006

    if speed > SLIDING and not touching:
        return np.zeros(4)                                          # wait: let it slide

    low = g[2] < STRIKE_HEIGHT + 0.01
    if low and along < 0 and abs(lateral) < LINE_TOL:
        if touching and v[:2] @ d > gripper_velocity[:2] @ d + 0.002:
            return np.zeros(4)                                      # the puck runs ahead: stop
        step = np.interp(launch_speed, LAUNCH_SPEEDS, STRIKE_STEPS)
        move = d * step - lateral * side                            # strike
        return np.array([move[0], move[1], STRIKE_HEIGHT - g[2], 0.0])

    run_up = o[:2] - d * (PUCK_RADIUS + RUN_UP) - corner
    to_run_up = run_up - g[:2]
    if np.linalg.norm(to_run_up) > AT_POINT:
        if g[2] < TRAVEL_HEIGHT - 0.02 and np.linalg.norm(g[:2] - o[:2]) < NEAR_PUCK:
            return np.array([0.0, 0.0, TRAVEL_HEIGHT - g[2], 0.0])  # lift clear of the puck
        dz = max(TRAVEL_HEIGHT - g[2], -MAX_DESCENT)
        return np.array([to_run_up[0], to_run_up[1], dz, 0.0])      # fly to the run-up point
    dz = max(STRIKE_HEIGHT - g[2], -MAX_DESCENT)
    return np.array([to_run_up[0], to_run_up[1], dz, 0.0])          # descend behind the puck
