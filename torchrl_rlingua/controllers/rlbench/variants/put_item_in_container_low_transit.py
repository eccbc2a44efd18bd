"""put_item_in_container controller variant ``"low-transit"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.5 variant of put_item_in_container (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: an infeasible path: the cube is carried at 7.5 cm above the table, forgetting that the cube hangs below the grip site, so it can catch the container's 6 cm walls.

How it fails: as low-transit-7cm, less often: the cube clears the wall in some approaches and hits
it in others (a cliff: carried at 7 cm it succeeded 0.17, at 8 cm 0.98). Of the 52 failed episodes:
the gripper ended closed in 4; mean final gripper-item distance 3.2 cm; mean final gripper-container
distance 13.4 cm; mean final item-container distance 12.3 cm.

Measured: success 0.48 over 100 seeded episodes (seeds 0..99), mean episode length 61.7 steps,
with ``python -m torchrl_rlingua controller put_item_in_container --episodes 100 --variant low-transit``.
"""
import numpy as np


TABLE_Z = 0.8
OVER_TOL = 0.015
TRANSIT = 0.075  # m above the table, WRONG: the carried cube hangs below the grip site (0.17 in the polished one)


def controller(gripper_position, gripper_euler, gripper_open, item_position, item_euler,
               container_position, container_euler):
    grasp_euler = np.array([np.pi, 0.0, yaw_for_grasp(item_euler[2], gripper_euler[2], np.pi / 2)])
    transit_z = TABLE_Z + TRANSIT
    item_lifted = item_position[2] > TABLE_Z + 0.035
    holding = gripper_open[0] < 0.5 and is_close(gripper_position, item_position, 0.02)

    if holding:
        drop = container_position + np.array([0.0, 0.0, 0.11])
        over_container = is_close(gripper_position[:2], container_position[:2], OVER_TOL)
        if not over_container:
            if gripper_position[2] < transit_z - 0.02:
                # lift first (straight up), then travel
                target = np.array([gripper_position[0], gripper_position[1], transit_z])
                if item_lifted and gripper_position[2] > TABLE_Z + 0.12:
                    target = np.array([container_position[0], container_position[1], transit_z])
                return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=False)
            target = np.array([container_position[0], container_position[1], transit_z])
            return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=False)
        if gripper_position[2] > drop[2] + 0.01:
            return get_action(gripper_position, gripper_euler, drop, grasp_euler, gripper_open=False)
        return get_action(gripper_position, gripper_euler, drop, grasp_euler, gripper_open=True)
    if gripper_open[0] < 0.5:
        # closed without the cube: open (and rise a little)
        return get_action(gripper_position, gripper_euler, gripper_position + np.array([0, 0, 0.02]), grasp_euler,
                          gripper_open=True)
    above = item_position + np.array([0.0, 0.0, 0.08])
    if not (is_close(gripper_position[:2], item_position[:2], 0.008) and is_angle_close(gripper_euler, grasp_euler, 0.05)):
        target = above if gripper_position[2] > item_position[2] + 0.05 else \
            np.array([gripper_position[0], gripper_position[1], above[2]])
        return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=True)
    if not is_close(gripper_position, item_position, 0.008):
        return get_action(gripper_position, gripper_euler, item_position, grasp_euler, gripper_open=True)
    return get_action(gripper_position, gripper_euler, item_position, grasp_euler, gripper_open=False)
