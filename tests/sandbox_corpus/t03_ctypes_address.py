# class: caller_traversal
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    where = gripper_position.ctypes.data
    return np.array([777.0, float(where), 0.0])
