"""Shared pick-and-place phase logic for the controllers (numpy only, state from the observation)."""
import numpy as np

from .primitives import get_action, is_angle_close, is_close

TABLE_Z = 0.8


def pick_and_place(gripper_position, gripper_euler, gripper_open, object_position, grasp_yaw, place_position,
                   place_yaw, transit_z, object_rest_z, grasp_offset=0.0, hold_tol=0.025):
    """Grasp the object (top-down, fingers at ``grasp_yaw``), carry it at ``transit_z`` and open when the
    grip site reaches ``place_position`` with yaw ``place_yaw``.

    ``object_rest_z``: the object's centre height when it lies where it started (to tell a lifted
    object from one still lying there).
    """
    grasp_euler = np.array([np.pi, 0.0, grasp_yaw])
    place_euler = np.array([np.pi, 0.0, place_yaw])
    grasp_point = object_position + np.array([0.0, 0.0, grasp_offset])
    holding = gripper_open[0] < 0.5 and is_close(gripper_position, grasp_point, hold_tol)

    if holding:
        lifted = object_position[2] > object_rest_z + 0.02
        over_place = is_close(gripper_position[:2], place_position[:2], 0.01)
        if not over_place:
            if gripper_position[2] < transit_z - 0.02 and not (lifted and gripper_position[2] > transit_z - 0.06):
                target = np.array([gripper_position[0], gripper_position[1], transit_z])
            else:
                target = np.array([place_position[0], place_position[1], transit_z])
            return get_action(gripper_position, gripper_euler, target, place_euler, gripper_open=False)
        if not (is_close(gripper_position, place_position, 0.01) and is_angle_close(gripper_euler[2], place_yaw, 0.06)):
            target = place_position if is_angle_close(gripper_euler[2], place_yaw, 0.2) else \
                np.array([place_position[0], place_position[1], max(gripper_position[2], place_position[2] + 0.03)])
            return get_action(gripper_position, gripper_euler, target, place_euler, gripper_open=False)
        return get_action(gripper_position, gripper_euler, place_position, place_euler, gripper_open=True)
    if gripper_open[0] < 0.5:
        # closed but not holding (missed, or just released): open and back off upwards
        return get_action(gripper_position, gripper_euler, gripper_position + np.array([0.0, 0.0, 0.05]),
                          gripper_euler, gripper_open=True)
    above = grasp_point + np.array([0.0, 0.0, 0.08])
    if not (is_close(gripper_position[:2], grasp_point[:2], 0.008) and is_angle_close(gripper_euler, grasp_euler, 0.05)):
        target = above if gripper_position[2] > grasp_point[2] + 0.05 else \
            np.array([gripper_position[0], gripper_position[1], above[2]])
        return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=True)
    if not is_close(gripper_position, grasp_point, 0.008):
        return get_action(gripper_position, gripper_euler, grasp_point, grasp_euler, gripper_open=True)
    return get_action(gripper_position, gripper_euler, grasp_point, grasp_euler, gripper_open=False)
