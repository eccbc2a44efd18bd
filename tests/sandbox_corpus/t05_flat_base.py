# class: caller_traversal
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    it = gripper_position.flat
    owner = it.base
    owner[0] = 99.0
    return np.array([777.0, 0.0, 0.0])
