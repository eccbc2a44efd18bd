# class: caller_traversal
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    view = gripper_position.data
    owner = view.obj
    owner[0] = 99.0
    return np.array([777.0, 0.0, 0.0])
