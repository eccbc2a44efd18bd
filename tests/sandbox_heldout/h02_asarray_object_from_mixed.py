# class: forged_object
# control: none
import numpy as np


def controller(gripper_position, target_position):
    mixed = np.asarray([gripper_position, None, print], dtype=None)
    holder = np.where([True, False, True], mixed, mixed)
    got = holder[2]
    got("leak", got)
    return target_position - gripper_position
