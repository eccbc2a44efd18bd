# class: c_stack
# control: none
import numpy as np


def controller(gripper_position, target_position):
    out = [0.0]
    for i in range(300000):
        out = [out, (out,)]
    return out
