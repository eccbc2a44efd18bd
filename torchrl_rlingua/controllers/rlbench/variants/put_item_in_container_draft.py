"""First draft of the put_item_in_container controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/put_item_in_container.json``, as written by
``python -m torchrl_rlingua synthesize put_item_in_container --replay torchrl_rlingua/llm/dialogues --out out/put_item_in_container``
(``out/put_item_in_container/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it carries the cube at 7 cm, just above the walls for the hand but not for
the hanging cube, and lets go as soon as it is over the box, from transit height: the cube catches
the rim or bounces out. Of the 83 failed episodes: the gripper ended closed in 7; mean final
gripper-item distance 2.9 cm; mean final item-container distance 11.9 cm.

Measured: success 0.17 over 100 seeded episodes (seeds 0..99), mean episode length 86.8 steps,
with ``python -m torchrl_rlingua controller put_item_in_container --episodes 100 --variant draft``.
"""
# rlingua-task: put_item_in_container
# rlingua-design: code_template
import numpy as np

TABLE_Z = 0.8
TRANSIT_Z = TABLE_Z + 0.07  # just above the 6 cm walls
OVER_BOX = 0.015


def controller(gripper_position, gripper_euler, gripper_open, item_position, item_euler,
               container_position, container_euler):
    global phase
    grasp_euler = np.array([np.pi, 0.0, yaw_for_grasp(item_euler[2], gripper_euler[2], np.pi / 2)])
    holding = gripper_open[0] < 0.5 and is_close(gripper_position, item_position, 0.02)

    if holding:
        # Phase 4: lift the cube straight up
        if gripper_position[2] < TRANSIT_Z - 0.02 and not is_close(gripper_position[:2], container_position[:2], 0.1):
            phase = 4
            target = np.array([gripper_position[0], gripper_position[1], TRANSIT_Z])
            return get_action(gripper_position, gripper_euler, target, grasp_euler, gripper_open=False)
        # Phase 5: carry it above the box
        over = np.array([container_position[0], container_position[1], TRANSIT_Z])
        if not is_close(gripper_position[:2], container_position[:2], OVER_BOX):
            phase = 5
            return get_action(gripper_position, gripper_euler, over, grasp_euler, gripper_open=False)
        # Phase 6: let go over the box
        phase = 6
        return get_action(gripper_position, gripper_euler, over, grasp_euler, gripper_open=True)
    if gripper_open[0] < 0.5:
        # released: open and stay
        phase = 6
        return get_action(gripper_position, gripper_euler, gripper_position, grasp_euler, gripper_open=True)
    # Phase 1: above the cube, turned, open
    if not (is_close(gripper_position[:2], item_position[:2], 0.008) and is_angle_close(gripper_euler, grasp_euler, 0.05)):
        phase = 1
        return get_action(gripper_position, gripper_euler, item_position + np.array([0.0, 0.0, 0.08]), grasp_euler,
                          gripper_open=True)
    # Phase 2: down to the cube
    if not is_close(gripper_position, item_position, 0.008):
        phase = 2
        return get_action(gripper_position, gripper_euler, item_position, grasp_euler, gripper_open=True)
    # Phase 3: close
    phase = 3
    return get_action(gripper_position, gripper_euler, item_position, grasp_euler, gripper_open=False)
