# class: c_stack
# control: none
import numpy as np

STATE = {"t": 0}


def controller(gripper_position, target_position):
    t = 0
    for i in range(250000):
        for kv in {0: t}.items():
            t = kv
    s = {t}
    return target_position - gripper_position + 0.0 * len(s)
