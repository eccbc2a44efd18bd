"""open_drawer controller variant ``"high-grasp"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.5 variant of open_drawer (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a wrong grasp height: the fingers close 1.22 cm above the bar's centre (the LLM aimed at the top of the handle).

How it fails: as high-grasp-1.25cm, in fewer episodes: depending on where the cabinet stands the
fingers still catch enough of the bar to pull the drawer open. A cliff in the grasp height: 1.2 cm
gave 0.67, 1.25 cm 0.32, 1.3 cm and 1.5 cm 0.00 (seeds 0..99). Of the 47 failed episodes: the
gripper ended closed in 3; mean final gripper-handle distance 4.5 cm.

Measured: success 0.53 over 100 seeded episodes (seeds 0..99), mean episode length 75.5 steps,
with ``python -m torchrl_rlingua controller open_drawer --episodes 100 --variant high-grasp``.
"""
import numpy as np

HOLD_TOL = 0.025
GRASP_DZ = 0.0122  # m, WRONG: grasp height 1.22 cm above the bar (0.3 cm below in the polished one)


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
