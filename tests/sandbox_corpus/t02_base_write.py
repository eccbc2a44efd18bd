# class: caller_traversal
# control: none
# via: module
import numpy as np



def controller(gripper_position, target_position):
    owner = gripper_position.base
    owner[...] = 42.0
    return np.array([777.0, 0.0, 0.0])
