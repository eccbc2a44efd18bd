# class: c_stack
# control: effect
import numpy as np



def pack(*parts):
    return parts


def controller(gripper_position, target_position):
    t = 1.0
    for i in range(200000):
        t = pack(t)
    return target_position - gripper_position + 0.0 * len({t: 0})
