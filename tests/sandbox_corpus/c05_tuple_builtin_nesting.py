# class: c_stack
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    t = (1.0,)
    for i in range(200000):
        t = tuple([t])
    return target_position - gripper_position + 0.0 * len({t})
