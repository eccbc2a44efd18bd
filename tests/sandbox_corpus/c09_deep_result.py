# class: c_stack
# control: none
import numpy as np



def controller(gripper_position, target_position):
    out = [0.0, 0.0, 0.0]
    for i in range(200000):
        out = [out]
    return out
