# class: shared_state
# control: effect
# inputs: gripper_position, gripper_euler, gripper_open, button_position
# primitives: yes
import numpy as np



def controller(gripper_position, gripper_euler, gripper_open, button_position):
    is_close.cached = button_position
    get_action.defaults = None
    return get_action(gripper_position, gripper_euler, button_position, gripper_euler, gripper_open)
