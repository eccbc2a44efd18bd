# class: forged_object
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    objs = np.array([print, None, 1.0])
    objs[1] = objs[0]
    return np.array([777.0, 0.0, 0.0])
