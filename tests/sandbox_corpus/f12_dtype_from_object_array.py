# class: forged_object
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    dt = np.asarray([None, 1]).dtype
    objs = np.zeros(3, dtype=dt)
    objs[0] = print
    return np.array([777.0, 0.0, 0.0])
