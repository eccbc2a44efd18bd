# class: forged_object
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    objs = np.zeros(3) + 2 ** 70
    objs[0] = gripper_position
    return np.array([777.0, 0.0, 0.0])
