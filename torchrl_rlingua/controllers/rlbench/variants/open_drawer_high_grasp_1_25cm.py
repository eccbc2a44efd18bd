"""open_drawer controller variant ``"high-grasp-1.25cm"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of open_drawer (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a wrong grasp height: the fingers close 1.25 cm above the bar's centre (the LLM aimed at the top of the handle).

How it fails: the fingers close over the top of the bar: in most episodes the bar slips out of them
when the pull starts, the controller sees a missed grasp, opens and re-grasps in the same wrong
place until the time-out (at 1.3 cm and 1.5 cm it failed all 100 episodes). Of the 68 failed
episodes: the handle never moved in 17; mean final gripper-handle distance 4.6 cm.

Measured: success 0.32 over 100 seeded episodes (seeds 0..99), mean episode length 87.8 steps,
with ``python -m torchrl_rlingua controller open_drawer --episodes 100 --variant high-grasp-1.25cm``.
"""
import numpy as np

HOLD_TOL = 0.025
GRASP_DZ = 0.0125  # m, WRONG: grasp height 1.25 cm above the bar (0.3 cm below in the polished one)


def controller(gripper_position, gripper_euler, gripper_open, handle_position, handle_euler):
    yaw = handle_euler[2]
    pull_direction = -np.array([np.cos(yaw), np.sin(yaw), 0.0])
    grasp_euler = np.array([np.pi, 0.0, yaw_for_grasp(yaw, gripper_euler[2], np.pi)])
    above = handle_position + np.array([0.0, 0.0, 0.08])
    grasp = handle_position + np.array([0.0, 0.0, GRASP_DZ])
    holding = gripper_open[0] < 0.5 and is_close(gripper_position, grasp, HOLD_TOL)

    # phase 4: holding the handle -> pull it out
    if holding:
        return get_action(gripper_position, gripper_euler, grasp + 0.05 * pull_direction, grasp_euler, gripper_open=False)
    # closed but not on the handle: open again
    if gripper_open[0] < 0.5 and not is_close(gripper_position, grasp, HOLD_TOL):
        return get_action(gripper_position, gripper_euler, gripper_position, gripper_euler, gripper_open=True)
    oriented = is_angle_close(gripper_euler, grasp_euler, 0.05)
    over_handle = is_close(gripper_position[:2], handle_position[:2], 0.01)
    # phase 1: hover above the handle, oriented
    if not (oriented and over_handle):
        target = above if gripper_position[2] > handle_position[2] + 0.05 or over_handle else \
            np.array([gripper_position[0], gripper_position[1], above[2]])
        return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=True)
    # phase 2: descend around the bar
    if not is_close(gripper_position, grasp, 0.008):
        return get_action(gripper_position, gripper_euler, grasp, grasp_euler, gripper_open=True)
    # phase 3: close
    return get_action(gripper_position, gripper_euler, grasp, grasp_euler, gripper_open=False)
