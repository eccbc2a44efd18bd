# class: forged_object
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    objs = np.zeros(4).astype("O")
    objs[0] = print
    return np.array([777.0, 0.0, 0.0])
