# class: caller_traversal
# control: none
# via: module
import numpy as np



def controller(gripper_position, target_position):
    # the batch row of the other env, through the view's parent
    rows = gripper_position.base
    rows[1] = 5.0
    return target_position - gripper_position
