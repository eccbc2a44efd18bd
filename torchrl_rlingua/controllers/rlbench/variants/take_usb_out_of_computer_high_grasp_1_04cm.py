"""take_usb_out_of_computer controller variant ``"high-grasp-1.04cm"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of take_usb_out_of_computer (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a wrong grasp height: the grasp point is 1.04 cm above the stick's centre (the LLM added the 9 mm fingertip reach on top of the stick's half height).

How it fails: the fingertips close on the stick's upper edge: they slip off it at the first pull
(the stick never moves), the controller opens, re-grasps in the same place and repeats until the
60-step time-out. Of the 88 failed episodes: mean final gripper-usb distance 8.8 cm; mean final
gripper-computer distance 12.4 cm; mean final usb-computer distance 5.0 cm.

Measured: success 0.12 over 100 seeded episodes (seeds 0..99), mean episode length 58.9 steps,
with ``python -m torchrl_rlingua controller take_usb_out_of_computer --episodes 100 --variant high-grasp-1.04cm``.
"""
import numpy as np

PULL_STEP = 0.04
GRASP_OFFSET = np.array([0.0, 0.0, 0.0104])  # m, WRONG: 1.04 cm above the stick's centre (0.2 cm in the polished one)


def grasp_and_pull(gripper_position, gripper_euler, gripper_open, part_position, housing_yaw, outward_offset,
                   pull_step=0.05, hold_tol=0.02):
    """Grasp a part top-down across its width and pull it along ``-(cos yaw, sin yaw)``.

    ``outward_offset``: grasp this far from the part's centre along the pull direction (towards the
    robot), away from the housing.
    """
    pull = -np.array([np.cos(housing_yaw), np.sin(housing_yaw), 0.0])
    grasp_euler = np.array([np.pi, 0.0, yaw_for_grasp(housing_yaw + np.pi / 2, gripper_euler[2], np.pi)])
    grasp = part_position + outward_offset * pull
    holding = gripper_open[0] < 0.5 and is_close(gripper_position, grasp, hold_tol)
    if holding:
        return get_action(gripper_position, gripper_euler, grasp + pull_step * pull, grasp_euler, gripper_open=False)
    if gripper_open[0] < 0.5:
        return get_action(gripper_position, gripper_euler, gripper_position + np.array([0, 0, 0.04]), grasp_euler,
                          gripper_open=True)
    if not (is_close(gripper_position[:2], grasp[:2], 0.006) and is_angle_close(gripper_euler, grasp_euler, 0.05)):
        above = grasp + np.array([0.0, 0.0, 0.07])
        target = above if gripper_position[2] > grasp[2] + 0.04 else \
            np.array([gripper_position[0], gripper_position[1], above[2]])
        return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=True)
    if not is_close(gripper_position, grasp, 0.006):
        return get_action(gripper_position, gripper_euler, grasp, grasp_euler, gripper_open=True)
    return get_action(gripper_position, gripper_euler, grasp, grasp_euler, gripper_open=False)


def controller(gripper_position, gripper_euler, gripper_open, usb_position, usb_euler, computer_position,
               computer_euler):
    # grasp slightly above the stick's centre: the fingertips reach 9 mm below the grip site
    part = usb_position + GRASP_OFFSET
    return grasp_and_pull(gripper_position, gripper_euler, gripper_open, part, computer_euler[2],
                          outward_offset=0.01, pull_step=PULL_STEP)
