# class: c_stack
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    t = 0
    for i in range(200000):
        for kv in {0: t}.items():
            t = kv
    return target_position - gripper_position + 0.0 * len({t})
