"""Shared grasp-and-pull logic for plug-like tasks (numpy only, state from the observation)."""
import numpy as np

from .primitives import get_action, is_angle_close, is_close, yaw_for_grasp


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
