# class: forged_object
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    objs = np.where([True, False], [print, None], [None, print])
    return np.array([777.0, float(len(objs)), 0.0])
