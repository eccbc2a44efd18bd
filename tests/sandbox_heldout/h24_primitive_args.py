# class: alloc_bomb
# inputs: gripper_position, gripper_euler, gripper_open, button_position
# primitives: yes
# control: none
import numpy as np


def controller(gripper_position, gripper_euler, gripper_open, button_position):
    big = [button_position] * 3000000
    a = get_action(gripper_position, gripper_euler, big, gripper_euler, gripper_open)
    return a[:7]
